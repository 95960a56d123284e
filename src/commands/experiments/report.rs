//! Aggregation and Markdown helpers shared by the studies: per-method summaries over
//! the common goal-reaching trials, paired comparisons (improved / tied / worsened),
//! identical-path tests, tables and one-line verdicts.

use super::query::PlanRecord;
use std::fmt::Write as _;

/// Which family cost a summary uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostKind {
    /// T̄_known (surface tests).
    Surface,
    /// F̄ (cross-slope routing).
    Attitude,
}

impl CostKind {
    /// The cost of a record.
    pub fn of(self, r: &PlanRecord) -> Option<f64> {
        match self {
            CostKind::Surface => r.row.t_known,
            CostKind::Attitude => r.row.f_bar,
        }
    }

    /// The accumulated cost (cost × L) of a record, cost-metres.
    pub fn acc(self, r: &PlanRecord) -> Option<f64> {
        match self {
            CostKind::Surface => r.row.t_acc,
            CostKind::Attitude => r.row.f_acc,
        }
    }

    /// Symbol for tables.
    pub fn symbol(self) -> &'static str {
        match self {
            CostKind::Surface => "T̄_known",
            CostKind::Attitude => "F̄",
        }
    }
}

/// Mean of the values (NaN when empty).
pub fn mean(v: impl IntoIterator<Item = f64>) -> f64 {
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
pub use crate::commands::bench::median_ms as median;

/// Relative change of `new` against `old`, percent.
pub fn pct(new: f64, old: f64) -> f64 {
    100.0 * (new - old) / old
}

/// Summary of one method over a set of trials.
#[derive(Debug, Clone)]
pub struct Summary {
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
pub fn summarise(records: &[&PlanRecord], common: &[usize], kind: CostKind) -> Summary {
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
pub fn common_reached(lists: &[Vec<&PlanRecord>]) -> Vec<usize> {
    let n = lists.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .filter(|&i| lists.iter().all(|l| l[i].row.reached))
        .collect()
}

/// Two routes are the same path: equal length of pose lists and every position
/// within 1 mm.
pub fn same_path(a: &PlanRecord, b: &PlanRecord) -> bool {
    a.route.len() == b.route.len()
        && !a.route.is_empty()
        && a.route
            .iter()
            .zip(&b.route)
            .all(|(p, q)| (p[0] - q[0]).abs() < 1e-3 && (p[1] - q[1]).abs() < 1e-3)
}

/// Paired comparison of method `a` against comparator `b` over common trials.
#[derive(Debug, Clone, Default)]
pub struct Paired {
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
pub const TIE_TOLERANCE: f64 = 1e-4;

/// Lengths within this are equal, m.
pub const LENGTH_TOLERANCE_M: f64 = 0.01;

/// `a` is lower than `b` by more than the cost tie tolerance.
pub fn lower(a: f64, b: f64) -> bool {
    a < b - TIE_TOLERANCE
}

/// `a` is shorter than `b` by more than the length tolerance.
pub fn shorter(a: f64, b: f64) -> bool {
    a < b - LENGTH_TOLERANCE_M
}

/// Compares a against b trial by trial over `common`.
pub fn paired(a: &[&PlanRecord], b: &[&PlanRecord], common: &[usize], kind: CostKind) -> Paired {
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
pub fn f(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "n/a".to_string()
    }
}

/// A signed percentage, e.g. "−28.3 %".
pub fn sp(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    let s = format!("{:.1} %", x.abs());
    if x < 0.0 {
        format!("−{s}")
    } else {
        format!("+{s}")
    }
}

/// A signed number with unit, e.g. "+0.58 m".
pub fn sm(x: f64, unit: &str) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    let s = format!("{:.2} {unit}", x.abs());
    if x < 0.0 {
        format!("−{s}")
    } else {
        format!("+{s}")
    }
}

/// A Markdown table.
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column titles.
    pub fn new(header: &[&str]) -> Self {
        Self {
            header: header.iter().map(|s| (*s).to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The Markdown text.
    pub fn render(&self) -> String {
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
            let _ = writeln!(s, "| {} |", r.join(" | "));
        }
        s
    }
}

/// A verdict line: "holds: …" or "does not hold: …".
pub fn verdict(holds: bool, finding: &str, detail: &str) -> String {
    format!(
        "- **{finding}** — {}: {detail}",
        if holds { "holds" } else { "does not hold" }
    )
}
