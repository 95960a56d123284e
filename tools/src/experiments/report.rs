//! Aggregation and Markdown helpers shared by the studies: per-method summaries over
//! the common goal-reaching trials, paired comparisons (improved / tied / worsened),
//! identical-path tests, tables and one-line verdicts.

use super::query::PlanRecord;
use std::fmt::Write as _;

/// Which family cost a summary uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum CostKind {
    /// T̄_known (surface tests).
    Surface,
    /// F̄ (cross-slope routing).
    Attitude,
}

impl CostKind {
    /// The cost of a record.
    pub(super) fn of(self, r: &PlanRecord) -> Option<f64> {
        match self {
            CostKind::Surface => r.row.t_known,
            CostKind::Attitude => r.row.f_bar,
        }
    }

    /// The accumulated cost (cost × L) of a record, cost-metres.
    pub(super) fn acc(self, r: &PlanRecord) -> Option<f64> {
        match self {
            CostKind::Surface => r.row.t_acc,
            CostKind::Attitude => r.row.f_acc,
        }
    }

    /// Symbol for tables.
    pub(super) fn symbol(self) -> &'static str {
        match self {
            CostKind::Surface => "T̄_known",
            CostKind::Attitude => "F̄",
        }
    }
}

/// Mean of the values (NaN when empty).
pub(super) fn mean(v: impl IntoIterator<Item = f64>) -> f64 {
    let (s, n) = v
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// Median of the values (NaN when empty); the same helper as the benchmarks.
pub(super) use crate::bench::median_ms as median;

/// Relative change of `new` against `old`, percent.
pub(super) fn pct(new: f64, old: f64) -> f64 {
    100.0 * (new - old) / old
}

/// Summary of one method over a set of trials.
#[derive(Debug, Clone)]
pub(super) struct Summary {
    /// Trials.
    pub n: usize,
    /// Goal attainment, percent.
    pub goal_pct: f64,
    /// Mean L over the common goal-reaching trials, m.
    pub length_m: f64,
    /// Mean family cost over the common trials.
    pub cost: f64,
    /// Mean Q_Θ over the common trials.
    pub q: f64,
    /// Mean C_S / C_Z over the common trials.
    pub coverage: (f64, f64),
    /// Mean accumulated family cost, cost-metres.
    pub acc: f64,
    /// Mean F̄ and T̄_known over the common trials (both, whatever the family cost).
    pub f_bar: f64,
    /// Mean T̄_known over the common trials.
    pub t_known: f64,
    /// Mean Ḡ over the common trials.
    pub g_bar: f64,
    /// Fine-check violations over all trials.
    pub violations: u32,
    /// Largest start offset / final goal distance over the routes, m.
    pub max_start_offset_m: f64,
    /// Largest final goal distance, m.
    pub max_goal_distance_m: f64,
}

/// Summarises `records` (one method's trials), averaging over the trials whose
/// index is in `common` (the trials every compared method reached).
pub(super) fn summarise(records: &[&PlanRecord], common: &[usize], kind: CostKind) -> Summary {
    let sel: Vec<&PlanRecord> = common
        .iter()
        .filter_map(|&i| records.get(i).copied())
        .collect();
    let reached = records.iter().filter(|r| r.row.reached).count();
    let fold_max = |f: &dyn Fn(&PlanRecord) -> Option<f64>| {
        records.iter().filter_map(|r| f(r)).fold(0.0_f64, f64::max)
    };
    Summary {
        n: records.len(),
        goal_pct: if records.is_empty() {
            f64::NAN
        } else {
            100.0 * reached as f64 / records.len() as f64
        },
        length_m: mean(sel.iter().map(|r| r.row.length_m)),
        cost: mean(sel.iter().filter_map(|r| kind.of(r))),
        q: mean(sel.iter().filter_map(|r| r.row.q)),
        coverage: (
            mean(sel.iter().map(|r| r.row.c_s)),
            mean(sel.iter().map(|r| r.row.c_z)),
        ),
        acc: mean(sel.iter().filter_map(|r| kind.acc(r))),
        f_bar: mean(sel.iter().filter_map(|r| r.row.f_bar)),
        t_known: mean(sel.iter().filter_map(|r| r.row.t_known)),
        g_bar: mean(sel.iter().map(|r| r.row.g_bar)),
        violations: records.iter().map(|r| r.row.violations).sum(),
        max_start_offset_m: fold_max(&|r| r.row.start_offset_m),
        max_goal_distance_m: fold_max(&|r| r.row.goal_distance_m),
    }
}

/// Indices reached by every one of the method record lists (same trial order).
pub(super) fn common_reached(lists: &[Vec<&PlanRecord>]) -> Vec<usize> {
    let n = lists.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .filter(|&i| lists.iter().all(|l| l[i].row.reached))
        .collect()
}

/// Two routes are the same path: equal length of pose lists and every position
/// within 1 mm.
pub(super) fn same_path(a: &PlanRecord, b: &PlanRecord) -> bool {
    a.route.len() == b.route.len()
        && !a.route.is_empty()
        && a.route
            .iter()
            .zip(&b.route)
            .all(|(p, q)| (p[0] - q[0]).abs() < 1e-3 && (p[1] - q[1]).abs() < 1e-3)
}

/// Paired comparison of method `a` against comparator `b` over common trials.
#[derive(Debug, Clone, Default)]
pub(super) struct Paired {
    /// Maps where a's cost is lower by more than the tie tolerance.
    pub improved: usize,
    /// Maps within the tie tolerance.
    pub tied: usize,
    /// Maps where a's cost is higher.
    pub worsened: usize,
    /// Maps where the two routes are the same path.
    pub identical: usize,
    /// Trials compared.
    pub n: usize,
}

/// Costs within this are a tie.
pub(super) const TIE_TOLERANCE: f64 = 1e-4;

/// `a` is lower than `b` by more than the cost tie tolerance.
pub(super) fn lower(a: f64, b: f64) -> bool {
    a < b - TIE_TOLERANCE
}

/// Compares a against b trial by trial over `common`.
pub(super) fn paired(
    a: &[&PlanRecord],
    b: &[&PlanRecord],
    common: &[usize],
    kind: CostKind,
) -> Paired {
    let mut p = Paired::default();
    for &i in common {
        let (Some(ra), Some(rb)) = (a.get(i), b.get(i)) else {
            continue;
        };
        p.n += 1;
        if same_path(ra, rb) {
            p.identical += 1;
        }
        match (kind.of(ra), kind.of(rb)) {
            (Some(x), Some(y)) if x < y - TIE_TOLERANCE => p.improved += 1,
            (Some(x), Some(y)) if x > y + TIE_TOLERANCE => p.worsened += 1,
            _ => p.tied += 1,
        }
    }
    p
}

/// Formats a number or "n/a" for NaN.
pub(super) fn f(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "n/a".to_string()
    }
}

