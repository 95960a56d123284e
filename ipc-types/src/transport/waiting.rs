//! Blocking waits on a WaitSet (listeners + intervals), with termination signals,
//! and a process-private wake-up ([`wakeup_pair`]) for a thread of the same process.

use core::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use iceoryx2_bb_posix::file_descriptor::{FileDescriptor, FileDescriptorBased};
use iceoryx2_bb_posix::file_descriptor_set::SynchronousMultiplexing;
use iceoryx2_bb_posix::socket_pair::StreamingSocket;

use super::error::{reason, TransportError};

/// Why a wait returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// An attachment fired or the timeout passed: drain listeners and check timers.
    Events,
    /// SIGINT or SIGTERM was received (iceoryx2 signal handling): shut down.
    Terminate,
}

/// Creates a WaitSet for inter-process attachments.
pub fn create_waitset() -> Result<WaitSet<ipc::Service>, TransportError> {
    WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| TransportError::WaitSet {
            op: "create",
            reason: reason(e),
        })
}

/// Waits until any attachment of `waitset` fires or `timeout` passes. The caller
/// then drains its listeners (level-triggered: undrained listeners wake again).
pub fn wait_once(
    waitset: &WaitSet<ipc::Service>,
    timeout: Duration,
) -> Result<Wake, TransportError> {
    // A signal already taken from iceoryx2's handler by `parent::stop_requested`.
    if super::parent::termination_seen() {
        return Ok(Wake::Terminate);
    }
    match waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout) {
        Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => {
            Ok(Wake::Terminate)
        }
        Ok(WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled) => Ok(Wake::Events),
        Err(e) => Err(TransportError::WaitSet {
            op: "wait",
            reason: reason(e),
        }),
    }
}

/// Attach-error helper for callers that attach listeners or intervals.
pub fn attach_error(e: impl core::fmt::Debug) -> TransportError {
    TransportError::WaitSet {
        op: "attach",
        reason: reason(e),
    }
}

/// Creates a process-private wake-up: another thread calls
/// [`WakeupNotifier::notify`], and a WaitSet with the [`WakeupListener`] attached
/// returns from its wait. An anonymous socket pair (the self-pipe idiom): no
/// iceoryx2 service, so nothing appears under the prefix, no other process can
/// see it and a crash leaves nothing to clean up; and the byte stays in the socket
/// until drained, so a notification sent before the wait is not lost.
pub fn wakeup_pair() -> Result<(WakeupNotifier, WakeupListener), TransportError> {
    let (a, b) = StreamingSocket::create_pair().map_err(|e| TransportError::WaitSet {
        op: "create a wake-up socket pair",
        reason: reason(e),
    })?;
    Ok((WakeupNotifier(a), WakeupListener(b)))
}

/// The sending end of [`wakeup_pair`]; `Send`, for the thread that wakes the loop.
#[derive(Debug)]
pub struct WakeupNotifier(StreamingSocket);

impl WakeupNotifier {
    /// Wakes the listener's WaitSet. A full socket already holds a wake-up, so
    /// that counts as success.
    pub fn notify(&self) -> Result<(), TransportError> {
        self.0
            .try_send(&[1])
            .map(|_| ())
            .map_err(|e| TransportError::WaitSet {
                op: "notify the wake-up socket",
                reason: reason(e),
            })
    }
}

/// The receiving end of [`wakeup_pair`]: attach it to the WaitSet
/// (`attach_notification`) and [`drain`](Self::drain) it after each wake
/// (level-triggered: an undrained socket wakes the WaitSet again).
#[derive(Debug)]
pub struct WakeupListener(StreamingSocket);

impl WakeupListener {
    /// Takes every pending wake-up; whether there was any.
    pub fn drain(&self) -> bool {
        let mut buf = [0u8; 64];
        let mut any = false;
        while let Ok(n @ 1..) = self.0.try_receive(&mut buf) {
            any = true;
            if n < buf.len() {
                break;
            }
        }
        any
    }
}

impl FileDescriptorBased for WakeupListener {
    fn file_descriptor(&self) -> &FileDescriptor {
        self.0.file_descriptor()
    }
}

impl SynchronousMultiplexing for WakeupListener {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_notification_wakes_the_waitset_and_is_drained_once() {
        let ws = create_waitset().unwrap();
        let (tx, rx) = wakeup_pair().unwrap();
        let _guard = ws.attach_notification(&rx).unwrap();
        assert!(!rx.drain());
        std::thread::scope(|s| {
            s.spawn(|| tx.notify().unwrap());
        });
        let t = std::time::Instant::now();
        assert_eq!(
            wait_once(&ws, Duration::from_secs(10)).unwrap(),
            Wake::Events
        );
        assert!(t.elapsed() < Duration::from_secs(5));
        assert!(rx.drain());
        assert!(!rx.drain());
        tx.notify().unwrap();
        tx.notify().unwrap();
        assert!(rx.drain());
        assert!(!rx.drain());
    }
}
