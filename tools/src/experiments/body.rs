//! `vctp experiments body`: the body-aware comparison — surface weight 4, the three
//! allowances, the joint-bank maps; VCTP at attitude weights {0.25 … 64} and the
//! body-cost formulation at weights {1, 4, 16} × lateral priorities {1, 2, 4}, with
//! contacts and with its center-sampling control: (9 + 9 + 9) × 3 × 8 = 648 queries.

use super::declared::{self, Measured};
use super::figures;
use super::grade;
use super::joint::{allowance_key, bank_maps, bank_policy, ALLOWANCES};
use super::query::{self, PlanRecord, QuerySpec};
use super::report::{common_reached, f, lower, paired, summarise, CostKind, Table};
use super::runner::RunOptions;
use super::spread;
use super::Args;
use anyhow::Result;
use costd::{BodyCostParams, CompilerParams, Method};
use std::fmt::Write as _;
use terrain::{SurfaceCatalogue, VehicleParams};

/// VCTP attitude weights.
const ATTITUDE_WEIGHTS: [f64; 9] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0];
/// Body-cost weights × lateral priorities.
const BODY_WEIGHTS: [f64; 3] = [1.0, 4.0, 16.0];
const PRIORITIES: [f64; 3] = [1.0, 2.0, 4.0];

/// One formulation setting.
#[derive(Debug, Clone)]
struct Setting {
    method: Method,
    label: String,
    w_a: f64,
    body: BodyCostParams,
}

fn settings() -> Vec<Setting> {
    let mut out: Vec<Setting> = ATTITUDE_WEIGHTS
        .iter()
        .map(|&w| Setting {
            method: Method::Vctp,
            label: format!("w_a {w}"),
            w_a: w,
            body: BodyCostParams::default(),
        })
        .collect();
    for m in [Method::BodyContacts, Method::BodyCenter] {
        for &w in &BODY_WEIGHTS {
            for &p in &PRIORITIES {
                out.push(Setting {
                    method: m,
                    label: format!("body {w}, lateral {p}"),
                    w_a: 4.0,
                    body: BodyCostParams {
                        weight: w,
                        lateral_priority: p,
                        ..BodyCostParams::default()
                    },
                });
            }
        }
    }
    out
}

