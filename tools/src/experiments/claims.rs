//! The claims of the paper's simulation study (Sec. IV-A, the text after the table
//! "Simulation policy comparisons"), declared with their values and bands before any
//! run, and graded from the measured rows (`grade`); the identities the scenes
//! guarantee (`ByConstruction`), the calibration table and the per-finding spread.

use super::grade::{
    self, count_band_for, Band, ByConstruction, Calibration, Grade, Graded, COST_BAND, FLOOR_TOL,
    LENGTH_BAND, NEAR_BAND,
};
use super::maps::ScenarioMap;
use super::query::PlanRecord;
use super::report::{common_reached, f, same_path, CostKind, TIE_TOLERANCE};
use super::spread::{Spread, Stat};
use anyhow::Result;
use costd::Method;
use terrain::catalogue::vehicle_sinkage;
use terrain::scenario::Family;
use terrain::{Heading, QueryField, SurfaceCatalogue, VehicleParams};

/// What a claim measures on a pair (method a vs comparator b).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Measure {
    /// Relative change of the mean family cost, %.
    Cost,
    /// Difference of the mean lengths, m.
    Length,
    /// Relative change of the mean accumulated cost (cost × L), %.
    Acc,
    /// Relative change of the mean Q_Θ, %.
    Q,
    /// Maps where a's cost is lower (maps tied by construction left out).
    Improved,
    /// Maps where the two routes are the same path (by-construction ties left out).
    Identical,
    /// Leave-one-map-out: omissions that keep the sign of the cost change.
    LooKeeps,
}

/// One declared claim.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Claim {
    /// Stable id.
    pub id: &'static str,
    /// Family.
    pub family: Family,
    /// Method and comparator.
    pub a: Method,
    /// Comparator.
    pub b: Method,
    /// What is measured.
    pub measure: Measure,
    /// The paper's value (counts: of the maps not tied by construction; `None`: all
    /// of them, whatever their number).
    pub paper: Option<f64>,
    /// The paper's words.
    pub text: &'static str,
}

const fn claim(
    id: &'static str,
    family: Family,
    (a, b): (Method, Method),
    measure: Measure,
    paper: Option<f64>,
    text: &'static str,
) -> Claim {
    Claim {
        id,
        family,
        a,
        b,
        measure,
        paper,
        text,
    }
}

use Family::{ContactPlacement as CP, CrossSlope as CS, SurfaceAvoidance as SA};
use Measure as M;
use Method::{
    Baseline as BL, CenterCell as CC, HeadingAverage as HA, SlopeMagnitude as SM, Vctp as V,
};

