//! Spread and robustness of a paired finding over the maps (issue 23): the per-map
//! values, min / median / max, an exact two-sided sign test, a seeded percentile
//! bootstrap interval of the mean statistic, and the leave-one-map-out check the
//! paper reports ("the mean advantage remains when any one map is omitted").
//!
//! The maps of a family come from one generator: they are configurations, not
//! independent sites (the paper says the same), so the p-values and intervals
//! describe the spread over these eight variants, not a population.

use super::query::PlanRecord;
use super::report::{f, mean, median, pct, CostKind};
use terrain::scenario::SplitMix64;

/// How a pair of per-map values (method a, comparator b) becomes the statistic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stat {
    /// 100 · (mean a − mean b) / mean b, percent (per map: the map's own change).
    RelChange,
    /// mean a − mean b (per map: a − b).
    Diff,
}

impl Stat {
    /// The statistic over `pairs`.
    pub(crate) fn of(self, pairs: &[(f64, f64)]) -> f64 {
        let (a, b) = (
            mean(pairs.iter().map(|p| p.0)),
            mean(pairs.iter().map(|p| p.1)),
        );
        match self {
            Stat::RelChange => pct(a, b),
            Stat::Diff => a - b,
        }
    }

    /// One map's value.
    pub(crate) fn per_map(self, p: (f64, f64)) -> f64 {
        self.of(&[p])
    }

    /// Formats a value with its unit.
    pub(crate) fn fmt(self, x: f64) -> String {
        match self {
            Stat::RelChange => super::report::sp(x),
            Stat::Diff => super::report::sm(x, "m"),
        }
    }
}

/// Exact two-sided sign test: the probability, under a fair coin, of a split at
/// least as uneven as `pos` : `neg` (ties dropped). 1 when there is nothing to test.
pub(crate) fn sign_test_p(pos: usize, neg: usize) -> f64 {
    let n = pos + neg;
    if n == 0 {
        return 1.0;
    }
    let k = pos.min(neg);
    // P(X ≤ k) for X ~ Bin(n, 1/2), doubled.
    let mut c = 1.0_f64; // C(n, 0)
    let mut tail = 0.0;
    for i in 0..=k {
        if i > 0 {
            c = c * (n - i + 1) as f64 / i as f64;
        }
        tail += c;
    }
    (2.0 * tail / 2f64.powi(n as i32)).min(1.0)
}

/// Resamples of the bootstrap.
pub(crate) const BOOTSTRAP_REPS: usize = 2000;
/// Seed of the bootstrap (fixed: reruns give the same interval).
const BOOTSTRAP_SEED: u64 = 0x5643_5450_4253_0001;

/// A 95 % percentile bootstrap interval of `stat` over the maps (resampled with
/// replacement, [`BOOTSTRAP_REPS`] times, fixed seed).
pub(crate) fn bootstrap_ci(pairs: &[(f64, f64)], stat: Stat) -> (f64, f64) {
    if pairs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = SplitMix64::new(BOOTSTRAP_SEED);
    let n = pairs.len();
    let mut vals: Vec<f64> = (0..BOOTSTRAP_REPS)
        .map(|_| {
            let sample: Vec<(f64, f64)> = (0..n)
                .map(|_| pairs[(rng.next_u64() % n as u64) as usize])
                .collect();
            stat.of(&sample)
        })
        .filter(|v| v.is_finite())
        .collect();
    vals.sort_by(f64::total_cmp);
    if vals.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let at = |q: f64| vals[((q * (vals.len() - 1) as f64).round() as usize).min(vals.len() - 1)];
    (at(0.025), at(0.975))
}

/// The statistic with each map left out in turn.
pub(crate) fn leave_one_out(pairs: &[(f64, f64)], stat: Stat) -> Vec<f64> {
    (0..pairs.len())
        .map(|i| {
            let rest: Vec<(f64, f64)> = pairs
                .iter()
                .enumerate()
                .filter(|&(k, _)| k != i)
                .map(|(_, p)| *p)
                .collect();
            stat.of(&rest)
        })
        .collect()
}

/// The spread of one finding.
#[derive(Debug, Clone)]
pub(crate) struct Spread {
    /// Per-map values, in map order.
    pub per_map: Vec<f64>,
    /// The statistic over all maps.
    pub all: f64,
    /// Smallest, median, largest per-map value.
    pub min_med_max: (f64, f64, f64),
    /// Maps above / below zero by more than `zero`.
    pub pos_neg: (usize, usize),
    /// Two-sided sign-test p.
    pub sign_p: f64,
    /// Bootstrap 95 % interval.
    pub ci: (f64, f64),
    /// Leave-one-out values.
    pub loo: Vec<f64>,
}

impl Spread {
    /// Computes the spread of `stat` over `pairs`; per-map |values| ≤ `zero` are ties.
    pub(crate) fn of(pairs: &[(f64, f64)], stat: Stat, zero: f64) -> Self {
        let per_map: Vec<f64> = pairs.iter().map(|&p| stat.per_map(p)).collect();
        let pos = per_map.iter().filter(|&&v| v > zero).count();
        let neg = per_map.iter().filter(|&&v| v < -zero).count();
        let lo = per_map.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = per_map.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self {
            all: stat.of(pairs),
            min_med_max: (lo, median(per_map.clone()), hi),
            pos_neg: (pos, neg),
            sign_p: sign_test_p(pos, neg),
            ci: bootstrap_ci(pairs, stat),
            loo: leave_one_out(pairs, stat),
            per_map,
        }
    }

