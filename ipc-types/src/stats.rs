//! The one percentile definition behind every latency and timing figure (the
//! launcher's summary, `vctp stress`, `vctp bench`, the IPC latency example):
//! nearest rank. The q-quantile of n finite values sorted ascending is the value
//! at rank ⌈q·n⌉ (1-based, clamped to 1..n): p50 of an even count is the lower
//! middle value, p100 the maximum; nothing is interpolated.

/// The `q`-quantile (0 ≤ q ≤ 1) of `values` by nearest rank, ignoring non-finite
/// values; NaN when none is left.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    percentile_sorted(&v, q)
}

/// [`percentile`] of values already sorted ascending and finite.
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let n = sorted.len();
    let rank = ((q.clamp(0.0, 1.0) * n as f64).ceil() as usize).clamp(1, n);
    sorted[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank() {
        let v = [5.0, 1.0, 3.0, 2.0, f64::NAN, 4.0];
        assert_eq!(percentile(&v, 0.5), 3.0);
        assert_eq!(percentile(&v, 1.0), 5.0);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&[1.0, 2.0], 0.5), 1.0);
        assert_eq!(
            percentile(&(1..=100).map(f64::from).collect::<Vec<_>>(), 0.99),
            99.0
        );
        assert!(percentile(&[], 0.5).is_nan());
    }
}