/// Every graded claim, with the paper's value (percentages from the paper's means
/// where it prints only the means: 2.764 → 1.634 is −40.88 %, Q_Θ 0.0670 → 0.0808 is
/// +20.60 %, T̄ 0.137 → 0.051 is −62.77 %, 19.10 → 19.01 is −0.47 %).
pub(crate) const CLAIMS: [Claim; 18] = [
    claim(
        "SA1",
        SA,
        (V, BL),
        M::Cost,
        Some(-28.3),
        "VCTP reduces surface cost by 28.3 % vs Baseline",
    ),
    claim(
        "SA2",
        SA,
        (CC, BL),
        M::Cost,
        Some(-28.3),
        "Center-cell cost reduces surface cost by 28.3 % vs Baseline",
    ),
    claim(
        "SA3",
        SA,
        (V, BL),
        M::Length,
        Some(0.58),
        "for 0.58 m of additional travel",
    ),
    claim(
        "SA4",
        SA,
        (V, BL),
        M::Improved,
        Some(4.0),
        "four maps improve (the four that can)",
    ),
    claim(
        "SA5",
        SA,
        (V, CC),
        M::Identical,
        None,
        "Center-cell cost and VCTP give identical paths",
    ),
    claim(
        "CS1",
        CS,
        (V, HA),
        M::Cost,
        Some(-31.9),
        "VCTP lowers F̄ by 31.9 % vs Heading average",
    ),
    claim(
        "CS2",
        CS,
        (V, SM),
        M::Cost,
        Some(-31.9),
        "VCTP lowers F̄ by 31.9 % vs Slope magnitude",
    ),
    claim(
        "CS3",
        CS,
        (V, HA),
        M::Improved,
        Some(8.0),
        "every map improves (vs Heading average)",
    ),
    claim(
        "CS4",
        CS,
        (V, SM),
        M::Improved,
        Some(8.0),
        "every map improves (vs Slope magnitude)",
    ),
    claim(
        "CS5",
        CS,
        (V, HA),
        M::Length,
        Some(14.31),
        "while adding 14.31 m",
    ),
    claim(
        "CS6",
        CS,
        (V, HA),
        M::Acc,
        Some(-0.47),
        "accumulated cost almost unchanged (19.01 vs 19.10 cost-m)",
    ),
    claim(
        "CP1",
        CP,
        (V, CC),
        M::Cost,
        Some(-39.3),
        "VCTP lowers T̄_known by 39.3 % vs Center-cell cost",
    ),
    claim(
        "CP2",
        CP,
        (V, CC),
        M::Length,
        Some(-0.88),
        "and route length by 0.88 m",
    ),
    claim(
        "CP3",
        CP,
        (V, CC),
        M::Improved,
        Some(7.0),
        "seven maps improve and one worsens",
    ),
    claim(
        "CP4",
        CP,
        (V, CC),
        M::Acc,
        Some(-40.88),
        "accumulated surface cost falls from 2.764 to 1.634 cost-m",
    ),
    claim(
        "CP5",
        CP,
        (V, CC),
        M::LooKeeps,
        Some(8.0),
        "the mean advantage remains when any one map is omitted",
    ),
    claim(
        "CP6",
        CP,
        (V, BL),
        M::Q,
        Some(20.60),
        "vs Baseline, turning raises Q_Θ from 0.0670 to 0.0808",
    ),
    claim(
        "CP7",
        CP,
        (V, BL),
        M::Cost,
        Some(-62.77),
        "despite lower surface exposure (T̄ 0.137 → 0.051)",
    ),
];

/// The per-map values of a pair over the maps both methods reached.
#[derive(Debug, Clone, Default)]
pub(crate) struct PairMaps {
    /// Variants.
    pub variants: Vec<u32>,
    /// (a, b) family cost.
    pub cost: Vec<(f64, f64)>,
    /// (a, b) length, m.
    pub length: Vec<(f64, f64)>,
    /// (a, b) accumulated cost.
    pub acc: Vec<(f64, f64)>,
    /// (a, b) Q_Θ.
    pub q: Vec<(f64, f64)>,
    /// Same path.
    pub identical: Vec<bool>,
}

/// The variant of a record.
pub(crate) fn variant_of(r: &PlanRecord) -> u32 {
    r.row
        .keys
        .get("variant")
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

/// Per-map values of a against b (records in the same map order).
pub(crate) fn pair_maps(a: &[&PlanRecord], b: &[&PlanRecord], kind: CostKind) -> PairMaps {
    let mut p = PairMaps::default();
    for i in common_reached(&[a.to_vec(), b.to_vec()]) {
        let (ra, rb) = (a[i], b[i]);
        let nan = f64::NAN;
        p.variants.push(variant_of(ra));
        p.cost
            .push((kind.of(ra).unwrap_or(nan), kind.of(rb).unwrap_or(nan)));
        p.length.push((ra.row.length_m, rb.row.length_m));
        p.acc
            .push((kind.acc(ra).unwrap_or(nan), kind.acc(rb).unwrap_or(nan)));
        p.q.push((ra.row.q.unwrap_or(nan), rb.row.q.unwrap_or(nan)));
        p.identical.push(same_path(ra, rb));
    }
    p
}

/// The measured records of one family, per method (map order).
pub(crate) struct FamilyRows<'a> {
    /// Family.
    pub family: Family,
    /// Cost kind.
    pub kind: CostKind,
    /// Methods and their records.
    pub lists: Vec<(Method, Vec<&'a PlanRecord>)>,
    /// Per variant: the tie is by construction (Baseline at the map's cost floor).
    pub bc_tie: Vec<(u32, bool)>,
}

impl FamilyRows<'_> {
    /// The records of a method.
    pub(crate) fn of(&self, m: Method) -> Option<&[&PlanRecord]> {
        self.lists
            .iter()
            .find(|(x, _)| *x == m)
            .map(|(_, l)| l.as_slice())
    }

    /// Whether a variant's tie is by construction.
    pub(crate) fn is_bc_tie(&self, v: u32) -> bool {
        self.bc_tie.iter().any(|&(x, t)| x == v && t)
    }

    /// The pair a vs b.
    pub(crate) fn pair(&self, a: Method, b: Method) -> Option<PairMaps> {
        Some(pair_maps(self.of(a)?, self.of(b)?, self.kind))
    }
}

