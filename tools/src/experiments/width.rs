//! `vctp experiments width`: vehicle widths 1.4–3.0 m × six pitch limits (5–30°) ×
//! before/after the hidden-object reveal, VCTP under policy E: which widths reach
//! the goal, post-reveal length at nominal pitch, starts rejected.

use super::declared::{self, Measured};
use super::grade;
use super::maps;
use super::query::{self, run_plans, PlanRecord, QuerySpec};
use super::report::{f, Table};
use super::runner::RunOptions;
use super::updates::{pitch_binding, policy_e, reveal_recording, PITCH_LIMITS, REVEAL_VARIANT};
use super::Args;
use crate::plot::{self, Background, PlotView, RouteLayer};
use anyhow::Result;
use costd::{CompilerParams, Method};
use plannerd::Obstacles;
use std::fmt::Write as _;
use terrain::{SurfaceCatalogue, TerrainMap, VehicleParams};

const WIDTHS_M: [f64; 5] = [1.4, 1.8, 2.2, 2.6, 3.0];
const NOMINAL_PITCH_DEG: f64 = 20.0;

/// Runs the study and returns the report's Markdown.
pub(super) fn run(args: &Args, opts: &RunOptions) -> Result<String> {
    let cat = SurfaceCatalogue::builtin();
    let (rec, info) = reveal_recording()?;
    let n = rec.increments.len();
    let states: [(&str, TerrainMap); 2] = [
        ("before", maps::replay_prefix(&rec, Some(n - 1))?),
        ("after", maps::replay_prefix(&rec, None)?),
    ];
    let obstacles: Vec<Obstacles> = states.iter().map(|(_, m)| Obstacles::from_map(m)).collect();
    let budget = super::budget(args, 15.0);
    let mut specs = Vec::new();
    for &w in &WIDTHS_M {
        for &p in &PITCH_LIMITS {
            for (si, (state, _)) in states.iter().enumerate() {
                let vehicle = VehicleParams {
                    body_width_m: w,
                    ..VehicleParams::default()
                };
                specs.push((
                    si,
                    QuerySpec {
                        id: format!("width-{w}-p{p:.0}-{state}"),
                        keys: query::keys([
                            ("width_m", format!("{w}")),
                            ("pitch_max_deg", format!("{p}")),
                            ("reveal", (*state).to_string()),
                        ]),
                        method: Method::Vctp,
                        policy: policy_e(p)?,
                        vehicle,
                        compiler: CompilerParams::default(),
                        start: maps::start_pose(&info),
                        goal_xy_m: (info.goal_x_m, info.goal_y_m),
                        budget,
                    },
                ));
            }
        }
    }
    let mlist: Vec<_> = states.iter().map(|(_, m)| m).zip(&obstacles).collect();
    let ran = run_plans(opts, "width", &specs, &mlist, &cat)?;
    let get = |w: f64, p: f64, state: &str| -> Option<&PlanRecord> {
        ran.records.iter().find(|r| {
            r.row.keys.get("width_m") == Some(&format!("{w}"))
                && r.row.keys.get("pitch_max_deg") == Some(&format!("{p}"))
                && r.row.keys.get("reveal").map(String::as_str) == Some(state)
        })
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Vehicle width sweep (`vctp experiments width`)\n\nHidden-object variant {REVEAL_VARIANT}, VCTP, policy E with pitch limits 5–30°; body widths {:?} m (contacts unchanged), before and after the block is revealed: {} queries, budget {:.0} s.\n",
        WIDTHS_M,
        ran.records.len(),
        budget.as_secs_f64()
    );
    let mut t = Table::new(&[
        "width (m)",
        "reached before",
        "reached after",
        "starts rejected",
        "L at 20°, before (m)",
        "L at 20°, after (m)",
        "viol.",
    ]);
    let mut summary = Vec::new();
    for &w in &WIDTHS_M {
        let rs: Vec<&PlanRecord> = ran
            .records
            .iter()
            .filter(|r| r.row.keys.get("width_m") == Some(&format!("{w}")))
            .collect();
        let reached = |s: &str| {
            rs.iter()
                .filter(|r| {
                    r.row.keys.get("reveal").map(String::as_str) == Some(s) && r.row.reached
                })
                .count()
        };
        let rejected = rs
            .iter()
            .filter(|r| r.row.outcome == "start_inadmissible")
            .count();
        let lb = get(w, NOMINAL_PITCH_DEG, "before")
            .filter(|r| r.row.reached)
            .map(|r| r.row.length_m);
        let la = get(w, NOMINAL_PITCH_DEG, "after")
            .filter(|r| r.row.reached)
            .map(|r| r.row.length_m);
        let viol: u32 = rs.iter().map(|r| r.row.violations).sum();
        summary.push((w, reached("before"), reached("after"), rejected, la));
        t.row(vec![
            format!("{w:.1}"),
            format!("{}/6", reached("before")),
            format!("{}/6", reached("after")),
            format!("{rejected}/12"),
            lb.map_or("—".into(), |x| f(x, 2)),
            la.map_or("—".into(), |x| f(x, 2)),
            viol.to_string(),
        ]);
    }
    let _ = writeln!(md, "{}", t.render());
    let _ = writeln!(md, "Paper (RGator detour map): widths 1.4–2.6 m reach the goal under all six pitch policies before and after the reveal; post-reveal length at nominal pitch grows from 33.38 m (1.4 m) to 37.17 m (2.6 m); the 3.0 m envelope rejects the fixed start in all twelve queries.\n");
    let small: Vec<_> = summary.iter().filter(|s| s.0 <= 2.6 + 1e-9).collect();
    let small_reached: usize = small.iter().map(|s| s.1 + s.2).sum();
    let l14 = summary.first().and_then(|s| s.4);
    let l26 = summary
        .iter()
        .find(|s| (s.0 - 2.6).abs() < 1e-9)
        .and_then(|s| s.4);
    let w30 = summary.iter().find(|s| (s.0 - 3.0).abs() < 1e-9);
    let (binds, steepest) = pitch_binding(&VehicleParams::default(), &cat)?;
    let loosest = PITCH_LIMITS[PITCH_LIMITS.len() - 1];
    let same_reach = WIDTHS_M
        .iter()
        .flat_map(|&w| ["before", "after"].map(move |s| (w, s)))
        .filter(|&(w, s)| {
            let r = |p| get(w, p, s).is_some_and(|r| r.row.reached);
            r(PITCH_LIMITS[0]) == r(loosest)
        })
        .count();
    let mut bc = Vec::new();
    if binds == 0 {
        bc.push(grade::ByConstruction {
            claim: "W1's \"under all six pitch policies\": the pitch limit does not decide reachability".to_string(),
            reason: format!(
                "no (cell, heading) pair of either map exceeds the tightest limit, {:.0}° (steepest predicted |pitch| {steepest:.1}°): every pitch policy admits the same pairs",
                PITCH_LIMITS[0]
            ),
            measured: format!(
                "reached at {:.0}° ⇔ reached at {loosest:.0}° for {same_reach}/{} (width, reveal state)",
                PITCH_LIMITS[0],
                2 * WIDTHS_M.len()
            ),
        });
    }
    let graded = declared::grade_all(&declared::WIDTH, |id| {
        Some(match id {
            "W1" => (
                Measured::count(
                    small_reached,
                    12 * small.len(),
                    &format!(
                        " ({})",
                        small
                            .iter()
                            .map(|s| format!("{:.1} m: {}/6 before, {}/6 after", s.0, s.1, s.2))
                            .collect::<Vec<_>>()
                            .join("; ")
                    ),
                ),
                String::new(),
            ),
            "W2" => (
                match (l26, l14) {
                    (Some(b), Some(a)) => Measured::diff(b, a),
                    _ => return None,
                },
                "the block leaves ≥ 7 m of open ground either side, so the detour grows only by the extra half-width; the paper's recorded site is confined".into(),
            ),
            "W3" => (
                Measured::count(
                    w30.map_or(0, |s| s.3),
                    12,
                    &w30.map_or(String::new(), |s| format!(" rejected; {}/6 + {}/6 reached", s.1, s.2)),
                ),
                "our start lies on open ground, where a 3.0 m body fits; the paper's is a start-clearance property of its recorded map".into(),
            ),
            _ => return None,
        })
    });
    let _ = writeln!(md, "{}", declared::section(&graded, &bc, &[]));
    if !args.no_figures {
        let layers: Vec<RouteLayer<'_>> = WIDTHS_M
            .iter()
            .filter_map(|&w| {
                get(w, NOMINAL_PITCH_DEG, "after")
                    .filter(|r| r.row.reached)
                    .map(|r| RouteLayer {
                        label: format!("width {w:.1} m"),
                        poses: &r.route,
                        body_m: Some((VehicleParams::default().body_length_m, w)),
                    })
            })
            .collect();
        if !layers.is_empty() {
            plot::draw_routes(
                &opts.out.join("fig-width.png"),
                &states[1].1,
                (Background::Elevation, PlotView::default()),
                "hidden object after the reveal: routes per vehicle width (pitch 20°)",
                &layers,
                maps::start_pose(&info),
                (info.goal_x_m, info.goal_y_m),
                &VehicleParams::default(),
            )?;
            let _ = writeln!(md, "\n![width](fig-width.png)\n\n*After the reveal, nominal pitch: one route per vehicle width; each footprint drawn at its vehicle's width.*");
        }
    }
    Ok(md)
}
