//! `vctp experiments joint`: the joint-policy bank — 8 maps × surface weights
//! {0, 4, 16} × pitch/roll allowances {20/15, 20/6, 6/6} × {Center surface, Heading
//! average, VCTP} = 216 queries, 15 s budget — with the paper's numbers at weight 4
//! and 6°/6°, and at nominal angles with weight 16.

use super::declared::{self, Measured};
use super::figures;
use super::grade;
use super::maps::{self, ScenarioMap};
use super::query::{self, PlanRecord, QuerySpec};
use super::report::{common_reached, f, lower, paired, summarise, CostKind, Table};
use super::runner::RunOptions;
use super::spread;
use super::Args;
use anyhow::Result;
use costd::Method;
use std::fmt::Write as _;
use terrain::scenario::Family;
use terrain::{Policy, SurfaceCatalogue, VehicleParams};

/// Pitch/roll allowances of the bank, degrees.
pub(super) const ALLOWANCES: [(f64, f64); 3] = [(20.0, 15.0), (20.0, 6.0), (6.0, 6.0)];
/// Surface weights of the bank.
pub(super) const SURFACE_WEIGHTS: [f64; 3] = [0.0, 4.0, 16.0];
const METHODS: [Method; 3] = [Method::CenterSurface, Method::HeadingAverage, Method::Vctp];

/// Policy A with the given allowance and surface weight.
pub(super) fn bank_policy(allowance: (f64, f64), w_s: f64) -> Result<Policy> {
    let mut p = Policy::builtin("A")?;
    p.pitch_max_deg = allowance.0;
    p.roll_max_deg = allowance.1;
    p.w_s = w_s;
    p.name = format!("A[{:.0}/{:.0}, w_s {w_s}]", allowance.0, allowance.1);
    Ok(p)
}

/// The allowance as a key, e.g. `20/15`.
pub(super) fn allowance_key(a: (f64, f64)) -> String {
    format!("{:.0}/{:.0}", a.0, a.1)
}

/// The joint-bank maps.
pub(super) fn bank_maps(variants: u32) -> Result<Vec<ScenarioMap>> {
    (0..variants)
        .map(|v| maps::build(Family::JointBank, v))
        .collect()
}