    /// How many leave-one-out values keep the sign of the full statistic.
    pub(crate) fn loo_keeps_sign(&self) -> usize {
        self.loo
            .iter()
            .filter(|v| v.signum() == self.all.signum() && **v != 0.0)
            .count()
    }

    /// Range of the leave-one-out values.
    pub(crate) fn loo_range(&self) -> (f64, f64) {
        (
            self.loo.iter().copied().fold(f64::INFINITY, f64::min),
            self.loo.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    /// One Markdown table row: finding, n, min / median / max, + / −, p, CI, LOO.
    pub(crate) fn row(&self, finding: &str, stat: Stat) -> Vec<String> {
        let (lo, med, hi) = self.min_med_max;
        let (l0, l1) = self.loo_range();
        vec![
            finding.to_string(),
            stat.fmt(self.all),
            self.per_map.len().to_string(),
            format!("{} / {} / {}", stat.fmt(lo), stat.fmt(med), stat.fmt(hi)),
            format!("{} / {}", self.pos_neg.0, self.pos_neg.1),
            f(self.sign_p, 4),
            format!("[{}, {}]", stat.fmt(self.ci.0), stat.fmt(self.ci.1)),
            format!(
                "{} … {} ({}/{} keep the sign)",
                stat.fmt(l0),
                stat.fmt(l1),
                self.loo_keeps_sign(),
                self.loo.len()
            ),
        ]
    }
}

/// The spread row of method a against comparator b over the maps both reached:
/// the family cost `kind` as a relative change, or (`length`) the length difference.
pub(crate) fn pair_row(
    label: &str,
    a: &[&PlanRecord],
    b: &[&PlanRecord],
    kind: CostKind,
    length: bool,
) -> Vec<String> {
    let p = super::claims::pair_maps(a, b, kind);
    let (pairs, stat, zero) = if length {
        (&p.length, Stat::Diff, 0.01)
    } else {
        (&p.cost, Stat::RelChange, 0.1)
    };
    Spread::of(pairs, stat, zero).row(label, stat)
}

/// The spread section of a study's report (rows of [`pair_row`]).
pub(crate) fn section(rows: Vec<Vec<String>>) -> String {
    let mut t = super::report::Table::new(&SPREAD_HEADER);
    for r in rows {
        t.row(r);
    }
    format!(
        "## Spread over the maps\n\nPer-map values of each cost and length claim (per map: that map's own change), the exact two-sided sign test over the maps that are not tied, a 95 % percentile bootstrap interval of the all-maps statistic ({BOOTSTRAP_REPS} resamples, fixed seed) and the statistic with each map left out. The eight joint-bank maps come from one generator: configurations, not independent sites.\n\n{}",
        t.render()
    )
}

/// Column titles of [`Spread::row`].
pub(crate) const SPREAD_HEADER: [&str; 8] = [
    "finding",
    "all maps",
    "maps",
    "per map min / median / max",
    "maps + / −",
    "sign test p (two-sided)",
    "bootstrap 95 % CI",
    "leave one map out",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_test_exact_values() {
        assert_eq!(sign_test_p(0, 0), 1.0);
        // 8 : 0 → 2 / 256.
        assert!((sign_test_p(8, 0) - 2.0 / 256.0).abs() < 1e-12);
        assert!((sign_test_p(0, 8) - 2.0 / 256.0).abs() < 1e-12);
        // 7 : 1 → 2 · 9 / 256.
        assert!((sign_test_p(7, 1) - 18.0 / 256.0).abs() < 1e-12);
        // 4 : 0 → 2 / 16.
        assert!((sign_test_p(4, 0) - 0.125).abs() < 1e-12);
        assert_eq!(sign_test_p(4, 4), 1.0);
    }

    #[test]
    fn statistics_leave_one_out_and_bootstrap() {
        let pairs = [(1.0, 2.0), (1.0, 2.0), (3.0, 2.0), (1.0, 2.0)];
        assert!((Stat::RelChange.of(&pairs) - -25.0).abs() < 1e-12);
        assert!((Stat::Diff.of(&pairs) - -0.5).abs() < 1e-12);
        let loo = leave_one_out(&pairs, Stat::Diff);
        assert_eq!(loo.len(), 4);
        assert!((loo[2] - -1.0).abs() < 1e-12); // dropping the one worse map
        assert!((loo[0] - (5.0 / 3.0 - 2.0)).abs() < 1e-12);
        let s = Spread::of(&pairs, Stat::Diff, 0.01);
        assert_eq!(s.pos_neg, (1, 3));
        assert_eq!(s.min_med_max.0, -1.0);
        assert_eq!(s.min_med_max.2, 1.0);
        assert_eq!(s.loo_keeps_sign(), 4);
        let (lo, hi) = s.ci;
        assert!(lo <= s.all && s.all <= hi && lo >= -1.0 && hi <= 1.0);
        // Seeded: the same interval every time.
        assert_eq!(bootstrap_ci(&pairs, Stat::Diff), s.ci);
        assert!(bootstrap_ci(&[], Stat::Diff).0.is_nan());
        // One map decides the sign: leaving it out flips it.
        let one = [(1.0, 1.0), (1.0, 1.0), (0.0, 1.0)];
        let s = Spread::of(&one, Stat::Diff, 0.01);
        assert_eq!(s.loo_keeps_sign(), 2);
        assert_eq!(s.row("x", Stat::Diff).len(), SPREAD_HEADER.len());
    }
}
