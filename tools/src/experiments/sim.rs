//! `vctp experiments sim`: the table "Simulation policy comparisons" — surface
//! avoidance (policy A), cross-slope routing (policy B) and contact placement
//! (policy A), every variant × the compared methods, 45 s budget, 2 M coarse /
//! 750 k vehicle-state expansions; our rows beside the paper's, a graded verdict per
//! claim of the text after the table (`claims`, `grade`), the identities that hold by
//! construction, the calibration table, the per-map spread and leave-one-out.

use super::claims::{self, BaselineCheck, FamilyRows, CLAIMS};
use super::grade;
use super::maps::{self, ScenarioMap};
use super::paper;
use super::query::{self, select, PlanRecord, QuerySpec};
use super::report::{common_reached, f, paired, pct, sm, sp, summarise, verdict, CostKind, Table};
use super::runner::RunOptions;
use super::spread::SPREAD_HEADER;
use super::Args;
use anyhow::Result;
use costd::Method;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use terrain::scenario::Family;
use terrain::{Policy, SurfaceCatalogue, VehicleParams};

/// A family of the study with its policy and cost.
struct FamilyCase {
    family: Family,
    policy: &'static str,
    kind: CostKind,
    /// Methods drawn in the figure (the paper's compared rows).
    figure: &'static [Method],
}

const FAMILIES: [FamilyCase; 3] = [
    FamilyCase {
        family: Family::SurfaceAvoidance,
        policy: "A",
        kind: CostKind::Surface,
        figure: &[
            Method::Baseline,
            Method::NoSurface,
            Method::CenterCell,
            Method::Vctp,
        ],
    },
    FamilyCase {
        family: Family::CrossSlope,
        policy: "B",
        kind: CostKind::Attitude,
        figure: &[
            Method::Baseline,
            Method::SlopeMagnitude,
            Method::HeadingAverage,
            Method::Vctp,
        ],
    },
    FamilyCase {
        family: Family::ContactPlacement,
        policy: "A",
        kind: CostKind::Surface,
        figure: &[Method::Baseline, Method::CenterCell, Method::Vctp],
    },
];

/// The joint-bank setting the grass calibration was fitted on: Center surface,
/// w_s 4, 6°/6° (the paper: surface cost 0.0830 over 24.00 m).
const GRASS_ROW: (Method, (f64, f64), f64, f64) = (Method::CenterSurface, (6.0, 6.0), 4.0, 0.0830);

