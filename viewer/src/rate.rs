//! Rate limits of the view (pure; the caller passes the time).
//!
//! A full grid on every cost update would be too much for a viewer (a 200 × 120
//! grid is ≈ 130 kB of JSON per layer): grids go out at most [`GRID_HZ`] per
//! second, scenes at most [`SCENE_HZ`], and everything is sent again every
//! [`REFRESH_S`] seconds (and when a WebSocket client subscribes) so that a late
//! viewer, or a seek in a recording, finds the current state.

/// Default grid publishing rate, Hz.
pub const GRID_HZ: f64 = 2.0;
/// Default scene publishing rate (route, vehicle), Hz.
pub const SCENE_HZ: f64 = 10.0;
/// Default period of the full refresh, s.
pub const REFRESH_S: f64 = 5.0;

/// Lets an action through at most once per interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Throttle {
    interval_ns: u64,
    last_ns: Option<u64>,
}

impl Throttle {
    /// At most once per `interval_ns` nanoseconds (0: always).
    pub fn new(interval_ns: u64) -> Self {
        Self {
            interval_ns,
            last_ns: None,
        }
    }

    /// At most `hz` times per second (`hz` > 0; otherwise never limited).
    pub fn per_second(hz: f64) -> Self {
        let ns = if hz.is_finite() && hz > 0.0 {
            (1e9 / hz) as u64
        } else {
            0
        };
        Self::new(ns)
    }

    /// Whether the action may run at `now_ns`; if so, it counts as run.
    pub fn ready(&mut self, now_ns: u64) -> bool {
        let due = self
            .last_ns
            .is_none_or(|last| now_ns.saturating_sub(last) >= self.interval_ns);
        if due {
            self.last_ns = Some(now_ns);
        }
        due
    }

    /// Whether the action would be let through at `now_ns` (nothing recorded).
    pub fn would_pass(&self, now_ns: u64) -> bool {
        self.last_ns
            .is_none_or(|last| now_ns.saturating_sub(last) >= self.interval_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn two_hertz_lets_one_through_per_half_second() {
        let mut t = Throttle::per_second(2.0);
        assert!(t.ready(0));
        assert!(!t.ready(499_999_999));
        assert!(t.ready(500_000_000));
        assert!(!t.would_pass(600_000_000));
        assert!(t.would_pass(1_000_000_000));
    }

    proptest! {
        #[test]
        fn never_more_than_the_rate(hz in 0.5f64..50.0, steps in proptest::collection::vec(0u64..200_000_000, 1..200)) {
            let mut t = Throttle::per_second(hz);
            let (mut now, mut passed) = (0u64, 0u64);
            for s in &steps {
                now += s;
                passed += u64::from(t.ready(now));
            }
            let allowed = (now as f64 * hz / 1e9).floor() as u64 + 1;
            prop_assert!(passed <= allowed, "{passed} > {allowed}");
        }
    }
}
