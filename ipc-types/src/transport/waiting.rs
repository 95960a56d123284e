//! Blocking waits on a WaitSet (listeners + intervals), with termination signals.

use core::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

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
