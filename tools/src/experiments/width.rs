//! `vctp experiments width`: vehicle widths 1.4–3.0 m × six pitch limits (5–30°) ×
//! before/after the hidden-object reveal, VCTP under policy E: which widths reach
//! the goal, post-reveal length at nominal pitch, starts rejected.

use super::maps;
use super::query::{run_plans, PlanRecord, QuerySpec};
use super::report::{f, verdict, Table};
use super::runner::RunOptions;
use super::updates::{policy_e, reveal_recording, PITCH_LIMITS, REVEAL_VARIANT};
use super::Args;
use crate::plot::{self, Background, RouteLayer};
use anyhow::Result;
use costd::{CompilerParams, Method};
use plannerd::check::Obstacles;
use std::collections::BTreeMap;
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
                        keys: BTreeMap::from([
                            ("width_m".to_string(), format!("{w}")),
                            ("pitch_max_deg".to_string(), format!("{p}")),
                            ("reveal".to_string(), (*state).to_string()),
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
    let all_small = small.iter().all(|s| s.1 == 6 && s.2 == 6);
    let l14 = summary.first().and_then(|s| s.4);
    let l26 = summary
        .iter()
        .find(|s| (s.0 - 2.6).abs() < 1e-9)
        .and_then(|s| s.4);
    let w30 = summary.iter().find(|s| (s.0 - 3.0).abs() < 1e-9);
    let lines = [
        verdict(
            all_small,
            "widths 1.4–2.6 m reach the goal under all six pitch limits before and after the reveal",
            &small
                .iter()
                .map(|s| format!("{:.1} m: {}/6 before, {}/6 after", s.0, s.1, s.2))
                .collect::<Vec<_>>()
                .join("; "),
        ),
        verdict(
            matches!((l14, l26), (Some(a), Some(b)) if b > a),
            "post-reveal length at nominal pitch grows with width (33.38 → 37.17 m, 1.4 → 2.6 m)",
            &format!(
                "{} → {} m",
                l14.map_or("—".into(), |x| f(x, 2)),
                l26.map_or("—".into(), |x| f(x, 2))
            ),
        ),
        verdict(
            w30.is_some_and(|s| s.3 == 12),
            "the 3.0 m envelope rejects the fixed start in all twelve queries",
            &w30.map_or("not run".into(), |s| format!("{}/12 starts rejected, {}/6 + {}/6 reached", s.3, s.1, s.2)),
        ),
    ];
    let _ = writeln!(md, "Verdicts:\n");
    for l in lines {
        let _ = writeln!(md, "{l}");
    }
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
                Background::Elevation,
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
