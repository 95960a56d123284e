//! When each increment is due, relative to the start of playback.

use std::time::Duration;

/// Offset from the start of playback at which an increment stamped `stamp_ns` is
/// due, for a recording whose first increment is stamped `first_ns`, at playback
/// `rate` (1.0 = recorded speed). `rate == 0` (as fast as possible) gives
/// `Duration::ZERO`. Stamps before `first_ns` are due at once.
pub fn due_offset(first_ns: u64, stamp_ns: u64, rate: f64) -> Duration {
    if !(rate.is_finite() && rate > 0.0) {
        return Duration::ZERO;
    }
    let recorded_ns = stamp_ns.saturating_sub(first_ns) as f64;
    Duration::from_secs_f64((recorded_ns / rate) * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_speed_and_scaled() {
        assert_eq!(due_offset(1_000, 1_000, 1.0), Duration::ZERO);
        assert_eq!(
            due_offset(1_000_000_000, 3_000_000_000, 1.0),
            Duration::from_secs(2)
        );
        assert_eq!(
            due_offset(1_000_000_000, 3_000_000_000, 2.0),
            Duration::from_secs(1)
        );
        assert_eq!(due_offset(0, 1_000_000_000, 0.5), Duration::from_secs(2));
    }

    #[test]
    fn fast_and_out_of_order() {
        assert_eq!(due_offset(0, 5_000_000_000, 0.0), Duration::ZERO);
        assert_eq!(due_offset(5, 1, 1.0), Duration::ZERO);
    }
}