/// A signed percentage, e.g. "−28.3 %".
pub(super) fn sp(x: f64) -> String {
    signed(x, format!("{:.1} %", x.abs()))
}

/// A signed number with unit, e.g. "+0.58 m".
pub(super) fn sm(x: f64, unit: &str) -> String {
    signed(x, format!("{:.2} {unit}", x.abs()))
}

/// `magnitude` (the text of |x|) with x's sign ("−" or "+"); "n/a" when x is not finite.
fn signed(x: f64, magnitude: String) -> String {
    if !x.is_finite() {
        "n/a".to_string()
    } else if x < 0.0 {
        format!("−{magnitude}")
    } else {
        format!("+{magnitude}")
    }
}

/// A Markdown table.
pub(super) struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column titles.
    pub(super) fn new(header: &[&str]) -> Self {
        Self {
            header: header.iter().map(|s| (*s).to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row.
    pub(super) fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The Markdown text.
    pub(super) fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "| {} |", self.header.join(" | "));
        let _ = writeln!(
            s,
            "|{}|",
            self.header
                .iter()
                .map(|_| "---")
                .collect::<Vec<_>>()
                .join("|")
        );
        for r in &self.rows {
            // A `|` inside a cell would end it: escape it.
            let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
            let _ = writeln!(s, "| {} |", cells.join(" | "));
        }
        s
    }
}