/// Runs the study and returns the report's Markdown.
pub(super) fn run(args: &Args, opts: &RunOptions) -> Result<String> {
    let methods: Vec<Method> = args.methods.clone().unwrap_or_else(|| Method::ALL.to_vec());
    let cat = SurfaceCatalogue::builtin();
    let vehicle = VehicleParams::default();
    let mut scen: Vec<ScenarioMap> = Vec::new();
    for fc in &FAMILIES {
        for v in 0..args.variants {
            scen.push(maps::build(fc.family, v)?);
        }
    }
    let bank_from = scen.len();
    scen.extend(super::joint::bank_maps(args.variants)?);
    let budget = super::budget(args, 45.0);
    let grass_policy = super::joint::bank_policy(GRASS_ROW.1, GRASS_ROW.2)?;
    let ran = query::run_on_maps(opts, "sim", &scen, &cat, |mi, sm| {
        let (policy, pname, ms): (Policy, &str, Vec<Method>) = if mi >= bank_from {
            (grass_policy.clone(), "A[6/6; w_s 4]", vec![GRASS_ROW.0])
        } else {
            let Some(fc) = FAMILIES.iter().find(|c| c.family == sm.family) else {
                return Ok(Vec::new());
            };
            (Policy::builtin(fc.policy)?, fc.policy, methods.clone())
        };
        let specs = ms.into_iter().map(|m| {
            let keys = query::keys([
                ("family", sm.family.name().to_string()),
                ("variant", sm.variant.to_string()),
                ("method", m.name().to_string()),
                ("policy", pname.to_string()),
            ]);
            QuerySpec::on_map(
                sm,
                format!("{}-v{}-{}", sm.family.name(), sm.variant, m.name()),
                keys,
                m,
                policy.clone(),
                vehicle.clone(),
                budget,
            )
        });
        Ok(specs.collect())
    })?;
    let by = |fam: Family, m: Method| -> Vec<&PlanRecord> {
        select(
            &ran.records,
            &[("family", fam.name()), ("method", m.name())],
        )
    };

    let mut graded = Vec::new();
    let mut bc = Vec::new();
    let mut calib = Vec::new();
    let mut spread_t = Table::new(&SPREAD_HEADER);
    let mut detail = String::new();
    let mut per_map = String::new();
    let mut all_reached = true;
    let mut total_viol = 0;
    let mut max_start = 0.0_f64;
    let mut max_goal = 0.0_f64;
    for fc in &FAMILIES {
        let lists: Vec<Vec<&PlanRecord>> = methods.iter().map(|&m| by(fc.family, m)).collect();
        let fam_maps: Vec<&ScenarioMap> = scen.iter().filter(|s| s.family == fc.family).collect();
        let bc_tie = match methods.iter().position(|&m| m == Method::Baseline) {
            Some(i) => claims::bc_ties(&lists[i], &fam_maps, fc.kind, &cat, &vehicle),
            None => Vec::new(),
        };
        let fam = FamilyRows {
            family: fc.family,
            kind: fc.kind,
            lists: methods.iter().copied().zip(lists.iter().cloned()).collect(),
            bc_tie,
        };
        for c in CLAIMS.iter().filter(|c| c.family == fc.family) {
            if let Some(g) = claims::grade_claim(c, &fam) {
                graded.push(g);
            }
        }
        let policy = Policy::builtin(fc.policy)?;
        let uniform_of = |m: Method| -> Result<Vec<(f32, bool)>> {
            fam_maps
                .iter()
                .map(|sm| {
                    let spec = QuerySpec::on_map(
                        sm,
                        String::new(),
                        BTreeMap::new(),
                        m,
                        policy.clone(),
                        vehicle.clone(),
                        budget,
                    );
                    Ok(claims::field_uniform(&super::query::compile(
                        &sm.map, &spec, &cat,
                    )?))
                })
                .collect()
        };
        bc.extend(claims::by_construction(&fam, &uniform_of)?);
        for r in claims::spread_rows(&fam) {
            spread_t.row(r);
        }
        if let Some(base) = fam.of(Method::Baseline) {
            let common = common_reached(&[base.to_vec()]);
            let s = summarise(base, &common, fc.kind);
            if let Some(p) = paper::sim_row(fc.family, Method::Baseline) {
                let input = match fc.family {
                    Family::SurfaceAvoidance => "snow strip length along the line 3.5–5.0 m",
                    Family::CrossSlope => "side-slope angle θ 11.5–12.5°",
                    _ => "gravel c = 0.147 (k_φ 1420)",
                };
                calib.extend(
                    BaselineCheck {
                        ours: (s.length_m, s.cost, s.q),
                        paper: (p.length_m, p.cost, p.q),
                    }
                    .rows(input, fc.family, fc.kind.symbol()),
                );
            }
        }
        let _ = writeln!(per_map, "### {}\n", fc.family.name());
        let _ = writeln!(per_map, "{}", per_map_table(&fam, fc.figure));
        if !args.no_figures {
            if let Some(line) = super::figures::small_multiples(
                opts,
                &fam,
                fc.figure,
                &scen,
                &super::figures::PerMap {
                    stem: fc.family.name(),
                    setting: &format!("policy {}", fc.policy),
                },
            )? {
                let _ = writeln!(per_map, "{line}\n");
            }
        }

        let common = common_reached(&lists);
        let _ = writeln!(
            detail,
            "### {} (policy {}): cost = {}\n",
            fc.family.name(),
            fc.policy,
            fc.kind.symbol()
        );
        let mut t = Table::new(&[
            "Method",
            "n",
            "Goal %",
            "L (m)",
            "Cost",
            "Q_Θ",
            "C_S / C_Z",
            "Ḡ",
            "acc. cost (cost·m)",
            "viol.",
            "max start off. (m)",
            "max goal dist. (m)",
            "paper n",
            "paper Goal %",
            "paper L",
            "paper Cost",
            "paper Q_Θ",
        ]);
        for (m, l) in methods.iter().zip(&lists) {
            let s = summarise(l, &common, fc.kind);
            all_reached &= s.goal_pct >= 100.0;
            total_viol += s.violations;
            max_start = max_start.max(s.max_start_offset_m);
            max_goal = max_goal.max(s.max_goal_distance_m);
            let p = paper::sim_row(fc.family, *m);
            let pc = |g: &dyn Fn(&paper::SimRow) -> String| p.as_ref().map_or("—".to_string(), g);
            t.row(vec![
                m.name().to_string(),
                s.n.to_string(),
                f(s.goal_pct, 1),
                f(s.length_m, 2),
                f(s.cost, 3),
                f(s.q, 4),
                format!("{} / {}", f(s.coverage.0, 2), f(s.coverage.1, 2)),
                f(s.g_bar, 3),
                f(s.acc, 3),
                s.violations.to_string(),
                f(s.max_start_offset_m, 3),
                f(s.max_goal_distance_m, 3),
                pc(&|r| r.n.to_string()),
                pc(&|r| format!("{:.1}", r.goal_pct)),
                pc(&|r| format!("{:.2}", r.length_m)),
                pc(&|r| format!("{:.3}", r.cost)),
                pc(&|r| format!("{:.4}", r.q)),
            ]);
        }
        let _ = writeln!(detail, "{}", t.render());
        let mut pt = Table::new(&[
            "method vs comparator",
            "improved / tied / worsened",
            "identical paths",
            "Δ cost",
            "Δ L",
        ]);
        let mut pairs: Vec<(Method, Method)> = Vec::new();
        let vs_baseline = (Method::Vctp, Method::Baseline);
        for ab in CLAIMS
            .iter()
            .filter(|c| c.family == fc.family)
            .map(|c| (c.a, c.b))
            .chain([vs_baseline])
        {
            if !pairs.contains(&ab) {
                pairs.push(ab);
            }
        }
        for (a, b) in pairs {
            let (Some(la), Some(lb)) = (fam.of(a), fam.of(b)) else {
                continue;
            };
            let c2 = common_reached(&[la.to_vec(), lb.to_vec()]);
            let p = paired(la, lb, &c2, fc.kind);
            let (sa, sb) = (summarise(la, &c2, fc.kind), summarise(lb, &c2, fc.kind));
            pt.row(vec![
                format!("{a} vs {b}"),
                format!("{} / {} / {}", p.improved, p.tied, p.worsened),
                format!("{}/{}", p.identical, p.n),
                sp(pct(sa.cost, sb.cost)),
                sm(sa.length_m - sb.length_m, "m"),
            ]);
        }
        let _ = writeln!(detail, "{}", pt.render());
        if !args.no_figures {
            if let Some(line) = figure(opts, fc, &methods, &lists, &scen)? {
                let _ = writeln!(detail, "{line}\n");
            }
        }
    }
    // Grass: the joint bank's Center-surface row (not a Baseline row).
    let grass = select(
        &ran.records,
        &[
            ("family", Family::JointBank.name()),
            ("method", GRASS_ROW.0.name()),
        ],
    );
    let gs = summarise(
        &grass,
        &common_reached(std::slice::from_ref(&grass)),
        CostKind::Surface,
    );
    calib.push(grade::Calibration {
        input: "grass c = 0.083 (Wong sandy loam 23 %, moduli × 0.40)".to_string(),
        fitted_on: "joint-bank **Center surface** row, w_s 4, 6°/6° (not a Baseline row)".to_string(),
        paper: format!("{:.4}, L 24.00", GRASS_ROW.3),
        ours: format!("{}, L {}", f(gs.cost, 4), f(gs.length_m, 2)),
        matches: Some((gs.cost - GRASS_ROW.3).abs() <= 0.10 * GRASS_ROW.3),
        note: "fitted on the cost (within 10 %); L is not fitted (the paper's 24.00 m is the straight run along the band)".to_string(),
    });
    calib.push(grade::Calibration {
        input: "compacted two-track c = 0.012 (k_φ 60000)".to_string(),
        fitted_on: "none: an uncalibrated placeholder (no paper row fixes it)".to_string(),
        paper: "—".to_string(),
        ours: "—".to_string(),
        matches: None,
        note: "decides contact placement: see `vctp experiments sensitivity` (strip cost c)"
            .to_string(),
    });

    let mut md = ran.heading("Simulation policy comparisons (`vctp experiments sim`)");
    let _ = writeln!(
        md,
        "; {} variants per family; methods: {}; budget {:.0} s, 2 M coarse / 750 k vehicle-state expansions; plus {} joint-bank queries for the grass calibration check. Paper values quoted from its table \"Simulation policy comparisons\" and the text after it; \"—\" where the paper prints no row. Means of L, cost and Q_Θ are over the variants every compared method reached.\n",
        args.variants,
        methods.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "),
        budget.as_secs_f64(),
        grass.len()
    );
    let _ = writeln!(
        md,
        "## Rule (declared before the numbers)\n\n{}",
        grade::rule_text()
    );
    let (r, d, n) = grade::tally(&graded);
    let _ = writeln!(
        md,
        "## Graded verdicts\n\n{r} reproduced, {d} direction only, {n} not reproduced (of {}); {} by construction and {} calibration rows are listed apart and not counted.\n\n{}",
        graded.len(),
        bc.len(),
        calib.len(),
        grade::render_graded(&graded)
    );
    let _ = writeln!(
        md,
        "## By construction (not counted)\n\n{}",
        grade::render_by_construction(&bc)
    );
    let _ = writeln!(
        md,
        "## Calibration (not counted)\n\nEvery calibrated input, the row it was fitted on, and a check of each family's Baseline row (cost within 10 %, L within 0.05 m, Q_Θ within 10 %).\n\n{}",
        grade::render_calibration(&calib)
    );
    let _ = writeln!(
        md,
        "## Spread over the maps\n\nPer-map values of each cost and length claim (per map: that map's own change), the exact two-sided sign test over the maps that are not tied, a 95 % percentile bootstrap interval of the all-maps statistic ({} resamples, fixed seed) and the statistic with each map left out. The eight maps of a family come from one generator: they are configurations, not independent sites.\n\n{}",
        super::spread::BOOTSTRAP_REPS,
        spread_t.render()
    );
    let _ = writeln!(md, "## Per-map results\n\n{per_map}");
    let _ = writeln!(md, "## Tables\n\n{detail}");
    let _ = writeln!(md, "## Endpoints and checks\n");
    let _ = writeln!(
        md,
        "{}",
        verdict(
            all_reached && total_viol == 0 && max_goal <= 0.05 && max_start <= 0.05,
            "all queries reach exact goals (paper: every query, complete coverage; ≤ 0.05 m at both ends)",
            &format!(
                "every query reached: {all_reached}; fine-check violations {total_viol}; largest start offset {max_start:.3} m, largest final goal distance {max_goal:.3} m"
            )
        )
    );
    Ok(md)
}

