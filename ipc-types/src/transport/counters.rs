//! `vctp/stage/counters`: a fixed-size [`StageCounters`] payload without user
//! header (docs/ipc.md §4.10). Every stage publishes its own counters once per
//! [`COUNTERS_INTERVAL_NS`] and a last sample (flag `FINAL`) on a clean exit;
//! `vctp status` and any monitor subscribe. Counters are informational: a failure
//! to publish them never stops a stage.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::fixed::{open_fixed_service, FixedMessage, FixedPublisher, FixedSubscriber};
use super::{StreamSettings, TransportError};
use crate::counters::{counters_flags, CounterSource, CountersError, COUNTERS_INTERVAL_NS};
use crate::{monotonic_ns, StageCounters};

/// `vctp/stage/counters`: up to 16 publishers (every stage of a pipeline, and
/// restarted ones before their dead predecessors are cleaned up), history 1 per
/// publisher so a monitor that joins sees each stage's newest sample.
pub const STAGE_COUNTERS: StreamSettings = StreamSettings {
    name: crate::services::STAGE_COUNTERS,
    history_size: 1,
    subscriber_max_buffer_size: 32,
    subscriber_buffer_size: 32,
    max_subscribers: 8,
    max_publishers: 16,
    initial_max_slice_len: 1,
};

impl FixedMessage for StageCounters {
    const SETTINGS: StreamSettings = STAGE_COUNTERS;
    fn set_version(&mut self) {
        self.schema_version = crate::PROTOCOL_VERSION;
    }
}

/// A monitor's side: subscriber (with history) + listener.
pub type CountersSubscriber = FixedSubscriber<StageCounters>;

/// Why a counters sample was not sent.
#[derive(Debug, thiserror::Error)]
pub enum CountersSendError {
    /// The stage's counters do not fit the payload (a programming error).
    #[error("stage counters: {0}")]
    Counters(#[from] CountersError),
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// A stage's side: publishes its [`CounterSource`] on the interval and at exit.
/// Sending never fails the stage: the first error is logged as a warning, later
/// ones at debug level, and counted ([`CountersPublisher::send_errors`]).
#[derive(Debug)]
pub struct CountersPublisher {
    publisher: FixedPublisher<StageCounters>,
    template: StageCounters,
    last_sent: Option<Instant>,
    send_errors: u64,
}

impl CountersPublisher {
    /// Creates the publisher for the stage named `stage` (this process, started now).
    /// Dead stages' publishers are cleaned up first, so that repeated kills and
    /// restarts never exhaust the service's 16 publisher slots.
    pub fn create(node: &Node<ipc::Service>, stage: &str) -> Result<Self, TransportError> {
        let cleaned = open_fixed_service::<StageCounters>(node)?
            .try_cleanup_dead_nodes()
            .cleanups;
        if cleaned > 0 {
            tracing::debug!(cleaned, "cleaned up dead stages on vctp/stage/counters");
        }
        Ok(Self {
            publisher: FixedPublisher::create(node)?,
            template: StageCounters::new(stage, std::process::id(), monotonic_ns()),
            last_sent: None,
            send_errors: 0,
        })
    }

    /// Publishes `source` if [`COUNTERS_INTERVAL_NS`] has passed since the last
    /// sample (or none was sent); returns whether a sample was sent.
    pub fn publish_due(&mut self, source: &impl CounterSource) -> bool {
        let interval = Duration::from_nanos(COUNTERS_INTERVAL_NS);
        if self.last_sent.is_some_and(|t| t.elapsed() < interval) {
            return false;
        }
        self.last_sent = Some(Instant::now());
        self.publisher.cleanup_dead_nodes();
        self.send_logged(source, 0)
    }

    /// Publishes `source` as the stage's last sample (flag `FINAL`); returns
    /// whether it was sent.
    pub fn publish_final(&mut self, source: &impl CounterSource) -> bool {
        self.send_logged(source, counters_flags::FINAL)
    }

    /// Samples that could not be sent.
    pub fn send_errors(&self) -> u64 {
        self.send_errors
    }

    fn send_logged(&mut self, source: &impl CounterSource, flags: u32) -> bool {
        match self.send(source, flags) {
            Ok(()) => true,
            Err(e) => {
                if self.send_errors == 0 {
                    tracing::warn!(error = %e, "stage counters not sent (continuing)");
                } else {
                    tracing::debug!(error = %e, "stage counters not sent");
                }
                self.send_errors += 1;
                false
            }
        }
    }

    fn send(&mut self, source: &impl CounterSource, flags: u32) -> Result<(), CountersSendError> {
        let mut sample = self.template;
        sample.flags = flags;
        source.write_counters(&mut sample)?;
        self.publisher.send(sample)?;
        Ok(())
    }
}