/// The lowest family cost any route could have on a surface map: the cheapest
/// catalogued surface present, under every contact (None for attitude maps).
pub(crate) fn cost_floor(
    sm: &ScenarioMap,
    kind: CostKind,
    cat: &SurfaceCatalogue,
    vehicle: &VehicleParams,
) -> Option<f64> {
    if kind != CostKind::Surface {
        return None;
    }
    let mut ids: Vec<u8> = sm.map.surface().to_vec();
    ids.sort_unstable();
    ids.dedup();
    ids.iter()
        .filter_map(|&id| cat.get(id))
        .map(|s| vehicle_sinkage(s, vehicle).c)
        .min_by(f64::total_cmp)
}

/// Per variant, whether its ties are by construction: Baseline's route at the floor.
pub(crate) fn bc_ties(
    baseline: &[&PlanRecord],
    scen: &[&ScenarioMap],
    kind: CostKind,
    cat: &SurfaceCatalogue,
    vehicle: &VehicleParams,
) -> Vec<(u32, bool)> {
    baseline
        .iter()
        .map(|r| {
            let v = variant_of(r);
            let floor = scen
                .iter()
                .find(|s| s.variant == v)
                .and_then(|s| cost_floor(s, kind, cat, vehicle));
            let bc = match (floor, kind.of(r)) {
                (Some(fl), Some(c)) => grade::tie_by_construction(c, fl, FLOOR_TOL),
                _ => false,
            };
            (v, bc)
        })
        .collect()
}

/// The span of K over a field's interior (cells ≥ 3 m from the edge, every third
/// cell, every heading) and whether it is uniform (within 1e-3).
pub(crate) fn field_uniform(field: &QueryField) -> (f32, bool) {
    let g = *field.geometry();
    let m = 15u32.min(g.width / 2).min(g.height / 2);
    let ks = (m..g.height - m).step_by(3).flat_map(|j| {
        (m..g.width - m).step_by(3).flat_map(move |i| {
            Heading::ALL
                .into_iter()
                .filter_map(move |h| field.k(g.index(i, j), h))
        })
    });
    grade::uniform(ks, 1e-3)
}