/// The per-map table of a family: per variant, each shown method's cost and L, and
/// whether the map's ties are by construction.
fn per_map_table(fam: &FamilyRows<'_>, shown: &[Method]) -> String {
    let shown: Vec<Method> = shown
        .iter()
        .copied()
        .filter(|&m| fam.of(m).is_some())
        .collect();
    let mut head = vec!["variant".to_string()];
    for m in &shown {
        head.push(format!("{m} cost"));
        head.push(format!("{m} L (m)"));
    }
    head.push("tie by construction".to_string());
    let refs: Vec<&str> = head.iter().map(String::as_str).collect();
    let mut t = Table::new(&refs);
    let n = shown
        .iter()
        .filter_map(|&m| fam.of(m).map(<[_]>::len))
        .min()
        .unwrap_or(0);
    for i in 0..n {
        let mut row = Vec::new();
        let mut v = 0;
        for &m in &shown {
            if let Some(r) = fam.of(m).and_then(|l| l.get(i)) {
                v = claims::variant_of(r);
                row.push(fam.kind.of(r).map_or("—".to_string(), |c| f(c, 3)));
                row.push(f(r.row.length_m, 2));
            }
        }
        row.insert(0, v.to_string());
        row.push(if fam.is_bc_tie(v) { "yes" } else { "" }.to_string());
        t.row(row);
    }
    t.render()
}

