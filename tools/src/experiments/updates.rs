//! `vctp experiments updates`: (1) selective vs full field evaluation over every
//! increment of the hidden-object family — VCTP under policies E and F, Heading
//! average under E — via the same check as `vctp field --check-selective`:
//! bit-identical reasons, flags and values, recomputed fraction, median times;
//! (2) the controlled reveal: plan before the block is revealed, drive part of the
//! route, reveal it, and compare the retained graph's repair with a fresh graph's
//! plan from the same pose (3 start offsets × 6 pitch limits × 3 reveal positions).

use super::declared::{self, Measured};
use super::maps::{self, start_pose};
use super::report::{f, median, Table};
use super::runner::{run_all, write_csv, RunOptions};
use super::Args;
use anyhow::{Context, Result};
use costd::{Compiler, Method, QueryField};
use offline::field::check_selective;
use plannerd::Obstacles;
use plannerd::{Outcome, Planner, Pose, RetainDecision};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use terrain::scenario::Family;
use terrain::{Policy, SurfaceCatalogue, VehicleParams};

/// The selective-vs-full result of one (variant, method, policy).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct SelectiveRecord {
    /// Query id.
    pub id: String,
    /// Variant.
    pub variant: u32,
    /// Method.
    pub method: String,
    /// Policy.
    pub policy: String,
    /// Updates compared (increments after the first).
    pub updates: usize,
    /// Updates where the selective field equals the full rebuild bit for bit.
    pub equal: usize,
    /// Mean fraction of pairs recomputed over the updates.
    pub mean_fraction: f64,
    /// Per-update selective times, s.
    pub selective_s: Vec<f64>,
    /// Per-update full-rebuild times, s.
    pub full_s: Vec<f64>,
    /// Per-update recomputed fractions (of pairs).
    pub fractions: Vec<f64>,
    /// Per-update fractions of cells with a recomputed heading (the paper's measure).
    #[serde(default)]
    pub cell_fractions: Vec<f64>,
    /// Updates the selective path did as a full rebuild (large change).
    pub full_rebuilds: usize,
}

/// One controlled-reveal case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct RevealRecord {
    /// Case id.
    pub id: String,
    /// Lateral start offset, m.
    pub start_offset_y_m: f64,
    /// Pitch limit, degrees.
    pub pitch_max_deg: f64,
    /// Distance driven along the initial route before the reveal, m.
    pub reveal_s_m: f64,
    /// Outcome of the initial plan.
    pub initial: String,
    /// `no_initial_route`, `retained` or `withdrawn`.
    pub decision: String,
    /// Outcome of the retained graph's repair (withdrawn cases).
    pub repair: Option<String>,
    /// Outcome of the fresh graph's plan from the same pose (withdrawn cases).
    pub fresh: Option<String>,
    /// Repair and fresh plan have the same steps and samples.
    pub identical: Option<bool>,
    /// The repaired route's final distance to the goal, m.
    pub repair_goal_distance_m: Option<f64>,
    /// Fine-check violations of the repaired route.
    pub repair_violations: Option<u32>,
    /// Repaired route length, m.
    pub repair_length_m: Option<f64>,
    /// The selectively updated field equals a full rebuild after the reveal.
    pub selective_equal: bool,
}

const CONFIGS: [(Method, &str); 3] = [
    (Method::Vctp, "E"),
    (Method::Vctp, "F"),
    (Method::HeadingAverage, "E"),
];
/// Pitch limits of the reveal and width studies, degrees.
pub(super) const PITCH_LIMITS: [f64; 6] = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0];
const START_OFFSETS_M: [f64; 3] = [-1.0, 0.0, 1.0];
const REVEAL_S_M: [f64; 3] = [2.0, 5.0, 8.0];
/// The hidden-object variant of the controlled reveal and the width sweep.
pub(super) const REVEAL_VARIANT: u32 = 0;

/// Policy E with a pitch limit.
pub(super) fn policy_e(pitch_max_deg: f64) -> Result<Policy> {
    let mut p = Policy::builtin("E")?;
    p.pitch_max_deg = pitch_max_deg;
    p.name = format!("E[pitch {pitch_max_deg:.0}°]");
    Ok(p)
}

