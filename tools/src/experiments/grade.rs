//! Graded verdicts, declared before the numbers (issue 23): every claim of the paper
//! that a study checks carries the paper's value and a band fixed in code before any
//! run. A measurement is *reproduced* (the paper's sign and a magnitude within the
//! band), *direction only* (the sign right, the magnitude outside the band) or *not
//! reproduced*. Identities the scene guarantees are *by construction*: detected from
//! the measured field or route (a uniform K; a Baseline route already at the map's
//! cost floor), listed apart and never counted. Calibration rows are not verdicts.

use super::report::{f, Table};
use std::fmt::Write as _;

/// The grade of one claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Grade {
    /// The paper's sign and a magnitude within the declared band.
    Reproduced,
    /// The paper's sign (or majority), magnitude outside the band.
    DirectionOnly,
    /// Neither.
    NotReproduced,
}

impl Grade {
    /// The word used in the reports.
    pub(crate) fn word(self) -> &'static str {
        match self {
            Grade::Reproduced => "reproduced",
            Grade::DirectionOnly => "direction only",
            Grade::NotReproduced => "not reproduced",
        }
    }
}

/// How close a measurement must be to the paper's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Band {
    /// A signed change: reproduced when |ours − paper| ≤ `frac`·|paper| (inclusive)
    /// with the paper's sign; |ours| ≤ `zero` counts as no change (no sign).
    Relative {
        /// Allowed relative deviation from the paper's value.
        frac: f64,
        /// Below this magnitude a change has no sign.
        zero: f64,
        /// Unit of `zero` (words only).
        unit: &'static str,
    },
    /// A value the paper calls "almost unchanged": reproduced when |ours − paper| ≤
    /// `tol`; there is no direction to get right.
    Near {
        /// Allowed absolute deviation.
        tol: f64,
    },
    /// A count of maps out of `n`: reproduced within `within` maps of the paper's;
    /// direction only when on the paper's side of n/2 (a majority either way) and
    /// zero only where the paper's is (none is not the direction of a minority).
    Count {
        /// Maps the count is out of.
        n: usize,
        /// Allowed deviation, maps.
        within: usize,
    },
    /// A count of outcomes with no direction to get right (how many of the paper's
    /// reveal cases had no initial route): reproduced within `within`, else not.
    Tally {
        /// Allowed deviation.
        within: usize,
    },
    /// A qualitative claim the paper gives no number for (an ordering: "turn cost is
    /// higher"): reproduced when it holds (ours = 1), not reproduced otherwise (0).
    /// There is no magnitude, so never direction only.
    Holds,
}

/// Cost changes, percent: ±35 % of the paper's change; |Δ| < 0.1 % is no change.
pub(crate) const COST_BAND: Band = Band::Relative {
    frac: 0.35,
    zero: 0.1,
    unit: "%",
};
/// Length changes, m: ±40 % of the paper's change; |Δ| < 0.01 m is no change.
pub(crate) const LENGTH_BAND: Band = Band::Relative {
    frac: 0.40,
    zero: 0.01,
    unit: "m",
};
/// "Almost unchanged" accumulated cost, percent: within 5 percentage points.
pub(crate) const NEAR_BAND: Band = Band::Near { tol: 5.0 };
/// Map counts: within one map.
pub(crate) const fn count_band(n: usize) -> Band {
    Band::Count { n, within: 1 }
}

/// The band of a count claim `paper` of `n` maps: within one map, except a claim
/// about every map ("every map improves", "any one map omitted"), which needs all.
pub(crate) fn count_band_for(paper: f64, n: usize) -> Band {
    if paper >= n as f64 {
        Band::Count { n, within: 0 }
    } else {
        count_band(n)
    }
}

/// Floating-point slack at the band edges (a value printed at the edge is inside).
const EDGE_EPS: f64 = 1e-9;