/// Grades one claim on the measured family rows (None: a method was not run).
pub(crate) fn grade_claim(c: &Claim, fam: &FamilyRows<'_>) -> Option<Graded> {
    let p = fam.pair(c.a, c.b)?;
    let eff: Vec<usize> = (0..p.variants.len())
        .filter(|&i| !fam.is_bc_tie(p.variants[i]))
        .collect();
    let n_bc = p.variants.len() - eff.len();
    let bc_note = if n_bc > 0 {
        format!(" ({n_bc} more tie by construction)")
    } else {
        String::new()
    };
    let pct = |v: f64| super::report::sp(v);
    let (paper, ours, band, paper_txt, ours_txt) = match c.measure {
        M::Cost | M::Acc | M::Q => {
            let pairs = match c.measure {
                M::Cost => &p.cost,
                M::Acc => &p.acc,
                _ => &p.q,
            };
            let ours = Stat::RelChange.of(pairs);
            let pv = c.paper.unwrap_or(f64::NAN);
            let band = if c.measure == M::Acc && pv.abs() < 5.0 {
                NEAR_BAND
            } else {
                COST_BAND
            };
            let (ma, mb) = means(pairs);
            (
                pv,
                ours,
                band,
                pct(pv),
                format!("{} ({} vs {})", pct(ours), f(ma, 3), f(mb, 3)),
            )
        }
        M::Length => {
            let ours = Stat::Diff.of(&p.length);
            let pv = c.paper.unwrap_or(f64::NAN);
            (
                pv,
                ours,
                LENGTH_BAND,
                Stat::Diff.fmt(pv),
                Stat::Diff.fmt(ours),
            )
        }
        M::Improved | M::Identical => {
            let hit = |i: usize| match c.measure {
                M::Improved => p.cost[i].0 < p.cost[i].1 - TIE_TOLERANCE,
                _ => p.identical[i],
            };
            let worse = eff
                .iter()
                .filter(|&&i| p.cost[i].0 > p.cost[i].1 + TIE_TOLERANCE)
                .count();
            let k = eff.iter().filter(|&&i| hit(i)).count();
            let n = eff.len();
            let pv = c.paper.unwrap_or(n as f64);
            (
                pv,
                k as f64,
                count_band_for(pv, n),
                format!("{pv:.0}"),
                format!(
                    "{k} of {n}{}{bc_note}",
                    if c.measure == M::Improved {
                        format!(", {worse} worsen")
                    } else {
                        String::new()
                    }
                ),
            )
        }
        M::LooKeeps => {
            let s = Spread::of(&p.cost, Stat::RelChange, 0.1);
            let (lo, hi) = s.loo_range();
            let n = s.loo.len();
            (
                c.paper.unwrap_or(n as f64),
                s.loo_keeps_sign() as f64,
                Band::Count { n, within: 0 },
                format!("{n} of {n}"),
                format!(
                    "{} of {n} (Δ cost {} … {})",
                    s.loo_keeps_sign(),
                    pct(lo),
                    pct(hi)
                ),
            )
        }
    };
    let g = grade::grade(paper, ours, band);
    let note = match (g, c.measure) {
        (Grade::Reproduced, _) => String::new(),
        (_, M::Cost | M::Acc | M::Q | M::Length)
            if ours.is_finite() && paper != 0.0 && !matches!(band, Band::Near { .. }) =>
        {
            format!("ours / paper = {:.2}", ours / paper)
        }
        _ => String::new(),
    };
    Some(Graded {
        id: c.id,
        claim: c.text.to_string(),
        paper: paper_txt,
        ours: ours_txt,
        band: grade::band_words(band),
        grade: g,
        note,
    })
}

fn means(pairs: &[(f64, f64)]) -> (f64, f64) {
    (
        super::report::mean(pairs.iter().map(|p| p.0)),
        super::report::mean(pairs.iter().map(|p| p.1)),
    )
}

