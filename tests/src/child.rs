//! Child processes for tests: always killed and reaped on drop (a killed child
//! that is not reaped still looks alive to iceoryx2), with stdout lines and the
//! stderr text captured for assertions and failure reports.

use crate::watchdog;
use iceoryx2_bb_posix::process::{Process, ProcessId};
use iceoryx2_bb_posix::signal::Signal;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Builds a [`Proc`].
#[derive(Debug, Clone)]
pub struct ProcBuilder {
    name: String,
    program: PathBuf,
    args: Vec<OsString>,
    envs: Vec<(OsString, OsString)>,
}

impl ProcBuilder {
    /// A process named `name` (for messages) running `program`.
    pub fn new(name: &str, program: impl Into<PathBuf>) -> Self {
        Self {
            name: name.to_string(),
            program: program.into(),
            args: Vec::new(),
            envs: Vec::new(),
        }
    }

    /// Appends one argument.
    pub fn arg(mut self, a: impl Into<OsString>) -> Self {
        self.args.push(a.into());
        self
    }

    /// Appends arguments.
    pub fn args<I, S>(mut self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<OsString>,
    {
        self.args.extend(args.into_iter().map(Into::into));
        self
    }

    /// Sets an environment variable.
    pub fn env(mut self, k: impl Into<OsString>, v: impl Into<OsString>) -> Self {
        self.envs.push((k.into(), v.into()));
        self
    }

    /// Starts the process with piped stdout and stderr.
    ///
    /// # Panics
    /// When the program cannot be started.
    pub fn spawn(&self) -> Proc {
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        for (k, v) in &self.envs {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().unwrap_or_else(|e| {
            panic!(
                "cannot start {} ({}): {e}",
                self.name,
                self.program.display()
            )
        });
        watchdog::register(child.id());
        let (tx, lines) = mpsc::channel();
        if let Some(out) = child.stdout.take() {
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines() {
                    let Ok(line) = line else { break };
                    if tx.send(line).is_err() {
                        break;
                    }
                }
            });
        }
        let stderr = Arc::new(Mutex::new(String::new()));
        if let Some(mut err) = child.stderr.take() {
            let sink = Arc::clone(&stderr);
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = err.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    if let Ok(mut s) = sink.lock() {
                        s.push_str(&String::from_utf8_lossy(&buf[..n]));
                    }
                }
            });
        }
        Proc {
            name: self.name.clone(),
            child,
            lines,
            stderr,
            status: None,
            spawn: self.clone(),
        }
    }
}

/// A running (or finished) child process; killed and reaped on drop.
#[derive(Debug)]
pub struct Proc {
    name: String,
    child: Child,
    lines: Receiver<String>,
    stderr: Arc<Mutex<String>>,
    status: Option<ExitStatus>,
    spawn: ProcBuilder,
}

impl Proc {
    /// The name given at spawn.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// OS process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The builder this process was started from (to restart it).
    pub fn builder(&self) -> &ProcBuilder {
        &self.spawn
    }

    /// Whether the process has not exited yet.
    pub fn is_running(&mut self) -> bool {
        self.try_status().is_none()
    }

    fn try_status(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            if let Ok(Some(s)) = self.child.try_wait() {
                self.status = Some(s);
                watchdog::unregister(self.child.id());
            }
        }
        self.status
    }

    /// Waits up to `timeout` for the process to exit.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(s) = self.try_status() {
                return Some(s);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Waits up to `timeout` for the process to exit and panics (with its stderr)
    /// if it does not, or if it exits unsuccessfully.
    pub fn expect_success(&mut self, timeout: Duration) {
        match self.wait_timeout(timeout) {
            Some(s) if s.success() => {}
            Some(s) => panic!(
                "{} exited with {s}; stderr:\n{}",
                self.name,
                self.stderr_text()
            ),
            None => panic!(
                "{} did not exit within {timeout:?}; stderr:\n{}",
                self.name,
                self.stderr_text()
            ),
        }
    }

    /// SIGKILL, then reap. Returns the exit status.
    pub fn kill9(&mut self) -> Option<ExitStatus> {
        if self.try_status().is_none() {
            let _ = self.child.kill();
            if let Ok(s) = self.child.wait() {
                self.status = Some(s);
            }
            watchdog::unregister(self.child.id());
        }
        self.status
    }

    /// SIGTERM, wait up to `grace` for a clean exit, else SIGKILL; always reaps.
    pub fn terminate(&mut self, grace: Duration) -> Option<ExitStatus> {
        if self.try_status().is_none() {
            let pid = ProcessId::new(self.child.id() as _);
            let _ = Process::from_pid(pid).send_signal(Signal::Terminate);
            if self.wait_timeout(grace).is_none() {
                return self.kill9();
            }
        }
        self.status
    }

    /// The next stdout line, waiting up to `timeout`; `None` on timeout or EOF.
    pub fn recv_line(&self, timeout: Duration) -> Option<String> {
        self.lines.recv_timeout(timeout).ok()
    }

    /// Collects stdout lines until one satisfies `pred` (returned last) or
    /// `timeout` passes or stdout closes. Returns all lines read and whether the
    /// predicate matched.
    pub fn lines_until(
        &self,
        timeout: Duration,
        mut pred: impl FnMut(&str) -> bool,
    ) -> (Vec<String>, bool) {
        let end = Instant::now() + timeout;
        let mut out = Vec::new();
        loop {
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return (out, false);
            }
            match self.lines.recv_timeout(left) {
                Ok(l) => {
                    let hit = pred(&l);
                    out.push(l);
                    if hit {
                        return (out, true);
                    }
                }
                Err(_) => return (out, false),
            }
        }
    }

    /// All stdout lines until the stream closes (the process exits) or `timeout`.
    pub fn all_lines(&self, timeout: Duration) -> Vec<String> {
        self.lines_until(timeout, |_| false).0
    }

    /// Everything the process wrote to stderr so far.
    pub fn stderr_text(&self) -> String {
        self.stderr.lock().map(|s| s.clone()).unwrap_or_default()
    }
}

/// Runs `vctp ARGS`, expects it to exit 0 within `timeout` and returns the first
/// stdout line that parses as JSON (the report of a bench or stress command).
///
/// # Panics
/// When it fails, times out or prints no JSON (with its stdout and stderr).
pub fn vctp_json(args: &[&str], timeout: Duration) -> serde_json::Value {
    let mut p = ProcBuilder::new("vctp", crate::bin("vctp"))
        .args(args.iter().copied())
        .spawn();
    p.expect_success(timeout);
    let lines = p.all_lines(Duration::from_secs(5));
    lines
        .iter()
        .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .unwrap_or_else(|| panic!("no JSON report in {lines:?}\n{}", p.stderr_text()))
}

impl Drop for Proc {
    fn drop(&mut self) {
        let was_running = self.try_status().is_none();
        // A clean stop lets the stage remove its iceoryx2 resources.
        self.terminate(Duration::from_secs(3));
        if std::thread::panicking() {
            let err = self.stderr_text();
            let tail: String = {
                let lines: Vec<&str> = err.lines().collect();
                let from = lines.len().saturating_sub(40);
                lines[from..].join("\n")
            };
            eprintln!(
                "--- {} (pid {}, {}) stderr tail:\n{tail}\n---",
                self.name,
                self.child.id(),
                if was_running { "killed" } else { "had exited" }
            );
        }
    }
}
