//! Which vehicle pose is *current* (docs/ipc.md §4.9): the newest accepted pose,
//! while it is fresh (age by its `sent_ns`, CLOCK_MONOTONIC) and not `Invalid`.
//! Pure: the caller passes the clock. A late-joining publisher simply starts being
//! current with its first pose; a dead one (kill -9) stops being current when its
//! newest pose ages; each loss is reported once.

use crate::planner::Pose;
use ipc_types::VehiclePose;

/// Default largest age of a current pose, ns (500 ms: ten periods of a 20 Hz
/// localiser).
pub(crate) const DEFAULT_MAX_POSE_AGE_NS: u64 = 500_000_000;

/// A change of the current pose's availability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PoseTransition {
    /// Nothing changed.
    None,
    /// A current pose exists again (or for the first time).
    Fresh,
    /// The current pose was lost: aged, or the newest is `Invalid`.
    Lost,
}

/// Tracks the newest pose and whether it is current.
#[derive(Debug, Clone, Default)]
pub(crate) struct PoseWatch {
    newest: Option<VehiclePose>,
    max_age_ns: u64,
    was_current: bool,
}

impl PoseWatch {
    /// A watch that considers a pose current for `max_age_ns` after its `sent_ns`.
    pub(crate) fn new(max_age_ns: u64) -> Self {
        Self {
            newest: None,
            max_age_ns,
            was_current: false,
        }
    }

    /// Takes a pose that passed [`VehiclePose::check`] (the newest received wins).
    pub(crate) fn observe(&mut self, pose: VehiclePose) {
        self.newest = Some(pose);
    }

    /// The current pose at monotonic time `now_ns`, and how availability changed
    /// since the last call.
    pub(crate) fn current(&mut self, now_ns: u64) -> (Option<Pose>, PoseTransition) {
        let current = self
            .newest
            .filter(|p| p.is_usable() && now_ns.saturating_sub(p.sent_ns) <= self.max_age_ns)
            .map(|p| Pose {
                x_m: p.x_m,
                y_m: p.y_m,
                psi_rad: p.psi_rad,
            });
        let transition = match (self.was_current, current.is_some()) {
            (false, true) => PoseTransition::Fresh,
            (true, false) => PoseTransition::Lost,
            _ => PoseTransition::None,
        };
        self.was_current = current.is_some();
        (current, transition)
    }

    /// The newest pose received (current or not).
    pub(crate) fn newest(&self) -> Option<&VehiclePose> {
        self.newest.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::{Direction, PoseQuality};

    fn pose_at(sent_ns: u64) -> VehiclePose {
        VehiclePose {
            sent_ns,
            ..VehiclePose::new(1.0, 2.0, 0.3, 1.0, Direction::Forward)
        }
    }

    #[test]
    fn no_pose_then_fresh_then_stale_then_fresh_again() {
        let mut w = PoseWatch::new(500);
        assert_eq!(w.current(0), (None, PoseTransition::None));
        w.observe(pose_at(1_000));
        let (p, t) = w.current(1_200);
        assert_eq!(t, PoseTransition::Fresh);
        assert_eq!(p.map(|p| p.x_m), Some(1.0));
        assert_eq!(w.current(1_500).1, PoseTransition::None);
        // The publisher died: nothing new, the pose ages.
        assert_eq!(w.current(1_501), (None, PoseTransition::Lost));
        assert_eq!(w.current(9_999), (None, PoseTransition::None));
        // A new publisher (late join / restart).
        w.observe(pose_at(10_000));
        assert_eq!(w.current(10_001).1, PoseTransition::Fresh);
    }

    #[test]
    fn an_invalid_pose_is_no_pose() {
        let mut w = PoseWatch::new(500);
        w.observe(pose_at(0));
        assert_eq!(w.current(0).1, PoseTransition::Fresh);
        w.observe(VehiclePose {
            quality: PoseQuality::Invalid.code(),
            ..pose_at(10)
        });
        assert_eq!(w.current(10), (None, PoseTransition::Lost));
        assert!(w.newest().is_some());
    }
}