/// A verdict line: "holds: …" or "does not hold: …".
pub(super) fn verdict(holds: bool, finding: &str, detail: &str) -> String {
    format!(
        "- **{finding}** — {}: {detail}",
        if holds { "holds" } else { "does not hold" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::query::PlanRow;

    /// A record with the given outcome, length and costs, its route a straight line
    /// of `n` poses along y = `y`.
    fn record(
        reached: bool,
        length_m: f64,
        t_known: Option<f64>,
        f_bar: Option<f64>,
        y: f64,
    ) -> PlanRecord {
        PlanRecord {
            row: PlanRow {
                id: String::new(),
                keys: Default::default(),
                outcome: if reached { "reached" } else { "no_route" }.to_string(),
                reached,
                length_m,
                t_known,
                f_bar,
                q: Some(length_m / 10.0),
                c_s: 1.0,
                c_z: 0.5,
                u_bar: 0.0,
                g_bar: 0.25,
                t_acc: t_known.map(|t| t * length_m),
                f_acc: f_bar.map(|f| f * length_m),
                violations: 1,
                fine_samples: 10,
                start_offset_m: Some(0.1),
                goal_distance_m: Some(length_m / 100.0),
                grid_expansions: 0,
                lattice_expansions: 0,
                field_ms: 0.0,
                plan_ms: 0.0,
            },
            route: (0..4).map(|i| [f64::from(i), y, 0.0]).collect(),
        }
    }

    #[test]
    fn mean_median_and_relative_change() {
        assert_eq!(mean([1.0, 2.0, 6.0]), 3.0);
        assert!(mean(std::iter::empty()).is_nan());
        // Nearest rank: the median of an even count is the lower middle value.
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.0);
        assert_eq!(median(vec![5.0, 1.0, 3.0]), 3.0);
        assert!(median(Vec::new()).is_nan());
        assert_eq!(pct(75.0, 100.0), -25.0);
        assert_eq!(pct(150.0, 100.0), 50.0);
    }

    #[test]
    fn summary_averages_over_the_common_trials_only() {
        let a = record(true, 10.0, Some(0.2), Some(0.1), 0.0);
        let b = record(true, 30.0, Some(0.4), Some(0.3), 0.0);
        let c = record(false, 0.0, None, None, 0.0);
        let records = [&a, &b, &c];
        let s = summarise(&records, &[0, 1], CostKind::Surface);
        assert_eq!(s.n, 3);
        assert!((s.goal_pct - 200.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.length_m, 20.0);
        assert!((s.cost - 0.3).abs() < 1e-12); // T̄_known
        assert!((s.acc - (2.0 + 12.0) / 2.0).abs() < 1e-12);
        assert_eq!(s.coverage, (1.0, 0.5));
        assert_eq!(s.violations, 3); // over all trials, not only the common ones
        assert_eq!(s.max_goal_distance_m, 0.3);
        let s = summarise(&records, &[1], CostKind::Attitude);
        assert!((s.cost - 0.3).abs() < 1e-12); // F̄ of trial 1
        let empty = summarise(&[], &[], CostKind::Surface);
        assert!(empty.goal_pct.is_nan() && empty.length_m.is_nan());
    }

    #[test]
    fn common_trials_and_paired_comparison() {
        let a = [
            record(true, 10.0, Some(0.20), None, 0.0),
            record(true, 10.0, Some(0.50), None, 0.0),
            record(true, 10.0, Some(0.30), None, 0.0),
            record(false, 0.0, None, None, 0.0),
        ];
        let b = [
            record(true, 10.0, Some(0.30), None, 1.0),
            record(true, 10.0, Some(0.40), None, 1.0),
            record(true, 10.0, Some(0.30 + TIE_TOLERANCE / 2.0), None, 0.0),
            record(true, 10.0, Some(0.1), None, 0.0),
        ];
        let (ra, rb): (Vec<&PlanRecord>, Vec<&PlanRecord>) =
            (a.iter().collect(), b.iter().collect());
        let common = common_reached(&[ra.clone(), rb.clone()]);
        assert_eq!(common, vec![0, 1, 2]);
        let p = paired(&ra, &rb, &common, CostKind::Surface);
        assert_eq!((p.n, p.improved, p.tied, p.worsened), (3, 1, 1, 1));
        assert_eq!(p.identical, 1); // trial 2: the same poses
        assert!(!same_path(&a[0], &b[0]));
        assert!(same_path(&a[2], &b[2]));
        let no_route = PlanRecord {
            route: Vec::new(),
            ..a[3].clone()
        };
        assert!(!same_path(&no_route, &no_route));
        assert!(lower(1.0, 1.0 + 2.0 * TIE_TOLERANCE) && !lower(1.0, 1.0 + TIE_TOLERANCE / 2.0));
    }

    #[test]
    fn number_formatting() {
        assert_eq!(f(1.23456, 2), "1.23");
        assert_eq!(f(f64::NAN, 2), "n/a");
        assert_eq!(sp(-28.26), "−28.3 %");
        assert_eq!(sp(4.0), "+4.0 %");
        assert_eq!(sp(f64::INFINITY), "n/a");
        assert_eq!(sm(0.584, "m"), "+0.58 m");
        assert_eq!(sm(-1.0, "s"), "−1.00 s");
    }

    #[test]
    fn markdown_table_and_verdict() {
        let mut t = Table::new(&["method", "L (m)"]);
        t.row(vec!["vctp".into(), "30.00".into()]);
        t.row(vec!["baseline".into(), "31.50".into()]);
        assert_eq!(
            t.render(),
            "| method | L (m) |\n|---|---|\n| vctp | 30.00 |\n| baseline | 31.50 |\n"
        );
        assert_eq!(Table::new(&["a"]).render(), "| a |\n|---|\n");
        let mut t = Table::new(&["band"]);
        t.row(vec!["|Δ| ≤ 0.1".into()]);
        assert_eq!(t.render(), "| band |\n|---|\n| \\|Δ\\| ≤ 0.1 |\n");
        assert_eq!(verdict(true, "F1", "x"), "- **F1** — holds: x");
        assert_eq!(verdict(false, "F2", "y"), "- **F2** — does not hold: y");
    }
}