/// The sign of `x` with a dead zone: 0 when |x| ≤ zero.
fn sign(x: f64, zero: f64) -> i8 {
    if x > zero {
        1
    } else if x < -zero {
        -1
    } else {
        0
    }
}

/// Grades `ours` against `paper` in `band`. Non-finite measurements are not
/// reproduced.
pub(crate) fn grade(paper: f64, ours: f64, band: Band) -> Grade {
    if !ours.is_finite() {
        return Grade::NotReproduced;
    }
    match band {
        Band::Relative { frac, zero, .. } => {
            let s = sign(paper, zero);
            if s == 0 || sign(ours, zero) != s {
                Grade::NotReproduced
            } else if (ours - paper).abs() <= frac * paper.abs() + EDGE_EPS {
                Grade::Reproduced
            } else {
                Grade::DirectionOnly
            }
        }
        Band::Near { tol } => {
            if (ours - paper).abs() <= tol + EDGE_EPS {
                Grade::Reproduced
            } else {
                Grade::NotReproduced
            }
        }
        Band::Count { n, within } => {
            if (ours - paper).abs() <= within as f64 + EDGE_EPS {
                Grade::Reproduced
            } else {
                // Direction: on the paper's side of half the maps, and a count only
                // where the paper has one (0 of 9 is not the direction of 4 of 9).
                let half = n as f64 / 2.0;
                let side = |v: f64| sign(v - half, EDGE_EPS);
                let some = |v: f64| sign(v, EDGE_EPS);
                if side(paper) != 0 && side(ours) == side(paper) && some(ours) == some(paper) {
                    Grade::DirectionOnly
                } else {
                    Grade::NotReproduced
                }
            }
        }
        Band::Tally { within } => {
            if (ours - paper).abs() <= within as f64 + EDGE_EPS {
                Grade::Reproduced
            } else {
                Grade::NotReproduced
            }
        }
        Band::Holds => {
            if ours >= 0.5 {
                Grade::Reproduced
            } else {
                Grade::NotReproduced
            }
        }
    }
}

/// The band in words, e.g. "±35 % of the paper's", "within 1 map".
pub(crate) fn band_words(band: Band) -> String {
    match band {
        Band::Relative { frac, zero, unit } => {
            format!(
                "±{:.0} % of the paper's (|Δ| ≤ {zero} {unit} is no change)",
                frac * 100.0
            )
        }
        Band::Near { tol } => format!("within ±{tol} percentage points of the paper's"),
        Band::Count { n, within } => format!("within {within} of the paper's (of {n})"),
        Band::Tally { within } => {
            format!("within {within} of the paper's (a count with no direction)")
        }
        Band::Holds => "qualitative (the paper gives no number): holds or not".to_string(),
    }
}

/// One graded claim: the paper's statement, its value and ours.
#[derive(Debug, Clone)]
pub(crate) struct Graded {
    /// Short id (e.g. `CP1`), stable across runs.
    pub id: &'static str,
    /// The paper's statement.
    pub claim: String,
    /// The paper's value and ours, formatted with units.
    pub paper: String,
    /// Our value, formatted.
    pub ours: String,
    /// Band in words.
    pub band: String,
    /// The grade.
    pub grade: Grade,
    /// Why, when not reproduced or direction only (may be empty).
    pub note: String,
}

/// A claim that holds because the scene guarantees it; never counted.
#[derive(Debug, Clone)]
pub(crate) struct ByConstruction {
    /// The paper's statement.
    pub claim: String,
    /// What guarantees it (measured: e.g. "K spans 0.0000 over the field").
    pub reason: String,
    /// What we measured.
    pub measured: String,
}

/// One calibration row: a calibrated (or placeholder) input and its check.
#[derive(Debug, Clone)]
pub(crate) struct Calibration {
    /// The input and its value.
    pub input: String,
    /// The paper's row it was fitted on (or why there is none).
    pub fitted_on: String,
    /// The paper's value.
    pub paper: String,
    /// Ours.
    pub ours: String,
    /// Whether the check passes (None: nothing to check).
    pub matches: Option<bool>,
    /// Remarks.
    pub note: String,
}