/// Runs the study and returns the report's Markdown.
pub(super) fn run(args: &Args, opts: &RunOptions) -> Result<String> {
    let cat = SurfaceCatalogue::builtin();
    let scen = bank_maps(args.variants)?;
    let budget = super::budget(args, 15.0);
    let ran = query::run_on_maps(opts, "joint", &scen, &cat, |_, sm| {
        let mut specs = Vec::new();
        for &w in &SURFACE_WEIGHTS {
            for &a in &ALLOWANCES {
                let policy = bank_policy(a, w)?;
                for m in METHODS {
                    let keys = query::keys([
                        ("variant", sm.variant.to_string()),
                        ("surface_weight", format!("{w}")),
                        ("allowance", allowance_key(a)),
                        ("method", m.name().to_string()),
                    ]);
                    specs.push(QuerySpec::on_map(
                        sm,
                        format!(
                            "joint-v{}-ws{w}-{:.0}_{:.0}-{}",
                            sm.variant,
                            a.0,
                            a.1,
                            m.name()
                        ),
                        keys,
                        m,
                        policy.clone(),
                        VehicleParams::default(),
                        budget,
                    ));
                }
            }
        }
        Ok(specs)
    })?;
    let mut md = ran.heading("Joint-policy bank (`vctp experiments joint`)");
    let _ = writeln!(
        md,
        ": joint-bank maps 0..{} × surface weights {{0, 4, 16}} × allowances 20°/15°, 20°/6°, 6°/6° × {{center-surface, heading-average, vctp}}; policy A otherwise; budget {:.0} s. Means over the maps all three methods reached at that setting.\n",
        args.variants,
        budget.as_secs_f64()
    );
    let select = |w: f64, a: (f64, f64), m: Method| -> Vec<&PlanRecord> {
        let (w, a) = (format!("{w}"), allowance_key(a));
        let want = [
            ("surface_weight", w.as_str()),
            ("allowance", &a),
            ("method", m.name()),
        ];
        query::select(&ran.records, &want)
    };
    let mut t = Table::new(&[
        "w_s",
        "allowance",
        "method",
        "Goal %",
        "L (m)",
        "T̄_known",
        "F̄",
        "Ḡ",
        "Q_Θ",
        "C_S / C_Z",
        "viol.",
    ]);
    let viol: u32 = ran.records.iter().map(|r| r.row.violations).sum();
    for &w in &SURFACE_WEIGHTS {
        for &a in &ALLOWANCES {
            let lists: Vec<Vec<&PlanRecord>> = METHODS.iter().map(|&m| select(w, a, m)).collect();
            let common = common_reached(&lists);
            for (m, l) in METHODS.iter().zip(&lists) {
                let s = summarise(l, &common, CostKind::Surface);
                t.row(vec![
                    format!("{w}"),
                    allowance_key(a),
                    m.name().to_string(),
                    f(s.goal_pct, 1),
                    f(s.length_m, 2),
                    f(s.t_known, 4),
                    f(s.f_bar, 4),
                    f(s.g_bar, 4),
                    f(s.q, 4),
                    format!("{} / {}", f(s.coverage.0, 2), f(s.coverage.1, 2)),
                    s.violations.to_string(),
                ]);
            }
        }
    }
    let _ = writeln!(md, "{}", t.render());
    // Paper comparisons.
    let at = |w: f64, a: (f64, f64)| {
        let lists: Vec<Vec<&PlanRecord>> = METHODS.iter().map(|&m| select(w, a, m)).collect();
        let common = common_reached(&lists);
        let s: Vec<_> = lists
            .iter()
            .map(|l| summarise(l, &common, CostKind::Surface))
            .collect();
        let p_cs = paired(&lists[2], &lists[0], &common, CostKind::Surface);
        let p_ha = paired(&lists[2], &lists[1], &common, CostKind::Surface);
        (s, p_cs, p_ha)
    };
    let (s, p_cs, p_ha) = at(4.0, (6.0, 6.0));
    let mut pt = Table::new(&[
        "w_s 4, 6°/6°",
        "T̄_known (ours)",
        "T̄_known (paper)",
        "L (ours)",
        "L (paper)",
        "Ḡ (ours)",
    ]);
    for (k, (name, pc, pl)) in [
        ("center-surface", 0.0830, 24.00),
        ("heading-average", 0.0706, 25.46),
        ("vctp", 0.0576, 27.60),
    ]
    .iter()
    .enumerate()
    {
        pt.row(vec![
            (*name).to_string(),
            f(s[k].t_known, 4),
            format!("{pc:.4}"),
            f(s[k].length_m, 2),
            format!("{pl:.2}"),
            f(s[k].g_bar, 4),
        ]);
    }
    let _ = writeln!(md, "{}", pt.render());
    let (s16, _, _) = at(16.0, (20.0, 15.0));
    let mut qt = Table::new(&[
        "w_s 16, 20°/15°",
        "T̄_known (ours)",
        "T̄_known (paper)",
        "F̄ (ours)",
        "F̄ (paper)",
    ]);
    // (method index, name, the paper's T̄_known and F̄)
    for (k, name, pt_paper, pf_paper) in [
        (1, "heading-average", 0.0393, 0.0685),
        (2, "vctp", 0.0474, 0.0465),
    ] {
        qt.row(vec![
            name.to_string(),
            f(s16[k].t_known, 4),
            format!("{pt_paper:.4}"),
            f(s16[k].f_bar, 4),
            format!("{pf_paper:.4}"),
        ]);
    }
    let _ = writeln!(md, "{}", qt.render());
    let exact = ran
        .records
        .iter()
        .filter(|r| {
            r.row.reached
                && r.row.c_s > 0.999
                && r.row.c_z > 0.999
                && r.row.goal_distance_m.is_some_and(|d| d <= 0.05)
        })
        .count();
    let pc = |p: &super::report::Paired| format!(", {} tie, {} worsen", p.tied, p.worsened);
    let turn = |a: f64, b: f64, name: &str| {
        Measured::holds(
            lower(b, a),
            format!("Ḡ {} vs {} ({name})", f(a, 4), f(b, 4)),
        )
    };
    let l4: Vec<Vec<&PlanRecord>> = METHODS
        .iter()
        .map(|&m| select(4.0, (6.0, 6.0), m))
        .collect();
    let ha_cs = paired(&l4[1], &l4[0], &common_reached(&l4), CostKind::Surface);
    let same = format!(
        "same paths: VCTP = Center surface on {}/{} maps, VCTP = Heading average on {}/{}, Heading average = Center surface on {}/{}",
        p_cs.identical, p_cs.n, p_ha.identical, p_ha.n, ha_cs.identical, ha_cs.n
    );
    let graded = declared::grade_all(&declared::JOINT, |id| {
        let surf = |a: usize, b: usize| Measured::change(s[a].t_known, s[b].t_known, 4);
        let len = |a: usize, b: usize| Measured::diff(s[a].length_m, s[b].length_m);
        Some(match id {
            "J1" => (
                Measured::count(
                    exact,
                    ran.records.len(),
                    &format!(" ({viol} fine-check violations)"),
                ),
                String::new(),
            ),
            "J2" => (surf(2, 0), same.clone()),
            "J3" => (surf(2, 1), same.clone()),
            "J4" => (surf(1, 0), same.clone()),
            "J5" => (len(2, 0), same.clone()),
            "J6" => (len(2, 1), same.clone()),
            "J7" => (len(1, 0), same.clone()),
            "J8" => (
                Measured::count(p_cs.improved, p_cs.n, &pc(&p_cs)),
                same.clone(),
            ),
            "J9" => (
                Measured::count(p_ha.improved, p_ha.n, &pc(&p_ha)),
                same.clone(),
            ),
            "J10" => (turn(s[2].g_bar, s[0].g_bar, "center-surface"), same.clone()),
            "J11" => (
                turn(s[2].g_bar, s[1].g_bar, "heading-average"),
                same.clone(),
            ),
            "J12" => (
                Measured::change(s16[1].t_known, s16[2].t_known, 4),
                String::new(),
            ),
            "J13" => (
                Measured::change(s16[1].f_bar, s16[2].f_bar, 4),
                String::new(),
            ),
            _ => return None,
        })
    });
    let calib = [grade::Calibration {
        input: "grass c = 0.083 (Wong sandy loam 23 %, moduli × 0.40)".to_string(),
        fitted_on: "this row: Center surface, w_s 4, 6°/6° (not a Baseline row)".to_string(),
        paper: "0.0830, L 24.00".to_string(),
        ours: format!("{}, L {}", f(s[0].t_known, 4), f(s[0].length_m, 2)),
        matches: Some((s[0].t_known - 0.0830).abs() <= 0.10 * 0.0830),
        note: "fitted on the cost (within 10 %), the same check as `sim`'s; J2 and J4 are relative to it".to_string(),
    }];
    let _ = writeln!(md, "{}", declared::section(&graded, &[], &calib));
    let l16: Vec<Vec<&PlanRecord>> = METHODS
        .iter()
        .map(|&m| select(16.0, (20.0, 15.0), m))
        .collect();
    let (sf, at) = (CostKind::Surface, CostKind::Attitude);
    let row =
        |l: &str, a: &[&PlanRecord], b: &[&PlanRecord], k, len| spread::pair_row(l, a, b, k, len);
    let rows = vec![
        row("J2 vctp vs center-surface, T̄", &l4[2], &l4[0], sf, false),
        row("J3 vctp vs heading-average, T̄", &l4[2], &l4[1], sf, false),
        row(
            "J4 heading-average vs center-surface, T̄",
            &l4[1],
            &l4[0],
            sf,
            false,
        ),
        row("J5 vctp vs center-surface, L", &l4[2], &l4[0], sf, true),
        row("J6 vctp vs heading-average, L", &l4[2], &l4[1], sf, true),
        row(
            "J7 heading-average vs center-surface, L",
            &l4[1],
            &l4[0],
            sf,
            true,
        ),
        row(
            "J12 heading-average vs vctp, T̄ (w_s 16, 20°/15°)",
            &l16[1],
            &l16[2],
            sf,
            false,
        ),
        row(
            "J13 heading-average vs vctp, F̄ (w_s 16, 20°/15°)",
            &l16[1],
            &l16[2],
            at,
            false,
        ),
    ];
    let _ = writeln!(md, "{}", spread::section(rows));
    let sets = vec![
        (
            "ws4-6_6",
            "w_s 4, 6°/6°",
            METHODS.iter().copied().zip(l4.clone()).collect(),
        ),
        (
            "ws16-20_15",
            "w_s 16, 20°/15°",
            METHODS.iter().copied().zip(l16.clone()).collect(),
        ),
    ];
    let per_map = figures::per_map_section(opts, args.no_figures, &scen, sets)?;
    let _ = writeln!(md, "{per_map}");
    Ok(md)
}