/// The identities of one family the scene guarantees, detected and measured.
/// `uniform_of(m)` is the K span of method m's field over each map.
pub(crate) fn by_construction(
    fam: &FamilyRows<'_>,
    uniform_of: &dyn Fn(Method) -> Result<Vec<(f32, bool)>>,
) -> Result<Vec<ByConstruction>> {
    let mut out = Vec::new();
    let candidates: &[(Method, &str)] = match fam.family {
        Family::CrossSlope => &[
            (HA, "Heading average takes Baseline's direct path"),
            (SM, "Slope magnitude takes Baseline's direct path"),
        ],
        Family::SurfaceAvoidance => &[(Method::NoSurface, "No surface cost matches Baseline")],
        _ => &[],
    };
    for &(m, text) in candidates {
        let Some(p) = fam.pair(m, BL) else {
            continue;
        };
        let spans = uniform_of(m)?;
        let all = !spans.is_empty() && spans.iter().all(|s| s.1);
        let max_span = spans.iter().map(|s| s.0).fold(0.0f32, f32::max);
        let same = p.identical.iter().filter(|&&x| x).count();
        let measured = format!("identical on {same}/{} maps", p.identical.len());
        if all {
            out.push(ByConstruction {
                claim: text.to_string(),
                reason: format!(
                    "{m}'s K is uniform on every map (span ≤ {max_span:.1e} over the interior, all headings): it prices distance only, as Baseline does"
                ),
                measured,
            });
        }
    }
    let ties: Vec<u32> = fam.bc_tie.iter().filter(|t| t.1).map(|t| t.0).collect();
    if !ties.is_empty() {
        let same = fam
            .pair(V, BL)
            .map(|p| {
                (0..p.variants.len())
                    .filter(|&i| ties.contains(&p.variants[i]) && p.identical[i])
                    .count()
            })
            .unwrap_or(0);
        out.push(ByConstruction {
            claim: format!(
                "{} maps tie (every method drives Baseline's straight route)",
                ties.len()
            ),
            reason: format!(
                "on variants {:?} Baseline's straight route already has the map's lowest surface cost (the strip never reaches it)",
                ties
            ),
            measured: format!("VCTP = Baseline path on {same}/{} of them", ties.len()),
        });
    }
    Ok(out)
}

/// The spread rows of the cost and length claims of a family.
pub(crate) fn spread_rows(fam: &FamilyRows<'_>) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for c in CLAIMS.iter().filter(|c| c.family == fam.family) {
        let Some(p) = fam.pair(c.a, c.b) else {
            continue;
        };
        let (pairs, stat, zero) = match c.measure {
            M::Cost => (&p.cost, Stat::RelChange, 0.1),
            M::Length => (&p.length, Stat::Diff, 0.01),
            M::Acc => (&p.acc, Stat::RelChange, 0.1),
            M::Q => (&p.q, Stat::RelChange, 0.1),
            _ => continue,
        };
        let s = Spread::of(pairs, stat, zero);
        rows.push(s.row(&format!("{} {} vs {}", c.id, c.a, c.b), stat));
    }
    rows
}

/// One Baseline calibration check: a family's Baseline row against the paper's.
pub(crate) struct BaselineCheck {
    /// Mean L, cost and Q_Θ of Baseline.
    pub ours: (f64, f64, f64),
    /// The paper's.
    pub paper: (f64, f64, f64),
}

impl BaselineCheck {
    /// Rows of the calibration table for this family: the calibrated input checked
    /// on the cost, then L and Q_Θ (not fitted: checks of the scene).
    pub(crate) fn rows(&self, input: &str, family: Family, cost_symbol: &str) -> Vec<Calibration> {
        let (l, c, q) = self.ours;
        let (pl, pc, pq) = self.paper;
        let row =
            |input: String, what: &str, p: String, o: String, ok: bool, note: &str| Calibration {
                input,
                fitted_on: format!("{family} Baseline {what}"),
                paper: p,
                ours: o,
                matches: Some(ok),
                note: note.to_string(),
            };
        let len_note = if (l - pl).abs() < 0.05 {
            "a straight 30.00 m crossing, as the paper's"
        } else {
            "not fitted: the paper's Baseline is not a straight crossing here; on our flat map the straight line is the only shortest route"
        };
        vec![
            row(
                input.to_string(),
                cost_symbol,
                f(pc, 3),
                f(c, 3),
                (c - pc).abs() <= 0.10 * pc,
                "fitted (within 10 %)",
            ),
            row(
                "(geometry: start, goal)".to_string(),
                "L (m)",
                f(pl, 2),
                f(l, 2),
                (l - pl).abs() < 0.05,
                len_note,
            ),
            row(
                "(none: a check)".to_string(),
                "Q_Θ",
                f(pq, 4),
                f(q, 4),
                (q - pq).abs() <= 0.10 * pq,
                "not fitted: Q_Θ also weighs the route's turning demand Ḡ (w_t = 1); a secondary diagnostic",
            ),
        ]
    }
}