/// Whether a method's field is uniform: every admissible K within `tol` of each
/// other (so it prices distance only, a constant multiple of Baseline's cost).
/// Returns the span (hi − lo) and whether it is within `tol`.
pub(crate) fn uniform(ks: impl IntoIterator<Item = f32>, tol: f32) -> (f32, bool) {
    let (lo, hi) = ks
        .into_iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), k| (lo.min(k), hi.max(k)));
    if lo > hi {
        return (0.0, false);
    }
    (hi - lo, hi - lo <= tol)
}

/// Whether a tie on a map is by construction: the shortest (Baseline) route already
/// has the map's lowest possible family cost (`floor`), so no route can be cheaper.
pub(crate) fn tie_by_construction(baseline_cost: f64, floor: f64, tol: f64) -> bool {
    baseline_cost.is_finite() && floor.is_finite() && baseline_cost <= floor + tol
}

/// Counts of the grades (by-construction entries are never in `graded`).
pub(crate) fn tally(graded: &[Graded]) -> (usize, usize, usize) {
    let c = |g: Grade| graded.iter().filter(|x| x.grade == g).count();
    (
        c(Grade::Reproduced),
        c(Grade::DirectionOnly),
        c(Grade::NotReproduced),
    )
}

/// The verdict table.
pub(crate) fn render_graded(graded: &[Graded]) -> String {
    let mut t = Table::new(&[
        "id",
        "paper's claim",
        "paper",
        "ours",
        "band",
        "grade",
        "why",
    ]);
    for g in graded {
        t.row(vec![
            g.id.to_string(),
            g.claim.clone(),
            g.paper.clone(),
            g.ours.clone(),
            g.band.clone(),
            format!("**{}**", g.grade.word()),
            g.note.clone(),
        ]);
    }
    t.render()
}

/// The by-construction table.
pub(crate) fn render_by_construction(items: &[ByConstruction]) -> String {
    let mut t = Table::new(&["paper's claim", "guaranteed by", "measured"]);
    for b in items {
        t.row(vec![b.claim.clone(), b.reason.clone(), b.measured.clone()]);
    }
    t.render()
}

/// The calibration table.
pub(crate) fn render_calibration(items: &[Calibration]) -> String {
    let mut t = Table::new(&["input", "fitted on", "paper", "ours", "check", "note"]);
    for c in items {
        t.row(vec![
            c.input.clone(),
            c.fitted_on.clone(),
            c.paper.clone(),
            c.ours.clone(),
            match c.matches {
                Some(true) => "matches".to_string(),
                Some(false) => "**does not match**".to_string(),
                None => "—".to_string(),
            },
            c.note.clone(),
        ]);
    }
    t.render()
}

/// The declared rule, printed above the numbers.
pub(crate) fn rule_text() -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Grades (declared in `tools/src/experiments/grade.rs` before any run): **reproduced** — the paper's sign and a magnitude within the band; **direction only** — the sign (or, for map counts, the paper's side of half the maps, and a count only where the paper has one) right, the magnitude outside the band; **not reproduced** — otherwise. Bands: cost changes {}; length changes {}; \"almost unchanged\" {}; map counts within {} map, but a claim about every map (\"every map improves\") needs every map. **By construction** — identities the scene guarantees, detected from the measured field (a uniform K: the method prices distance only) or route (Baseline's route within {} of the map's cost floor, the cheapest surface present): listed apart, never counted. Calibration rows are in their own table and never counted.",
        band_words(COST_BAND),
        band_words(LENGTH_BAND),
        band_words(NEAR_BAND),
        1,
        f(FLOOR_TOL, 4)
    );
    s
}