fn selective(
    variant: u32,
    method: Method,
    policy: &str,
    cat: &SurfaceCatalogue,
) -> Result<SelectiveRecord> {
    let rec = maps::recording(Family::HiddenObject, variant)?;
    let pol = Policy::builtin(policy)?;
    let mut compiler = Compiler::new(
        &VehicleParams::default(),
        &pol,
        method,
        cat,
        terrain::scenario::RESOLUTION_M,
    )?;
    let name = format!("hidden-object variant {variant}");
    let (_, _, report) = check_selective(&mut compiler, &rec, Path::new(&name))?;
    let upd = report.per_increment.get(1..).unwrap_or(&[]);
    Ok(SelectiveRecord {
        id: format!("selective-v{variant}-{}-{policy}", method.name()),
        variant,
        method: method.name().into(),
        policy: policy.into(),
        updates: upd.len(),
        equal: upd.iter().filter(|c| c.equal).count(),
        mean_fraction: super::report::mean(upd.iter().map(|c| c.fraction)),
        selective_s: upd.iter().map(|c| c.selective_s).collect(),
        full_s: upd.iter().map(|c| c.full_s).collect(),
        fractions: upd.iter().map(|c| c.fraction).collect(),
        cell_fractions: upd.iter().map(|c| c.cell_fraction).collect(),
        full_rebuilds: upd.iter().filter(|c| c.full_rebuild).count(),
    })
}

/// The controlled-reveal scenario (hidden-object variant [`REVEAL_VARIANT`]) as a
/// recording, with its metadata.
pub(super) fn reveal_recording() -> Result<(terrain::recording::Recording, terrain::ScenarioInfo)> {
    let rec = maps::recording(Family::HiddenObject, REVEAL_VARIANT)?;
    let info = rec
        .scenario
        .clone()
        .context("internal: scenario metadata")?;
    Ok((rec, info))
}

fn reveal_case(
    offset_m: f64,
    pitch: f64,
    reveal_s: f64,
    cat: &SurfaceCatalogue,
) -> Result<RevealRecord> {
    let (rec, info) = reveal_recording()?;
    let n = rec.increments.len();
    let mut map = maps::replay_prefix(&rec, Some(n - 1))?;
    let policy = policy_e(pitch)?;
    let vehicle = VehicleParams::default();
    let mut compiler = Compiler::new(
        &vehicle,
        &policy,
        Method::Vctp,
        cat,
        map.geometry().resolution_m,
    )?;
    let mut field: QueryField = compiler.full(&map)?;
    let obstacles = Obstacles::from_map(&map);
    let mut start = start_pose(&info);
    start.y_m += offset_m;
    let goal = (info.goal_x_m, info.goal_y_m);
    // The study shows the paper's graph-reuse property (a repair on the retained
    // D* Lite graph == a fresh plan), so repairs do not rejoin the withdrawn route
    // here (PlannerParams::repair_rejoin, docs/design.md §6).
    let params = plannerd::PlannerParams {
        repair_rejoin: false,
        ..super::query::planner_params(std::time::Duration::from_secs(15))
    };
    let res = f64::from(map.geometry().resolution_m);
    let cancel = AtomicBool::new(false);
    let mut planner = Planner::new(vehicle.clone(), policy.clone(), params, res)?;
    let first = planner.plan(&field, &obstacles, start, goal, &cancel)?;
    let mut out = RevealRecord {
        id: format!("reveal-y{offset_m}-p{pitch:.0}-s{reveal_s}"),
        start_offset_y_m: offset_m,
        pitch_max_deg: pitch,
        reveal_s_m: reveal_s,
        initial: first.outcome.as_str().into(),
        decision: "no_initial_route".into(),
        repair: None,
        fresh: None,
        identical: None,
        repair_goal_distance_m: None,
        repair_length_m: None,
        repair_violations: None,
        selective_equal: false,
    };
    let here = match (&first.outcome, &first.route) {
        (Outcome::Reached, Some(r)) => r
            .samples
            .iter()
            .find(|s| s.s_m >= reveal_s)
            .or(r.samples.last())
            .map(|s| Pose {
                x_m: s.x_m,
                y_m: s.y_m,
                psi_rad: s.psi_rad,
            }),
        _ => None,
    };
    let last = &rec.increments[n - 1];
    let changes = map.apply(&last.header, &last.cells)?;
    let stats = compiler.update(&map, &changes, &mut field)?;
    out.selective_equal = field.bit_equal(&compiler.full(&map)?);
    let Some(here) = here else {
        return Ok(out);
    };
    let o2 = Obstacles::from_map(&map);
    match planner.on_field_update(&field, &o2, &stats.recomputed_cells)? {
        RetainDecision::Withdraw => {}
        _ => {
            out.decision = "retained".into();
            return Ok(out);
        }
    }
    out.decision = "withdrawn".into();
    let rep = planner.repair(&field, &o2, here, &cancel)?;
    let mut fresh = Planner::new(vehicle, policy, params, res)?;
    let rf = fresh.plan(&field, &o2, here, goal, &cancel)?;
    out.fresh = Some(rf.outcome.as_str().into());
    if let Some(rep) = rep {
        out.repair = Some(rep.outcome.as_str().into());
        out.identical = Some(match (&rep.route, &rf.route) {
            (Some(a), Some(b)) => a.steps == b.steps && a.samples == b.samples,
            (None, None) => true,
            _ => false,
        });
        if let Some(r) = &rep.route {
            let a = super::query::assess_route(r, &map, &field, &o2, &planner, cat, goal)?;
            out.repair_violations = Some(a.violations.count());
            out.repair_length_m = Some(a.metrics.length_m);
            out.repair_goal_distance_m = r
                .samples
                .last()
                .map(|s| (s.x_m - goal.0).hypot(s.y_m - goal.1));
        }
    }
    Ok(out)
}

