//! A watchdog for cross-process tests: if a test hangs, it kills every child
//! process this test binary started and exits the binary with a message, instead
//! of hanging CI forever.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

static CHILDREN: Mutex<Vec<u32>> = Mutex::new(Vec::new());

pub(crate) fn register(pid: u32) {
    if let Ok(mut v) = CHILDREN.lock() {
        v.push(pid);
    }
}

pub(crate) fn unregister(pid: u32) {
    if let Ok(mut v) = CHILDREN.lock() {
        v.retain(|&p| p != pid);
    }
}

fn kill_all_children() {
    use iceoryx2_bb_posix::process::{Process, ProcessId};
    use iceoryx2_bb_posix::signal::Signal;
    let pids = CHILDREN.lock().map(|v| v.clone()).unwrap_or_default();
    for pid in pids {
        let _ = Process::from_pid(ProcessId::new(pid as _)).send_signal(Signal::Kill);
    }
}

/// Armed on creation; disarmed on drop. On expiry, kills all children and exits.
#[derive(Debug)]
pub struct Watchdog {
    done: Arc<AtomicBool>,
}

impl Watchdog {
    /// Arms a watchdog for the test `what` that fires after `timeout`.
    pub fn new(what: &str, timeout: Duration) -> Self {
        let done = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&done);
        let what = what.to_string();
        std::thread::spawn(move || {
            let end = Instant::now() + timeout;
            while Instant::now() < end {
                if flag.load(Ordering::Relaxed) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            if !flag.load(Ordering::Relaxed) {
                eprintln!(
                    "watchdog: test `{what}` still running after {timeout:?}; \
                     killing its child processes and aborting the test binary"
                );
                kill_all_children();
                std::process::exit(3);
            }
        });
        Self { done }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
    }
}