/// Draws the family's figure: the first variant where all figure methods reach the
/// goal and their paths differ (else the first where all reach).
fn figure(
    opts: &RunOptions,
    fc: &FamilyCase,
    methods: &[Method],
    lists: &[Vec<&PlanRecord>],
    scen: &[ScenarioMap],
) -> Result<Option<String>> {
    let shown: Vec<(Method, &Vec<&PlanRecord>)> = fc
        .figure
        .iter()
        .filter_map(|&m| methods.iter().position(|&x| x == m).map(|i| (m, &lists[i])))
        .collect();
    if shown.is_empty() {
        return Ok(None);
    }
    let n = shown.iter().map(|(_, l)| l.len()).min().unwrap_or(0);
    let all_reach = |i: usize| shown.iter().all(|(_, l)| l[i].row.reached);
    let differ = |i: usize| {
        shown
            .iter()
            .any(|(_, l)| !super::report::same_path(l[i], shown[0].1[i]))
    };
    let pick = (0..n)
        .find(|&i| all_reach(i) && differ(i))
        .map(|i| (i, true))
        .or_else(|| (0..n).find(|&i| all_reach(i)).map(|i| (i, false)));
    let Some((i, differs)) = pick else {
        return Ok(Some(format!(
            "No figure for {}: no variant where every shown method reached the goal.",
            fc.family
        )));
    };
    let variant: u32 = shown[0].1[i]
        .row
        .keys
        .get("variant")
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let Some(sc) = scen
        .iter()
        .find(|s| s.family == fc.family && s.variant == variant)
    else {
        return Ok(None);
    };
    let drawn: Vec<super::figures::Drawn<'_>> = shown
        .iter()
        .map(|(m, l)| super::figures::Drawn {
            method: *m,
            poses: &l[i].route,
            label: super::figures::label(*m, fc.kind, l[i]),
        })
        .collect();
    let name = format!("fig-{}.png", fc.family.name());
    super::figures::route_figure(
        &opts.out.join(&name),
        sc,
        fc.kind == CostKind::Attitude,
        &format!(
            "{} variant {variant} (policy {})",
            fc.family.name(),
            fc.policy
        ),
        &drawn,
    )?;
    Ok(Some(format!(
        "![{fam}]({name})\n\n*{fam}, variant {variant}: {}; circle = start, star = goal, line style per method, cost and length in the legend; contours every 0.5 m on slopes.*",
        if differs {
            "the first variant where all shown methods reach the goal and their paths differ"
        } else {
            "no variant has differing paths; the first where all reach"
        },
        fam = fc.family.name()
    )))
}
