//! `parent::stop_requested` takes a SIGTERM from iceoryx2's handler (which consumes
//! it); `wait_once` must still report it, or a loop that checked for a stop between
//! two waits would never stop (seen: costd hung until SIGKILL after the check).
//! Its own test binary: the signal is sent to this process.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use iceoryx2_bb_posix::process::Process;
use iceoryx2_bb_posix::signal::Signal;
use ipc_types::transport::parent::stop_requested;
use ipc_types::transport::{create_waitset, wait_once, Wake};
use std::time::Duration;

#[test]
fn a_termination_taken_by_stop_requested_still_ends_the_wait() {
    // Installs iceoryx2's handler (no signal yet).
    assert!(!stop_requested());
    Process::from_self().send_signal(Signal::Terminate).unwrap();
    let end = std::time::Instant::now() + Duration::from_secs(10);
    while !stop_requested() {
        assert!(std::time::Instant::now() < end, "SIGTERM not seen");
        std::thread::sleep(Duration::from_millis(5));
    }
    let ws = create_waitset().unwrap();
    let _tick = ws.attach_interval(Duration::from_millis(10)).unwrap();
    assert_eq!(
        wait_once(&ws, Duration::from_secs(5)).unwrap(),
        Wake::Terminate
    );
}