/// Tolerance of the cost-floor test.
pub(crate) const FLOOR_TOL: f64 = 1e-4;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_band_grades_and_edges() {
        // −39.3 % with ±35 %: the band is [−53.055, −25.545].
        assert_eq!(grade(-39.3, -39.3, COST_BAND), Grade::Reproduced);
        assert_eq!(grade(-39.3, -53.055, COST_BAND), Grade::Reproduced);
        assert_eq!(grade(-39.3, -25.545, COST_BAND), Grade::Reproduced);
        assert_eq!(grade(-39.3, -53.06, COST_BAND), Grade::DirectionOnly);
        assert_eq!(grade(-39.3, -25.54, COST_BAND), Grade::DirectionOnly);
        assert_eq!(grade(-39.3, -66.9, COST_BAND), Grade::DirectionOnly);
        assert_eq!(grade(-39.3, -0.7, COST_BAND), Grade::DirectionOnly);
        // Wrong sign, no change, not measured.
        assert_eq!(grade(-39.3, 3.0, COST_BAND), Grade::NotReproduced);
        assert_eq!(grade(-39.3, -0.05, COST_BAND), Grade::NotReproduced);
        assert_eq!(grade(-39.3, f64::NAN, COST_BAND), Grade::NotReproduced);
        // Lengths: +14.31 m ± 40 % is [8.586, 20.034].
        assert_eq!(grade(14.31, 8.586, LENGTH_BAND), Grade::Reproduced);
        assert_eq!(grade(14.31, 8.58, LENGTH_BAND), Grade::DirectionOnly);
        assert_eq!(grade(14.31, 6.49, LENGTH_BAND), Grade::DirectionOnly);
        assert_eq!(grade(-0.88, 0.48, LENGTH_BAND), Grade::NotReproduced);
        assert_eq!(grade(0.58, 0.005, LENGTH_BAND), Grade::NotReproduced);
        assert_eq!(grade(0.58, 0.81, LENGTH_BAND), Grade::Reproduced);
        assert_eq!(grade(0.58, 1.01, LENGTH_BAND), Grade::DirectionOnly);
        // A paper value without a sign cannot be reproduced in a Relative band.
        assert_eq!(grade(0.0, 0.0, COST_BAND), Grade::NotReproduced);
    }

    #[test]
    fn near_band_has_no_direction() {
        assert_eq!(grade(-0.5, -0.5, NEAR_BAND), Grade::Reproduced);
        assert_eq!(grade(-0.5, 4.5, NEAR_BAND), Grade::Reproduced);
        assert_eq!(grade(-0.5, -5.5, NEAR_BAND), Grade::Reproduced);
        assert_eq!(grade(-0.5, -5.51, NEAR_BAND), Grade::NotReproduced);
        assert_eq!(grade(-0.5, -18.6, NEAR_BAND), Grade::NotReproduced);
    }

    #[test]
    fn count_band_within_one_then_majority() {
        let b = count_band(8);
        assert_eq!(grade(7.0, 8.0, b), Grade::Reproduced);
        assert_eq!(grade(7.0, 6.0, b), Grade::Reproduced);
        assert_eq!(grade(7.0, 5.0, b), Grade::DirectionOnly);
        assert_eq!(grade(7.0, 4.0, b), Grade::NotReproduced); // not a majority
        assert_eq!(grade(8.0, 4.0, b), Grade::NotReproduced);
        assert_eq!(grade(4.0, 4.0, count_band(4)), Grade::Reproduced);
        assert_eq!(grade(4.0, 2.0, count_band(4)), Grade::NotReproduced);
        assert_eq!(grade(0.0, 0.0, count_band(4)), Grade::Reproduced);
        // A claim about every map needs every map; one of eight short is direction only.
        assert_eq!(count_band_for(8.0, 8), Band::Count { n: 8, within: 0 });
        assert_eq!(count_band_for(7.0, 8), count_band(8));
        assert_eq!(
            grade(8.0, 7.0, count_band_for(8.0, 8)),
            Grade::DirectionOnly
        );
        assert_eq!(grade(8.0, 8.0, count_band_for(8.0, 8)), Grade::Reproduced);
        assert_eq!(grade(7.0, 8.0, count_band_for(7.0, 8)), Grade::Reproduced);
        assert_eq!(
            grade(4.0, 3.0, count_band_for(4.0, 4)),
            Grade::DirectionOnly
        );
        // A minority count: 1 of 8 against 3 is direction only, none is not, and
        // some against the paper's none is not either.
        assert_eq!(grade(3.0, 1.0, b), Grade::DirectionOnly);
        assert_eq!(grade(3.0, 0.0, b), Grade::NotReproduced);
        assert_eq!(grade(0.0, 3.0, b), Grade::NotReproduced);
        assert_eq!(grade(0.0, 1.0, b), Grade::Reproduced);
    }

    #[test]
    fn tally_and_holds_have_no_direction() {
        let t = Band::Tally { within: 1 };
        assert_eq!(grade(3.0, 3.0, t), Grade::Reproduced);
        assert_eq!(grade(3.0, 4.0, t), Grade::Reproduced);
        assert_eq!(grade(3.0, 2.0, t), Grade::Reproduced);
        // Out of the band is not reproduced, whichever side: no majority rule.
        assert_eq!(grade(3.0, 0.0, t), Grade::NotReproduced);
        assert_eq!(grade(36.0, 0.0, t), Grade::NotReproduced);
        assert_eq!(grade(15.0, 54.0, t), Grade::NotReproduced);
        assert_eq!(grade(1.0, 1.0, Band::Holds), Grade::Reproduced);
        assert_eq!(grade(1.0, 0.0, Band::Holds), Grade::NotReproduced);
        assert_eq!(grade(1.0, f64::NAN, Band::Holds), Grade::NotReproduced);
        assert!(band_words(t).contains("no direction"));
        assert!(band_words(Band::Holds).contains("no number"));
    }

    #[test]
    fn by_construction_detection() {
        // A uniform field (Heading average on a plane) and a varying one.
        assert_eq!(uniform([3.5f32, 3.5, 3.5], 1e-3), (0.0, true));
        let (span, u) = uniform([1.0f32, 1.2, 3.0], 1e-3);
        assert!(!u && (span - 2.0).abs() < 1e-6);
        assert!(!uniform(std::iter::empty(), 1e-3).1);
        // Ties: the straight route already at the floor (dirt only) or not.
        assert!(tie_by_construction(0.119, 0.119, FLOOR_TOL));
        assert!(tie_by_construction(0.11905, 0.119, FLOOR_TOL));
        assert!(!tie_by_construction(0.229, 0.119, FLOOR_TOL));
        assert!(!tie_by_construction(f64::NAN, 0.119, FLOOR_TOL));
    }

    #[test]
    fn tables_and_tally() {
        let g = |grade| Graded {
            id: "X",
            claim: "c".into(),
            paper: "1".into(),
            ours: "2".into(),
            band: "b".into(),
            grade,
            note: String::new(),
        };
        let v = [
            g(Grade::Reproduced),
            g(Grade::DirectionOnly),
            g(Grade::DirectionOnly),
            g(Grade::NotReproduced),
        ];
        assert_eq!(tally(&v), (1, 2, 1));
        assert!(render_graded(&v).contains("| X | c | 1 | 2 | b | **direction only** |  |"));
        let c = Calibration {
            input: "i".into(),
            fitted_on: "r".into(),
            paper: "p".into(),
            ours: "o".into(),
            matches: Some(false),
            note: String::new(),
        };
        assert!(render_calibration(&[c]).contains("**does not match**"));
        assert!(rule_text().contains("±35 %") && rule_text().contains("±40 %"));
    }
}
