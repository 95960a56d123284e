//! `vctp/vehicle/pose`: a fixed-size [`VehiclePose`] payload without user header
//! (docs/ipc.md §4.9): whatever localises the vehicle publishes, plannerd and any
//! client subscribe and use the newest pose.

use super::fixed::{FixedPublisher, FixedSubscriber};
use super::{StreamSettings, TransportError};
use crate::VehiclePose;

/// `vctp/vehicle/pose` (fixed-size [`VehiclePose`]). Up to 4 publishers, so a
/// restarted localiser can join before a crashed one has been cleaned up.
pub const VEHICLE_POSE: StreamSettings = StreamSettings {
    name: crate::services::VEHICLE_POSE,
    history_size: 1,
    subscriber_max_buffer_size: 16,
    subscriber_buffer_size: 16,
    max_subscribers: 8,
    max_publishers: 4,
    initial_max_slice_len: 1,
};

/// A localiser's side: publisher + notifier; stamps version, `seq` and `sent_ns`.
pub type PosePublisher = FixedPublisher<VehiclePose>;

/// A consumer's side: subscriber (with history) + listener.
pub type PoseSubscriber = FixedSubscriber<VehiclePose>;

/// What [`PoseSubscriber::take_newest`] received.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PoseBatch {
    /// The newest pose that passed [`VehiclePose::check`].
    pub newest: Option<VehiclePose>,
    /// Poses that passed the check.
    pub accepted: u64,
    /// Poses refused by the check.
    pub refused: u64,
}

impl PoseSubscriber {
    /// The newest **valid** pose received since the last call (older ones are
    /// dropped), with the counts of accepted and refused ones. Also drains the
    /// listener.
    pub fn take_newest(&self) -> Result<PoseBatch, TransportError> {
        let mut batch = PoseBatch::default();
        for p in self.take_all()? {
            if p.check().is_ok() {
                batch.newest = Some(p);
                batch.accepted += 1;
            } else {
                batch.refused += 1;
            }
        }
        Ok(batch)
    }
}