/// Runs the study and returns the report's Markdown.
pub(super) fn run(args: &Args, opts: &RunOptions) -> Result<String> {
    let cat = SurfaceCatalogue::builtin();
    let items: Vec<(u32, Method, &str)> = (0..args.variants)
        .flat_map(|v| CONFIGS.iter().map(move |&(m, p)| (v, m, p)))
        .collect();
    let sel = run_all(
        opts,
        "updates: selective vs full",
        &items,
        |(v, m, p)| format!("selective-v{v}-{}-{p}", m.name()),
        |(v, m, p)| selective(*v, *m, p, &cat),
    )?;
    let mut cases = Vec::new();
    for &y in &START_OFFSETS_M {
        for &p in &PITCH_LIMITS {
            for &s in &REVEAL_S_M {
                cases.push((y, p, s));
            }
        }
    }
    let rev = run_all(
        opts,
        "updates: controlled reveal",
        &cases,
        |(y, p, s)| format!("reveal-y{y}-p{p:.0}-s{s}"),
        |(y, p, s)| reveal_case(*y, *p, *s, &cat),
    )?;
    let srows: Vec<_> = sel
        .records
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r.id, "variant": r.variant, "method": r.method, "policy": r.policy,
                "updates": r.updates, "equal": r.equal, "full_rebuilds": r.full_rebuilds, "mean_fraction": r.mean_fraction,
                "median_selective_s": median(r.selective_s.clone()),
                "median_full_s": median(r.full_s.clone()),
            })
        })
        .collect();
    write_csv(&opts.out.join("selective.csv"), &srows)?;
    write_csv(&opts.out.join("reveal.csv"), &rev.records)?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Map updates (`vctp experiments updates`)\n\n## Selective vs full evaluation\n\nHidden-object variants 0..{}; every increment after the first is an update; equality is bit-for-bit over K, F, T, U, pitch, roll, ρ, δ, reasons and the unknown flag (`vctp field --check-selective`). Recomputed fractions are of cells (a cell with any heading recomputed: the paper's measure) and of (cell, heading) pairs. Times are wall times of the field compilation alone, measured while the study's other worker threads run.\n",
        args.variants
    );
    let mut t = Table::new(&[
        "configuration",
        "maps",
        "updates",
        "equal",
        "recomputed cells (%)",
        "recomputed pairs (%)",
        "median selective (s)",
        "median full (s)",
        "paper",
    ]);
    let mut e_cells = f64::NAN;
    let mut e_times = (f64::NAN, f64::NAN);
    for (m, p) in CONFIGS {
        let rs: Vec<_> = sel
            .records
            .iter()
            .filter(|r| r.method == m.name() && r.policy == p)
            .collect();
        let updates: usize = rs.iter().map(|r| r.updates).sum();
        let equal: usize = rs.iter().map(|r| r.equal).sum();
        let fr: Vec<f64> = rs.iter().flat_map(|r| r.fractions.clone()).collect();
        let frac = 100.0 * super::report::mean(fr);
        let cf: Vec<f64> = rs.iter().flat_map(|r| r.cell_fractions.clone()).collect();
        let cells = 100.0 * super::report::mean(cf);
        let ms = median(rs.iter().flat_map(|r| r.selective_s.clone()).collect());
        let mf = median(rs.iter().flat_map(|r| r.full_s.clone()).collect());
        if m == Method::Vctp && p == "E" {
            e_cells = cells;
            e_times = (ms, mf);
        }
        t.row(vec![
            format!("{m}, {p}"),
            rs.len().to_string(),
            updates.to_string(),
            format!("{equal}/{updates}"),
            f(cells, 1),
            f(frac, 1),
            f(ms, 4),
            f(mf, 4),
            if m == Method::Vctp && p == "E" {
                "6 recordings, 158 updates, 158/158 equal; local 33.9 % vs full 100.0 % of cells; 0.118 vs 0.194 s"
            } else {
                "(paper: E only; 474 comparisons in all, all equal)"
            }
            .into(),
        ]);
    }
    let _ = writeln!(md, "{}", t.render());

    let _ = writeln!(
        md,
        "## Controlled reveal\n\nHidden-object variant {REVEAL_VARIANT}: the map without its last increment, then the block revealed. VCTP, policy E at pitch limits 5–30°; start offsets {{−1, 0, +1}} m across the line; reveal after driving {{2, 5, 8}} m of the initial route: {} cases. A withdrawn route is repaired on the retained D* Lite graph and compared with a fresh planner's route from the same pose on the same field.\n",
        rev.records.len()
    );
    let count = |d: &str| rev.records.iter().filter(|r| r.decision == d).count();
    let (none, kept, withdrawn) = (
        count("no_initial_route"),
        count("retained"),
        count("withdrawn"),
    );
    let repaired: Vec<_> = rev
        .records
        .iter()
        .filter(|r| r.repair.as_deref() == Some("reached"))
        .collect();
    let identical = rev
        .records
        .iter()
        .filter(|r| r.identical == Some(true))
        .count();
    let compared = rev.records.iter().filter(|r| r.identical.is_some()).count();
    let exact = repaired
        .iter()
        .filter(|r| r.repair_goal_distance_m.is_some_and(|d| d <= 0.05))
        .count();
    let clean = repaired
        .iter()
        .filter(|r| r.repair_violations == Some(0))
        .count();
    let viol: u32 = rev.records.iter().filter_map(|r| r.repair_violations).sum();
    let sel_eq = rev.records.iter().filter(|r| r.selective_equal).count();
    let mut rt = Table::new(&["", "ours", "paper (54 cases, RGator detour map)"]);
    rt.row(vec![
        "no initial route".into(),
        none.to_string(),
        "36".into(),
    ]);
    rt.row(vec!["retained routes".into(), kept.to_string(), "3".into()]);
    rt.row(vec![
        "withdrawn → repaired (reached)".into(),
        format!("{withdrawn} → {}", repaired.len()),
        "15 repairs".into(),
    ]);
    rt.row(vec![
        "retained = fresh graph".into(),
        format!("{identical}/{compared}"),
        "15/15".into(),
    ]);
    rt.row(vec![
        "repairs ending ≤ 0.05 m from the goal".into(),
        format!("{exact}/{}", repaired.len()),
        "15/15 exact goal".into(),
    ]);
    rt.row(vec![
        "selective field = full after reveal".into(),
        format!("{sel_eq}/{}", rev.records.len()),
        "preserved".into(),
    ]);
    rt.row(vec![
        "fine-check violations of repairs".into(),
        viol.to_string(),
        "0".into(),
    ]);
    let _ = writeln!(md, "{}", rt.render());

    let (binds, steepest) = pitch_binding(&VehicleParams::default(), &cat)?;
    let scene = if binds == 0 {
        format!("our scene rules it out: no (cell, heading) pair of the reveal map exceeds the tightest pitch limit, {:.0}° (steepest predicted |pitch| {steepest:.1}°), and the start is on open ground, so every pitch policy admits a route", PITCH_LIMITS[0])
    } else {
        format!(
            "{binds} pairs exceed the {:.0}° limit (steepest |pitch| {steepest:.1}°)",
            PITCH_LIMITS[0]
        )
    };
    let total_updates: usize = sel.records.iter().map(|r| r.updates).sum();
    let total_equal: usize = sel.records.iter().map(|r| r.equal).sum();
    let n_rev = rev.records.len();
    let graded = declared::grade_all(&declared::UPDATES, |id| {
        Some(match id {
            "U1" => (Measured::count(total_equal, total_updates, " (VCTP E and F, Heading average E; 8 maps)"), String::new()),
            "U2" => (
                Measured::change(e_cells, 100.0, 1),
                "a hidden-object increment reveals a 2 m band of a 40 m map: its stencil margin is a smaller part of the grid than the paper's recorded patches".into(),
            ),
            "U3" => (
                Measured::change(e_times.0, e_times.1, 4),
                "wall times on other hardware and maps, under the study's own load; the ratio follows the recomputed fraction".into(),
            ),
            "U4" => (Measured::count(none, n_rev, ""), scene.clone()),
            "U5" => (
                Measured::count(kept, n_rev, ""),
                "the block always sits on the direct line and every reveal position (2, 5, 8 m) is before it".into(),
            ),
            "U6" => (Measured::count(withdrawn, n_rev, ""), "every case has an initial route across the block (U4, U5)".into()),
            "U7" => (Measured::count(exact, withdrawn, " within 0.05 m"), String::new()),
            "U8" => (Measured::count(identical, withdrawn, ""), String::new()),
            "U9" => (Measured::count(sel_eq, n_rev, ""), String::new()),
            "U10" => (Measured::count(clean, withdrawn, &format!(" ({viol} violations)")), String::new()),
            _ => return None,
        })
    });
    let _ = writeln!(md, "{}", declared::section(&graded, &[], &[]));
    Ok(md)
}

/// Whether the tightest pitch limit binds on the reveal map before and after the
/// reveal: the (cell, heading) pairs whose reasons include pitch at 5°, and the
/// steepest predicted |pitch| over both maps, degrees.
pub(super) fn pitch_binding(
    vehicle: &VehicleParams,
    cat: &SurfaceCatalogue,
) -> Result<(usize, f64)> {
    let (rec, _) = reveal_recording()?;
    let n = rec.increments.len();
    let policy = policy_e(PITCH_LIMITS[0])?;
    let (mut binds, mut steepest) = (0usize, 0.0f64);
    for prefix in [Some(n - 1), None] {
        let map = maps::replay_prefix(&rec, prefix)?;
        let c = Compiler::new(
            vehicle,
            &policy,
            Method::Vctp,
            cat,
            map.geometry().resolution_m,
        )?;
        let field = c.full(&map)?;
        for h in field.cells().iter().flat_map(|c| c.headings.iter()) {
            if h.reasons & ipc_types::reasons::PITCH != 0 {
                binds += 1;
            }
            if h.pitch_rad.is_finite() {
                steepest = steepest.max(f64::from(h.pitch_rad.abs()).to_degrees());
            }
        }
    }
    Ok((binds, steepest))
}
