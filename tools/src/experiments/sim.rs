//! `vctp experiments sim`: the table "Simulation policy comparisons" — surface
//! avoidance (policy A), cross-slope routing (policy B) and contact placement
//! (policy A), every variant × the compared methods, 45 s budget, 2 M coarse /
//! 750 k vehicle-state expansions; our rows beside the paper's and a verdict per
//! claim of the text after the table.

use super::maps::{self, ScenarioMap};
use super::paper;
use super::query::{run_plans, select, PlanRecord, QuerySpec};
use super::report::{
    common_reached, f, lower, paired, pct, shorter, sm, sp, summarise, verdict, CostKind, Table,
};
use super::runner::RunOptions;
use super::Args;
use crate::plot::{self, Background, RouteLayer};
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
    let budget = super::budget(args, 45.0);
    let mut specs: Vec<(usize, QuerySpec)> = Vec::new();
    for (mi, sm) in scen.iter().enumerate() {
        let Some(fc) = FAMILIES.iter().find(|c| c.family == sm.family) else {
            continue;
        };
        let policy = Policy::builtin(fc.policy)?;
        for &m in &methods {
            let keys = BTreeMap::from([
                ("family".to_string(), sm.family.name().to_string()),
                ("variant".to_string(), sm.variant.to_string()),
                ("method".to_string(), m.name().to_string()),
                ("policy".to_string(), fc.policy.to_string()),
            ]);
            specs.push((
                mi,
                QuerySpec::on_map(
                    sm,
                    format!("{}-v{}-{}", sm.family.name(), sm.variant, m.name()),
                    keys,
                    m,
                    policy.clone(),
                    vehicle.clone(),
                    budget,
                ),
            ));
        }
    }
    let mlist: Vec<_> = scen.iter().map(|s| (&s.map, &s.obstacles)).collect();
    let ran = run_plans(opts, "sim", &specs, &mlist, &cat)?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Simulation policy comparisons (`vctp experiments sim`)\n\n{} queries ({} loaded by --resume); {} variants per family; methods: {}; budget {:.0} s, 2 M coarse / 750 k vehicle-state expansions. Paper values quoted from its table \"Simulation policy comparisons\" and the text after it; \"—\" where the paper prints no row. Means of L, cost and Q_Θ are over the variants every listed method reached.\n",
        ran.records.len(),
        ran.resumed,
        args.variants,
        methods.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "),
        budget.as_secs_f64()
    );
    let by = |fam: Family, m: Method| -> Vec<&PlanRecord> {
        select(
            &ran.records,
            &[("family", fam.name()), ("method", m.name())],
        )
    };
    let mut all_reached = true;
    let mut total_viol = 0;
    let mut max_start = 0.0_f64;
    let mut max_goal = 0.0_f64;
    for fc in &FAMILIES {
        let lists: Vec<Vec<&PlanRecord>> = methods.iter().map(|&m| by(fc.family, m)).collect();
        let common = common_reached(&lists);
        let _ = writeln!(
            md,
            "## {} (policy {}): cost = {}\n",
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
        let _ = writeln!(md, "{}", t.render());
        // Paired comparisons.
        let mut pt = Table::new(&[
            "method vs comparator",
            "improved / tied / worsened",
            "identical paths",
            "Δ cost",
            "Δ L",
        ]);
        let get = |m: Method| methods.iter().position(|&x| x == m).map(|i| &lists[i]);
        let pairs: &[(Method, Method)] = match fc.family {
            Family::SurfaceAvoidance => &[
                (Method::Vctp, Method::Baseline),
                (Method::CenterCell, Method::Baseline),
                (Method::Vctp, Method::CenterCell),
                (Method::NoSurface, Method::Baseline),
            ],
            Family::CrossSlope => &[
                (Method::Vctp, Method::HeadingAverage),
                (Method::Vctp, Method::SlopeMagnitude),
                (Method::Vctp, Method::Baseline),
                (Method::HeadingAverage, Method::Baseline),
                (Method::SlopeMagnitude, Method::Baseline),
            ],
            _ => &[
                (Method::Vctp, Method::CenterCell),
                (Method::Vctp, Method::Baseline),
                (Method::CenterCell, Method::Baseline),
            ],
        };
        for &(a, b) in pairs {
            let (Some(la), Some(lb)) = (get(a), get(b)) else {
                continue;
            };
            let c2 = common_reached(&[la.clone(), lb.clone()]);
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
        let _ = writeln!(md, "{}", pt.render());
        let _ = writeln!(md, "Verdicts:\n");
        for line in verdicts(fc, &methods, &lists) {
            let _ = writeln!(md, "{line}");
        }
        let _ = writeln!(md);
        if !args.no_figures {
            if let Some(line) = figure(opts, fc, &methods, &lists, &scen)? {
                let _ = writeln!(md, "{line}\n");
            }
        }
    }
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

/// Means of one method against a comparator over their common trials.
struct Versus {
    p: super::report::Paired,
    a: super::report::Summary,
    b: super::report::Summary,
}

impl Versus {
    /// The verdict "`finding`" on a lower mean cost of `a` than of `b`, detailed
    /// as the measured change against the paper's (`paper`, e.g. `−39.3 %`).
    fn cost_verdict(&self, finding: &str, paper: &str) -> String {
        verdict(
            lower(self.a.cost, self.b.cost),
            finding,
            &format!(
                "{} vs {paper} ({} vs {})",
                sp(pct(self.a.cost, self.b.cost)),
                f(self.a.cost, 3),
                f(self.b.cost, 3)
            ),
        )
    }

    /// The verdict "`finding`" (`holds` or not) on the mean length difference
    /// L(a) − L(b), detailed against the paper's (`paper`, e.g. `−0.88 m`).
    fn length_verdict(&self, holds: bool, finding: &str, paper: &str) -> String {
        let dl = self.a.length_m - self.b.length_m;
        verdict(holds, finding, &format!("{} vs {paper}", sm(dl, "m")))
    }

    /// How many trials improve, tie and worsen, in words.
    fn counts(&self) -> String {
        format!(
            "{} improve, {} tie, {} worsen of {}",
            self.p.improved, self.p.tied, self.p.worsened, self.p.n
        )
    }
}

fn versus(
    methods: &[Method],
    lists: &[Vec<&PlanRecord>],
    a: Method,
    b: Method,
    kind: CostKind,
) -> Option<Versus> {
    let ia = methods.iter().position(|&m| m == a)?;
    let ib = methods.iter().position(|&m| m == b)?;
    let c = common_reached(&[lists[ia].clone(), lists[ib].clone()]);
    Some(Versus {
        p: paired(&lists[ia], &lists[ib], &c, kind),
        a: summarise(&lists[ia], &c, kind),
        b: summarise(&lists[ib], &c, kind),
    })
}

fn verdicts(fc: &FamilyCase, methods: &[Method], lists: &[Vec<&PlanRecord>]) -> Vec<String> {
    let k = fc.kind;
    let mut out = Vec::new();
    let missing = |what: &str| format!("- **{what}** — not measured (a method was left out)");
    match fc.family {
        Family::ContactPlacement => {
            match versus(methods, lists, Method::Vctp, Method::CenterCell, k) {
                Some(v) => {
                    out.push(v.cost_verdict(
                        "VCTP lowers T̄_known vs Center-cell cost by 39.3 %",
                        "−39.3 %",
                    ));
                    out.push(v.length_verdict(
                        shorter(v.a.length_m, v.b.length_m),
                        "VCTP's routes are 0.88 m shorter than Center-cell cost's",
                        "−0.88 m",
                    ));
                    out.push(verdict(
                        v.p.improved + 1 >= 7 && v.p.improved > v.p.worsened,
                        "seven maps improve and one worsens",
                        &v.counts(),
                    ));
                    out.push(verdict(
                        lower(v.a.acc, v.b.acc),
                        "accumulated surface cost falls from 2.764 to 1.634 cost-metres",
                        &format!("{} → {}", f(v.b.acc, 3), f(v.a.acc, 3)),
                    ));
                }
                None => out.push(missing("VCTP vs Center-cell cost")),
            }
            if let Some(v) = versus(methods, lists, Method::Vctp, Method::Baseline, k) {
                out.push(verdict(
                    lower(v.b.q, v.a.q) && lower(v.a.cost, v.b.cost),
                    "against Baseline, turning raises Q_Θ from 0.0670 to 0.0808 despite lower surface exposure",
                    &format!(
                        "Q_Θ {} → {}, T̄_known {} → {}",
                        f(v.b.q, 4),
                        f(v.a.q, 4),
                        f(v.b.cost, 3),
                        f(v.a.cost, 3)
                    ),
                ));
                out.push(verdict(
                    (v.b.length_m - 30.0).abs() < 0.05 && (v.b.cost - 0.137).abs() <= 0.0137,
                    "Baseline drives the 30.00 m straight crossing (T̄_known 0.137)",
                    &format!("L {} m, T̄_known {}", f(v.b.length_m, 2), f(v.b.cost, 3)),
                ));
            }
        }
        Family::CrossSlope => {
            for c in [Method::HeadingAverage, Method::SlopeMagnitude] {
                match versus(methods, lists, Method::Vctp, c, k) {
                    Some(v) => {
                        out.push(
                            v.cost_verdict(&format!("VCTP lowers F̄ vs {c} by 31.9 %"), "−31.9 %"),
                        );
                        out.push(verdict(
                            v.p.improved == v.p.n && v.p.n > 0,
                            &format!("every map improves vs {c}"),
                            &v.counts(),
                        ));
                        let dl = v.a.length_m - v.b.length_m;
                        out.push(verdict(
                            shorter(v.b.length_m, v.a.length_m),
                            &format!("VCTP adds 14.31 m vs {c}"),
                            &format!("{} vs +14.31 m", sm(dl, "m")),
                        ));
                    }
                    None => out.push(missing(&format!("VCTP vs {c}"))),
                }
                if let Some(v) = versus(methods, lists, c, Method::Baseline, k) {
                    out.push(verdict(
                        v.p.identical == v.p.n && v.p.n > 0,
                        &format!("{c} takes Baseline's direct path"),
                        &format!("identical on {}/{} maps", v.p.identical, v.p.n),
                    ));
                }
            }
            if let Some(v) = versus(methods, lists, Method::Vctp, Method::HeadingAverage, k) {
                let d = pct(v.a.acc, v.b.acc);
                out.push(verdict(
                    d.abs() < 5.0,
                    "accumulated attitude cost almost unchanged (19.01 vs 19.10 cost-metres)",
                    &format!(
                        "VCTP {} vs Heading average {} ({})",
                        f(v.a.acc, 2),
                        f(v.b.acc, 2),
                        sp(d)
                    ),
                ));
            }
            if let Some(v) = versus(methods, lists, Method::Baseline, Method::Baseline, k) {
                out.push(verdict(
                    (v.a.length_m - 30.0).abs() < 0.05 && (v.a.cost - 0.637).abs() < 0.064,
                    "Baseline: L 30.00 m, F̄ 0.637",
                    &format!("L {} m, F̄ {}", f(v.a.length_m, 2), f(v.a.cost, 3)),
                ));
            }
        }
        _ => {
            match versus(methods, lists, Method::Vctp, Method::CenterCell, k) {
                Some(v) => out.push(verdict(
                    v.p.identical == v.p.n && v.p.n > 0,
                    "Center-cell cost and VCTP give identical paths",
                    &format!("identical on {}/{} maps", v.p.identical, v.p.n),
                )),
                None => out.push(missing("Center-cell vs VCTP")),
            }
            match versus(methods, lists, Method::Vctp, Method::Baseline, k) {
                Some(v) => {
                    out.push(v.cost_verdict(
                        "VCTP reduces surface cost by 28.3 % vs Baseline",
                        "−28.3 %",
                    ));
                    out.push(v.length_verdict(
                        shorter(v.b.length_m, v.a.length_m),
                        "for 0.58 m of additional travel",
                        "+0.58 m",
                    ));
                    out.push(verdict(
                        v.p.improved.abs_diff(4) <= 1
                            && v.p.tied.abs_diff(4) <= 1
                            && v.p.worsened == 0,
                        "four maps improve and four tie",
                        &v.counts(),
                    ));
                }
                None => out.push(missing("VCTP vs Baseline")),
            }
            if let Some(v) = versus(methods, lists, Method::NoSurface, Method::Baseline, k) {
                out.push(verdict(
                    v.p.identical == v.p.n && v.p.n > 0,
                    "No surface cost matches Baseline",
                    &format!("identical on {}/{} maps", v.p.identical, v.p.n),
                ));
            }
        }
    }
    out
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
    let layers: Vec<RouteLayer<'_>> = shown
        .iter()
        .map(|(m, l)| RouteLayer {
            label: m.name().to_string(),
            poses: &l[i].route,
            body_m: None,
        })
        .collect();
    let name = format!("fig-{}.png", fc.family.name());
    let bg = if fc.kind == CostKind::Attitude {
        Background::Elevation
    } else {
        Background::Surface
    };
    plot::draw_routes(
        &opts.out.join(&name),
        &sc.map,
        bg,
        &format!(
            "{} variant {variant} (policy {})",
            fc.family.name(),
            fc.policy
        ),
        &layers,
        sc.start(),
        sc.goal(),
        &VehicleParams::default(),
    )?;
    Ok(Some(format!(
        "![{fam}]({name})\n\n*{fam}, variant {variant}: {}; circle = start, star = goal, vehicle footprint every 3 m.*",
        if differs {
            "the first variant where all shown methods reach the goal and their paths differ"
        } else {
            "no variant has differing paths; the first where all reach"
        },
        fam = fc.family.name()
    )))
}