/// Runs the study and returns the report's Markdown.
pub(super) fn run(args: &Args, opts: &RunOptions) -> Result<String> {
    let cat = SurfaceCatalogue::builtin();
    let scen = bank_maps(args.variants)?;
    let budget = super::budget(args, 15.0);
    let sets = settings();
    let ran = query::run_on_maps(opts, "body", &scen, &cat, |_, sm| {
        let mut specs = Vec::new();
        for &a in &ALLOWANCES {
            for s in &sets {
                let mut policy = bank_policy(a, 4.0)?;
                policy.w_a = s.w_a;
                let keys = query::keys([
                    ("variant", sm.variant.to_string()),
                    ("allowance", allowance_key(a)),
                    ("method", s.method.name().to_string()),
                    ("setting", s.label.clone()),
                ]);
                specs.push(QuerySpec {
                    compiler: CompilerParams {
                        body: s.body,
                        ..CompilerParams::default()
                    },
                    ..QuerySpec::on_map(
                        sm,
                        format!(
                            "body-v{}-{:.0}_{:.0}-{}-{}",
                            sm.variant,
                            a.0,
                            a.1,
                            s.method.name(),
                            s.label.replace([' ', ','], "")
                        ),
                        keys,
                        s.method,
                        policy,
                        VehicleParams::default(),
                        budget,
                    )
                });
            }
        }
        Ok(specs)
    })?;
    let select = |a: (f64, f64), m: Method, label: &str| -> Vec<&PlanRecord> {
        let a = allowance_key(a);
        query::select(
            &ran.records,
            &[("allowance", &a), ("method", m.name()), ("setting", label)],
        )
    };
    let mut md = ran.heading("Body-aware comparison (`vctp experiments body`)");
    let _ = writeln!(
        md,
        ": joint-bank maps 0..{}, surface weight 4, allowances 20°/15°, 20°/6°, 6°/6°; VCTP at w_a ∈ {{0.25, …, 64}}; body cost (weights {{1, 4, 16}} × lateral priorities {{1, 2, 4}}) with contacts and with center sampling; budget {:.0} s. Means per setting over all goal-reaching maps of that setting.\n",
        args.variants,
        budget.as_secs_f64()
    );
    let mut t = Table::new(&[
        "allowance",
        "method",
        "setting",
        "Goal %",
        "L (m)",
        "T̄_known",
        "F̄",
        "Ḡ",
        "viol.",
    ]);
    for &a in &ALLOWANCES {
        for s in &sets {
            let l = select(a, s.method, &s.label);
            let common: Vec<usize> = (0..l.len()).filter(|&i| l[i].row.reached).collect();
            let sum = summarise(&l, &common, CostKind::Surface);
            t.row(vec![
                allowance_key(a),
                s.method.name().into(),
                s.label.clone(),
                f(sum.goal_pct, 1),
                f(sum.length_m, 2),
                f(sum.t_known, 4),
                f(sum.f_bar, 5),
                f(sum.g_bar, 4),
                sum.violations.to_string(),
            ]);
        }
    }
    let _ = writeln!(md, "{}", t.render());

    let viol: u32 = ran.records.iter().map(|r| r.row.violations).sum();
    let tight = (6.0, 6.0);
    let nominal = (20.0, 15.0);
    let both = |a, m1, l1: &str, m2, l2: &str| {
        let x = select(a, m1, l1);
        let y = select(a, m2, l2);
        let c = common_reached(&[x.clone(), y.clone()]);
        (
            summarise(&x, &c, CostKind::Surface),
            summarise(&y, &c, CostKind::Surface),
            paired(&x, &y, &c, CostKind::Surface),
        )
    };
    let b11 = "body 1, lateral 1";
    let (bc, vc, pbv) = both(tight, Method::BodyContacts, b11, Method::Vctp, "w_a 4");
    let mut pt = Table::new(&[
        "6°/6°",
        "T̄_known (ours)",
        "(paper)",
        "F̄ (ours)",
        "(paper)",
        "L (ours)",
        "(paper)",
    ]);
    pt.row(paper_row(
        "body-contacts (1, 1)",
        &bc,
        ["0.0591", "0.00146", "27.68"],
    ));
    pt.row(paper_row("vctp w_a 4", &vc, ["0.0576", "0.01294", "27.60"]));
    let (bct, bce, pce) = both(tight, Method::BodyContacts, b11, Method::BodyCenter, b11);
    pt.row(paper_row(
        "body-center (1, 1)",
        &bce,
        ["0.0830", "—", "24.00"],
    ));
    let _ = writeln!(md, "{}", pt.render());

    // Contacts vs center, per allowance: settings where the mean surface cost falls.
    let mut falls = Vec::new();
    for &a in &ALLOWANCES {
        let (mut fall, mut tie, mut rise) = (0usize, 0usize, 0usize);
        for &w in &BODY_WEIGHTS {
            for &p in &PRIORITIES {
                let l = format!("body {w}, lateral {p}");
                let (x, y, _) = both(a, Method::BodyContacts, &l, Method::BodyCenter, &l);
                if lower(x.t_known, y.t_known) {
                    fall += 1;
                } else if lower(y.t_known, x.t_known) {
                    rise += 1;
                } else {
                    tie += 1;
                }
            }
        }
        falls.push((a, fall, tie, rise));
    }
    // Dominance: the best mean per metric over each formulation's settings.
    let best = |m: Method, labels: &[String], a| {
        let sums: Vec<_> = labels
            .iter()
            .map(|l| {
                let x = select(a, m, l);
                let c: Vec<usize> = (0..x.len()).filter(|&i| x[i].row.reached).collect();
                summarise(&x, &c, CostKind::Surface)
            })
            .collect();
        (
            sums.iter()
                .map(|s| s.length_m)
                .fold(f64::INFINITY, f64::min),
            sums.iter().map(|s| s.t_known).fold(f64::INFINITY, f64::min),
            sums.iter().map(|s| s.f_bar).fold(f64::INFINITY, f64::min),
        )
    };
    let vl: Vec<String> = ATTITUDE_WEIGHTS
        .iter()
        .map(|w| format!("w_a {w}"))
        .collect();
    let bl: Vec<String> = BODY_WEIGHTS
        .iter()
        .flat_map(|w| {
            PRIORITIES
                .iter()
                .map(move |p| format!("body {w}, lateral {p}"))
        })
        .collect();
    let mut dominated = Vec::new();
    for &a in &ALLOWANCES {
        let v = best(Method::Vctp, &vl, a);
        let b = best(Method::BodyContacts, &bl, a);
        let v_all = v.0 <= b.0 && v.1 <= b.1 && v.2 <= b.2;
        let b_all = b.0 <= v.0 && b.1 <= v.1 && b.2 <= v.2;
        dominated.push((a, v_all || b_all, v, b));
    }
    let (nc, ne, pnom) = both(nominal, Method::BodyContacts, b11, Method::BodyCenter, b11);
    let exact = ran
        .records
        .iter()
        .filter(|r| r.row.reached && r.row.goal_distance_m.is_some_and(|d| d <= 0.05))
        .count();
    let free = dominated.iter().filter(|d| !d.1).count();
    let dom_text = dominated
        .iter()
        .map(|(a, d, v, b)| {
            format!(
                "{}: best (L, T̄, F̄) vctp ({}, {}, {}) vs body-contacts ({}, {}, {}){}",
                allowance_key(*a),
                f(v.0, 2),
                f(v.1, 4),
                f(v.2, 5),
                f(b.0, 2),
                f(b.1, 4),
                f(b.2, 5),
                if *d { " — one dominates" } else { "" }
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let rises: usize = falls.iter().map(|x| x.3).sum();
    let fall = |i: usize| {
        let (_, fa, ti, ri) = falls[i];
        Measured::count(fa, 9, &format!(" fall, {ti} tie, {ri} rise"))
    };
    let per_map = |p: &super::report::Paired, k: usize, what: &str| {
        Measured::count(
            k,
            p.n,
            &format!(
                " {what} ({} improve / {} tie / {} worsen)",
                p.improved, p.tied, p.worsened
            ),
        )
    };
    let same = |p: &super::report::Paired, what: &str| {
        format!("same paths: {what} on {}/{} maps", p.identical, p.n)
    };
    let s_bv = same(&pbv, "body-contacts (1, 1) = VCTP w_a 4");
    let s_ce = same(&pce, "contacts = center, 6°/6°");
    let s_nom = same(&pnom, "contacts = center, 20°/15°");
    let graded = declared::grade_all(&declared::BODY, |id| {
        Some(match id {
            "B1" => (
                Measured::count(
                    exact,
                    ran.records.len(),
                    &format!(" within 0.05 m ({viol} fine-check violations)"),
                ),
                String::new(),
            ),
            "B2" => (Measured::change(bc.t_known, vc.t_known, 4), s_bv.clone()),
            "B3" => (Measured::change(bc.f_bar, vc.f_bar, 5), s_bv.clone()),
            "B4" => (Measured::diff(bc.length_m, vc.length_m), s_bv.clone()),
            "B5" => (
                Measured::count(free, dominated.len(), &format!(" ({dom_text})")),
                String::new(),
            ),
            "B6" => (fall(0), String::new()),
            "B7" => (fall(1), String::new()),
            "B8" => (fall(2), String::new()),
            "B9" => (Measured::count(rises, 27, ""), String::new()),
            "B10" => (per_map(&pce, pce.improved, "improve"), s_ce.clone()),
            "B11" => (Measured::diff(bct.length_m, bce.length_m), s_ce.clone()),
            "B12" => (per_map(&pnom, pnom.improved, "improve"), s_nom.clone()),
            "B13" => (per_map(&pnom, pnom.worsened, "worsen"), s_nom.clone()),
            "B14" => (
                Measured::holds(
                    lower(nc.t_known, ne.t_known),
                    format!(
                        "contacts {} vs center {}",
                        f(nc.t_known, 4),
                        f(ne.t_known, 4)
                    ),
                ),
                s_nom.clone(),
            ),
            _ => return None,
        })
    });
    let calib = [grade::Calibration {
        input: "grass c = 0.083 (fitted in `sim` on the joint bank's Center-surface row)".to_string(),
        fitted_on: "check: Body cost + center (1, 1), 6°/6° (the paper: center sampling costs 0.0830 over 24 m)".to_string(),
        paper: "0.0830, L 24.00".to_string(),
        ours: format!("{}, L {}", f(bce.t_known, 4), f(bce.length_m, 2)),
        matches: Some((bce.t_known - 0.0830).abs() <= 0.10 * 0.0830),
        note: "the straight run along the grass band: the grass calibration, not a finding; B10 and B11 are relative to it".to_string(),
    }];
    let _ = writeln!(md, "{}", declared::section(&graded, &[], &calib));
    let contacts = select(tight, Method::BodyContacts, b11);
    let vctp4 = select(tight, Method::Vctp, "w_a 4");
    let center = select(tight, Method::BodyCenter, b11);
    let (sf, at) = (CostKind::Surface, CostKind::Attitude);
    let rows = vec![
        spread::pair_row(
            "B2 body-contacts (1, 1) vs vctp w_a 4, T̄",
            &contacts,
            &vctp4,
            sf,
            false,
        ),
        spread::pair_row(
            "B3 body-contacts (1, 1) vs vctp w_a 4, F̄",
            &contacts,
            &vctp4,
            at,
            false,
        ),
        spread::pair_row(
            "B4 body-contacts (1, 1) vs vctp w_a 4, L",
            &contacts,
            &vctp4,
            sf,
            true,
        ),
        spread::pair_row(
            "B10 body-contacts vs body-center (1, 1), T̄",
            &contacts,
            &center,
            sf,
            false,
        ),
        spread::pair_row(
            "B11 body-contacts vs body-center (1, 1), L",
            &contacts,
            &center,
            sf,
            true,
        ),
    ];
    let _ = writeln!(md, "{}", spread::section(rows));
    let at = |a: (f64, f64)| {
        vec![
            (Method::BodyContacts, select(a, Method::BodyContacts, b11)),
            (Method::BodyCenter, select(a, Method::BodyCenter, b11)),
            (Method::Vctp, select(a, Method::Vctp, "w_a 4")),
        ]
    };
    let what = "body (1, 1) with contacts and center, VCTP w_a 4";
    let (tight_s, nominal_s) = (format!("6°/6°: {what}"), format!("20°/15°: {what}"));
    let sets = vec![
        ("6_6", tight_s.as_str(), at(tight)),
        ("20_15", nominal_s.as_str(), at(nominal)),
    ];
    let per_map = figures::per_map_section(opts, args.no_figures, &scen, sets)?;
    let _ = writeln!(md, "{per_map}");
    Ok(md)
}

/// A row of the paper-comparison table: `label`, then T̄_known, F̄ and L of `s`,
/// each followed by the paper's value (`paper`, in that order).
fn paper_row(label: &str, s: &super::report::Summary, paper: [&str; 3]) -> Vec<String> {
    vec![
        label.into(),
        f(s.t_known, 4),
        paper[0].into(),
        f(s.f_bar, 5),
        paper[1].into(),
        f(s.length_m, 2),
        paper[2].into(),
    ]
}
