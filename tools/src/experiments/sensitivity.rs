//! `vctp experiments sensitivity --out DIR`: one-at-a-time sweeps of the inputs that
//! decide each finding of `sim` (issue 23) — the compacted strip cost c and the
//! road's distance (contact placement), the side-slope angle, w_a and the roll and
//! pitch limits (cross-slope), the surface weight (surface avoidance), and on the
//! joint bank the surface weight, grass's cost and the shoulders' bank angle (for the joint
//! study's J2/J5 and the body study's B10/B11, body cost (1, 1)) — each finding's
//! statistic and grade at every swept value, where it flips, and a figure per
//! finding. Coarse sweeps (5–9 values each) to keep the run to a minute or so; the
//! flip points are bracketed by neighbouring values, not located exactly. Reported,
//! never tuned to: the scenes and `sim` keep their declared inputs.

use super::claims::{pair_maps, PairMaps};
use super::figures::{self, Curve};
use super::grade::{self, Band, Grade, COST_BAND, LENGTH_BAND};
use super::maps::{self, ScenarioMap};
use super::query::{self, select, PlanRecord, QuerySpec};
use super::report::{f, CostKind, Table, TIE_TOLERANCE};
use super::runner::{self, RunOptions};
use super::spread::Stat;
use super::Args;
use anyhow::{Context, Result};
use costd::Method;
use ipc_types::MapCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use terrain::catalogue::vehicle_sinkage;
use terrain::scenario::{surface_ids as sid, Family};
use terrain::{Policy, SurfaceCatalogue, VehicleParams};

/// An input that a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Knob {
    /// Cost c of the compacted two-track (catalogue ID 8).
    StripCost,
    /// Near edge of the paved road from the line, m (all variants alike).
    RoadEdge,
    /// Side-slope angle, degrees (every variant scaled by tan θ / tan 12°).
    SlopeDeg,
    /// Attitude weight w_a.
    AttitudeWeight,
    /// Roll limit, degrees.
    RollDeg,
    /// Pitch limit, degrees.
    PitchDeg,
    /// Surface weight w_s.
    SurfaceWeight,
    /// How far the snow strip reaches past the line on the crossing maps, m (the
    /// lateral detour a bypass needs; the tie maps are left as they are).
    StripReach,
    /// Cost c of grass (catalogue ID 4; its Bekker moduli scaled together).
    GrassCost,
    /// The joint bank's shoulder heights scaled by this factor (bank angles ≈ ×
    /// the factor: the seeded 4–9° become 1–4.5° at 0.5).
    BankScale,
}

/// One sweep: a knob over values on one family.
struct Sweep {
    name: &'static str,
    family: Family,
    knob: Knob,
    label: &'static str,
    values: &'static [f64],
    /// The value `sim` uses (the mean over variants where they differ).
    nominal: f64,
}

const SWEEPS: [Sweep; 11] = [
    Sweep {
        name: "strip-cost",
        family: Family::ContactPlacement,
        knob: Knob::StripCost,
        label: "compacted strip cost c",
        values: &[0.0, 0.012, 0.03, 0.045, 0.06, 0.075, 0.09, 0.12],
        nominal: 0.012,
    },
    Sweep {
        name: "road-edge",
        family: Family::ContactPlacement,
        knob: Knob::RoadEdge,
        label: "road near edge from the line (m)",
        values: &[1.0, 2.0, 3.0, 4.5, 6.0, 8.0],
        nominal: 4.5,
    },
    Sweep {
        name: "slope",
        family: Family::CrossSlope,
        knob: Knob::SlopeDeg,
        label: "side-slope angle (°, variants ±0.5°)",
        values: &[4.0, 6.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0],
        nominal: 12.0,
    },
    Sweep {
        name: "w-a",
        family: Family::CrossSlope,
        knob: Knob::AttitudeWeight,
        label: "attitude weight w_a",
        values: &[1.0, 2.0, 2.5, 3.0, 4.0, 8.0, 16.0],
        nominal: 4.0,
    },
    Sweep {
        name: "roll",
        family: Family::CrossSlope,
        knob: Knob::RollDeg,
        label: "roll limit (°)",
        values: &[13.0, 15.0, 18.0, 20.0, 22.0, 30.0],
        nominal: 15.0,
    },
    Sweep {
        name: "pitch",
        family: Family::CrossSlope,
        knob: Knob::PitchDeg,
        label: "pitch limit (°)",
        values: &[10.0, 12.5, 15.0, 20.0, 30.0],
        nominal: 20.0,
    },
    Sweep {
        name: "w-s",
        family: Family::SurfaceAvoidance,
        knob: Knob::SurfaceWeight,
        label: "surface weight w_s",
        values: &[1.0, 2.0, 4.0, 8.0, 16.0],
        nominal: 4.0,
    },
    Sweep {
        name: "strip-reach",
        family: Family::SurfaceAvoidance,
        knob: Knob::StripReach,
        label: "snow strip reach past the line (m)",
        values: &[0.3, 0.6, 0.95, 1.3, 1.7, 2.5, 4.0],
        nominal: 0.95,
    },
    Sweep {
        name: "bank-w-s",
        family: Family::JointBank,
        knob: Knob::SurfaceWeight,
        label: "surface weight w_s (joint bank, 6°/6°)",
        values: &[2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 16.0],
        nominal: 4.0,
    },
    Sweep {
        name: "grass-cost",
        family: Family::JointBank,
        knob: Knob::GrassCost,
        label: "grass cost c",
        values: &[0.04, 0.083, 0.12, 0.16, 0.2, 0.3],
        nominal: 0.083,
    },
    Sweep {
        name: "bank-angle",
        family: Family::JointBank,
        knob: Knob::BankScale,
        label: "shoulder bank angle (× the seeded 4–9°)",
        values: &[0.25, 0.5, 0.75, 1.0, 1.5, 2.0],
        nominal: 1.0,
    },
];

/// A finding followed across sweeps: method a vs b, the statistic, the paper's value
/// and band.
struct Finding {
    id: &'static str,
    family: Family,
    a: Method,
    b: Method,
    what: What,
    paper: f64,
    text: &'static str,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum What {
    Cost,
    Length,
    /// Maps where a's route is the same path as b's (of the maps where Baseline is
    /// not already at the cost floor; on surface avoidance: the crossing maps).
    Identical,
}

const FINDINGS: [Finding; 11] = [
    Finding {
        id: "CP1",
        family: Family::ContactPlacement,
        a: Method::Vctp,
        b: Method::CenterCell,
        what: What::Cost,
        paper: -39.3,
        text: "contact placement: VCTP vs Center-cell Δ T̄_known (%)",
    },
    Finding {
        id: "CP2",
        family: Family::ContactPlacement,
        a: Method::Vctp,
        b: Method::CenterCell,
        what: What::Length,
        paper: -0.88,
        text: "contact placement: VCTP vs Center-cell ΔL (m)",
    },
    Finding {
        id: "CS1",
        family: Family::CrossSlope,
        a: Method::Vctp,
        b: Method::HeadingAverage,
        what: What::Cost,
        paper: -31.9,
        text: "cross-slope: VCTP vs Heading average Δ F̄ (%)",
    },
    Finding {
        id: "CS5",
        family: Family::CrossSlope,
        a: Method::Vctp,
        b: Method::HeadingAverage,
        what: What::Length,
        paper: 14.31,
        text: "cross-slope: VCTP vs Heading average ΔL (m)",
    },
    Finding {
        id: "SA1",
        family: Family::SurfaceAvoidance,
        a: Method::Vctp,
        b: Method::Baseline,
        what: What::Cost,
        paper: -28.3,
        text: "surface avoidance: VCTP vs Baseline Δ T̄_known (%)",
    },
    Finding {
        id: "SA3",
        family: Family::SurfaceAvoidance,
        a: Method::Vctp,
        b: Method::Baseline,
        what: What::Length,
        paper: 0.58,
        text: "surface avoidance: VCTP vs Baseline ΔL (m)",
    },
    Finding {
        id: "SA5",
        family: Family::SurfaceAvoidance,
        a: Method::Vctp,
        b: Method::CenterCell,
        what: What::Identical,
        paper: 4.0,
        text: "surface avoidance: crossing maps where Center-cell = VCTP",
    },
    Finding {
        id: "J2",
        family: Family::JointBank,
        a: Method::Vctp,
        b: Method::CenterSurface,
        what: What::Cost,
        paper: -30.6,
        text: "joint bank (6°/6°): VCTP vs Center surface Δ T̄_known (%)",
    },
    Finding {
        id: "J5",
        family: Family::JointBank,
        a: Method::Vctp,
        b: Method::CenterSurface,
        what: What::Length,
        paper: 3.60,
        text: "joint bank (6°/6°): VCTP vs Center surface ΔL (m)",
    },
    // The body study's contacts-vs-center comparison at (1, 1), 6°/6°: the paper's
    // change of means 0.0591 vs 0.0830 (its B10 counts the maps), and B11's length.
    Finding {
        id: "B10",
        family: Family::JointBank,
        a: Method::BodyContacts,
        b: Method::BodyCenter,
        what: What::Cost,
        paper: -28.8,
        text: "body (1, 1), 6°/6°: contacts vs center Δ T̄_known (%)",
    },
    Finding {
        id: "B11",
        family: Family::JointBank,
        a: Method::BodyContacts,
        b: Method::BodyCenter,
        what: What::Length,
        paper: 3.68,
        text: "body (1, 1), 6°/6°: contacts vs center ΔL (m)",
    },
];

/// The methods a family's sweeps run.
fn methods(family: Family) -> Vec<Method> {
    FINDINGS
        .iter()
        .filter(|x| x.family == family)
        .flat_map(|x| [x.a, x.b])
        .fold(Vec::new(), |mut v, m| {
            if !v.contains(&m) {
                v.push(m);
            }
            v
        })
}

/// The policy of a family's queries at a sweep value.
fn policy(sw: &Sweep, x: f64) -> Result<Policy> {
    let mut p = match sw.family {
        Family::CrossSlope => Policy::builtin("B")?,
        // The paper's headline setting of the bank: w_s 4 at 6°/6°.
        Family::JointBank => super::joint::bank_policy((6.0, 6.0), 4.0)?,
        _ => Policy::builtin("A")?,
    };
    match sw.knob {
        Knob::AttitudeWeight => p.w_a = x,
        Knob::RollDeg => p.roll_max_deg = x,
        Knob::PitchDeg => p.pitch_max_deg = x,
        Knob::SurfaceWeight => p.w_s = x,
        _ => {}
    }
    Ok(p)
}

/// The built-in catalogue with the compacted two-track's k_φ set so that its cost
/// for `vehicle` is `c` (rigid at c = 0); returns it with the cost it achieves.
fn catalogue_with_strip_cost(c: f64, vehicle: &VehicleParams) -> Result<(SurfaceCatalogue, f64)> {
    let load = vehicle.wheel_loads_kn().into_iter().fold(0.0, f64::max);
    let (r, b) = (vehicle.wheel_radius_m, vehicle.wheel_width_m);
    catalogue_with(sid::COMPACTED, c, vehicle, |n, k_c, _k_phi| {
        // c = z/R, z = [F / (k_φ b √(2R))]^(1/(n+½)) with k_c = 0.
        (k_c, load / ((c * r).powf(n + 0.5) * b * (2.0 * r).sqrt()))
    })
}

/// The built-in catalogue with grass's two Bekker moduli scaled by one factor so
/// that its cost for `vehicle` is `c` (z ∝ (k_c/b + k_φ)^(−1/(n+½))); returns it
/// with the cost it achieves.
fn catalogue_with_grass_cost(c: f64, vehicle: &VehicleParams) -> Result<(SurfaceCatalogue, f64)> {
    let base = SurfaceCatalogue::builtin();
    let now = base
        .get(sid::GRASS)
        .map_or(f64::NAN, |s| vehicle_sinkage(s, vehicle).c);
    catalogue_with(sid::GRASS, c, vehicle, |n, k_c, k_phi| {
        let scale = (now / c).powf(n + 0.5);
        (k_c * scale, k_phi * scale)
    })
}

/// The built-in catalogue with surface `id` given the moduli `moduli(n, k_c, k_φ)`
/// returns (rigid when `c` ≤ 0); returns it with the cost it achieves.
fn catalogue_with(
    id: u8,
    c: f64,
    vehicle: &VehicleParams,
    moduli: impl Fn(f64, f64, f64) -> (f64, f64),
) -> Result<(SurfaceCatalogue, f64)> {
    let base = SurfaceCatalogue::builtin();
    let mut toml = String::new();
    for s in base.iter() {
        let (rigid, n, mut k_c, mut k_phi) = (s.rigid, s.n, s.k_c, s.k_phi);
        let rigid = rigid || (s.id == id && c <= 0.0);
        if s.id == id && c > 0.0 {
            (k_c, k_phi) = moduli(n, k_c, k_phi);
        }
        let _ = writeln!(
            toml,
            "[[surface]]\nid = {}\nname = {:?}\nrigid = {rigid}\nn = {n:?}\nk_c = {k_c:?}\nk_phi = {k_phi:?}\nsource = {:?}\n",
            s.id, s.name, s.source
        );
    }
    let cat = SurfaceCatalogue::from_toml(&toml).context("internal: the swept catalogue")?;
    let got = cat
        .get(id)
        .map_or(f64::NAN, |s| vehicle_sinkage(s, vehicle).c);
    Ok((cat, got))
}

/// The family's maps at a sweep value (None: the nominal maps serve).
fn maps_at(sw: &Sweep, x: f64, variants: u32) -> Result<Option<Vec<ScenarioMap>>> {
    match sw.knob {
        // Elevations scaled: the side slope by tan θ / tan 12°, the banks by x.
        Knob::SlopeDeg | Knob::BankScale => {
            let k = if sw.knob == Knob::SlopeDeg {
                x.to_radians().tan() / 12f64.to_radians().tan()
            } else {
                x
            };
            let edit = move |_: f64, _: f64, c: &mut MapCell| {
                c.z_support_m *= k as f32;
                c.z_upper_m *= k as f32;
            };
            (0..variants)
                .map(|v| maps::build_with(sw.family, v, &edit))
                .collect::<Result<_>>()
                .map(Some)
        }
        Knob::RoadEdge => (0..variants)
            .map(|v| {
                let nominal = maps::build(sw.family, v)?;
                let g = *nominal.map.geometry();
                let paved: Vec<f64> = (0..g.height)
                    .flat_map(|j| (0..g.width).map(move |i| (i, j)))
                    .filter(|&(i, j)| nominal.map.surface()[g.index(i, j)] == sid::PAVEMENT)
                    .map(|(i, j)| g.cell_center(i, j).1)
                    .collect();
                let below = super::report::mean(paved.iter().copied()) < terrain::scenario::START.1;
                let s = if below { 1.0 } else { -1.0 };
                let edit = move |_: f64, y: f64, c: &mut MapCell| {
                    let off = s * (terrain::scenario::START.1 - y);
                    if c.surface == sid::PAVEMENT {
                        c.surface = sid::GRAVEL;
                    }
                    if (x..x + 4.0).contains(&off) && c.surface == sid::GRAVEL {
                        c.surface = sid::PAVEMENT;
                    }
                };
                maps::build_with(sw.family, v, &edit)
            })
            .collect::<Result<_>>()
            .map(Some),
        Knob::StripReach => (0..variants)
            .map(|v| {
                let nominal = maps::build(sw.family, v)?;
                match strip_of(&nominal) {
                    Some((x0, x1, side)) => {
                        let end = terrain::scenario::START.1 + side * x;
                        let edit = move |cx: f64, y: f64, c: &mut MapCell| {
                            if (x0..=x1).contains(&cx) {
                                c.surface = if side * (y - end) < 0.0 {
                                    sid::SNOW
                                } else {
                                    sid::DIRT
                                };
                            }
                        };
                        maps::build_with(sw.family, v, &edit)
                    }
                    None => Ok(nominal),
                }
            })
            .collect::<Result<_>>()
            .map(Some),
        _ => Ok(None),
    }
}

/// The snow strip of a crossing surface-avoidance map: its cell-centre x range and
/// side (+1: it comes up from the bottom edge); None when it does not reach the line.
fn strip_of(sm: &ScenarioMap) -> Option<(f64, f64, f64)> {
    let g = *sm.map.geometry();
    let snow: Vec<(f64, f64)> = (0..g.height)
        .flat_map(|j| (0..g.width).map(move |i| (i, j)))
        .filter(|&(i, j)| sm.map.surface()[g.index(i, j)] == sid::SNOW)
        .map(|(i, j)| g.cell_center(i, j))
        .collect();
    let line = terrain::scenario::START.1;
    let (ylo, yhi) = snow
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if !(ylo < line && line < yhi) {
        return None;
    }
    let (x0, x1) = snow
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let side = if ylo < 1.0 { 1.0 } else { -1.0 };
    Some((x0, x1, side))
}

/// One query of the study.
struct Item {
    map: usize,
    cat: usize,
    spec: QuerySpec,
}

/// A finding's value and grade at one sweep point.
struct Point {
    x: f64,
    value: f64,
    grade: Grade,
    detail: String,
}

fn evaluate(fd: &Finding, p: &PairMaps, floors: &[bool]) -> (f64, Band, String) {
    let means = |v: &[(f64, f64)]| {
        (
            super::report::mean(v.iter().map(|x| x.0)),
            super::report::mean(v.iter().map(|x| x.1)),
        )
    };
    match fd.what {
        What::Cost => {
            let v = Stat::RelChange.of(&p.cost);
            let k = p.cost.iter().filter(|c| c.0 < c.1 - TIE_TOLERANCE).count();
            let (a, b) = means(&p.cost);
            (
                v,
                COST_BAND,
                format!("{k} improve; {} vs {}", f(a, 3), f(b, 3)),
            )
        }
        What::Length => {
            let (a, b) = means(&p.length);
            (
                Stat::Diff.of(&p.length),
                LENGTH_BAND,
                format!("{} vs {} m", f(a, 2), f(b, 2)),
            )
        }
        What::Identical => {
            let eff: Vec<usize> = (0..p.identical.len())
                .filter(|&i| !floors.get(i).copied().unwrap_or(false))
                .collect();
            let k = eff.iter().filter(|&&i| p.identical[i]).count();
            (
                k as f64,
                grade::count_band_for(eff.len() as f64, eff.len()),
                format!("of {}", eff.len()),
            )
        }
    }
}

/// Runs the study and returns the report's Markdown.
pub(super) fn run(args: &Args, opts: &RunOptions) -> Result<String> {
    let vehicle = VehicleParams::default();
    let budget = super::budget(args, 15.0);
    let chosen: Vec<&Sweep> = SWEEPS
        .iter()
        .filter(|s| {
            args.sweeps
                .as_ref()
                .is_none_or(|w| w.iter().any(|n| n == s.name))
        })
        .collect();
    if chosen.is_empty() {
        anyhow::bail!(
            "--sweeps: none of the named sweeps exists (known: {})",
            SWEEPS.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
        );
    }
    let mut cats = vec![SurfaceCatalogue::builtin()];
    let mut scen: Vec<ScenarioMap> = Vec::new();
    let mut nominal_of: BTreeMap<&str, usize> = BTreeMap::new();
    let mut items: Vec<Item> = Vec::new();
    // The x actually achieved (the strip cost the catalogue gives).
    let mut achieved: BTreeMap<(&str, usize), f64> = BTreeMap::new();
    // The catalogue of each point (index into `cats`).
    let mut cat_of: BTreeMap<(&str, usize), usize> = BTreeMap::new();
    // The first map of each point's variants.
    let mut bases: BTreeMap<(&str, usize), usize> = BTreeMap::new();
    for sw in &chosen {
        for (xi, &x) in sw.values.iter().enumerate() {
            let swept = match sw.knob {
                Knob::StripCost => Some(catalogue_with_strip_cost(x, &vehicle)?),
                Knob::GrassCost => Some(catalogue_with_grass_cost(x, &vehicle)?),
                _ => None,
            };
            let cat = match swept {
                Some((c, got)) => {
                    cats.push(c);
                    achieved.insert((sw.name, xi), got);
                    cats.len() - 1
                }
                None => {
                    achieved.insert((sw.name, xi), x);
                    0
                }
            };
            cat_of.insert((sw.name, xi), cat);
            let base = match maps_at(sw, x, args.variants)? {
                Some(m) => {
                    let b = scen.len();
                    scen.extend(m);
                    b
                }
                None => match nominal_of.get(sw.family.name()) {
                    Some(&b) => b,
                    None => {
                        let b = scen.len();
                        for v in 0..args.variants {
                            scen.push(maps::build(sw.family, v)?);
                        }
                        nominal_of.insert(sw.family.name(), b);
                        b
                    }
                },
            };
            bases.insert((sw.name, xi), base);
            let pol = policy(sw, x)?;
            for v in 0..args.variants as usize {
                let sm = &scen[base + v];
                for m in methods(sw.family) {
                    let keys = query::keys([
                        ("sweep", sw.name.to_string()),
                        ("x", format!("{x}")),
                        ("family", sw.family.name().to_string()),
                        ("variant", sm.variant.to_string()),
                        ("method", m.name().to_string()),
                    ]);
                    let id = format!("{}-{x}-v{}-{}", sw.name, sm.variant, m.name());
                    items.push(Item {
                        map: base + v,
                        cat,
                        spec: QuerySpec::on_map(
                            sm,
                            id,
                            keys,
                            m,
                            pol.clone(),
                            vehicle.clone(),
                            budget,
                        ),
                    });
                }
            }
        }
    }
    let ran = runner::run_all(
        opts,
        "sensitivity",
        &items,
        |it| it.spec.id.clone(),
        |it| {
            let sm = scen.get(it.map).context("internal: no map")?;
            let cat = cats.get(it.cat).context("internal: no catalogue")?;
            query::run_query(&sm.map, &sm.obstacles, &it.spec, cat)
        },
    )?;
    let rows: Vec<&query::PlanRow> = ran.records.iter().map(|r| &r.row).collect();
    runner::write_csv(&opts.out.join("results.csv"), &rows)?;

    let mut md =
        ran.heading("Sensitivity of the simulation findings (`vctp experiments sensitivity`)");
    let _ = writeln!(
        md,
        "; {} variants per point; budget {:.0} s per plan. One input at a time, the others at the values `sim` uses; coarse sweeps, so a flip is bracketed by the two neighbouring values, not located. Grades as in `sim` (bands declared in `grade.rs`). These are reported, not tuned to: no scene or `sim` input was changed after them.\n",
        args.variants,
        budget.as_secs_f64()
    );
    let _ = writeln!(md, "## Rule\n\n{}", grade::rule_text());
    let mut flips_t = Table::new(&[
        "finding",
        "input",
        "nominal",
        "flips (grade or sign change, or an effect appearing)",
    ]);
    let mut body = String::new();
    for fd in &FINDINGS {
        let sweeps: Vec<&&Sweep> = chosen.iter().filter(|s| s.family == fd.family).collect();
        if sweeps.is_empty() {
            continue;
        }
        let _ = writeln!(
            body,
            "## {} {} (paper {})\n",
            fd.id,
            fd.text,
            f(fd.paper, 2)
        );
        let mut curves = Vec::new();
        let mut band_lohi = (fd.paper, fd.paper);
        for sw in sweeps {
            let mut pts = Vec::new();
            for (xi, &x) in sw.values.iter().enumerate() {
                let get = |m: Method| -> Vec<&PlanRecord> {
                    select(
                        &ran.records,
                        &[
                            ("sweep", sw.name),
                            ("x", &format!("{x}")),
                            ("method", m.name()),
                        ],
                    )
                };
                let kind = if fd.family == Family::CrossSlope {
                    CostKind::Attitude
                } else {
                    CostKind::Surface
                };
                let p = pair_maps(&get(fd.a), &get(fd.b), kind);
                // Maps tied by construction: Baseline already at the map's cost floor.
                let base = bases.get(&(sw.name, xi)).copied().unwrap_or(0);
                let fam_maps: Vec<&ScenarioMap> = scen
                    .iter()
                    .skip(base)
                    .take(args.variants as usize)
                    .collect();
                let cat = cats.get(cat_of.get(&(sw.name, xi)).copied().unwrap_or(0));
                let ties = match cat {
                    Some(cat) => super::claims::bc_ties(
                        &get(Method::Baseline),
                        &fam_maps,
                        kind,
                        cat,
                        &vehicle,
                    ),
                    None => Vec::new(),
                };
                let floors: Vec<bool> = p
                    .variants
                    .iter()
                    .map(|v| ties.iter().any(|t| t.0 == *v && t.1))
                    .collect();
                let (value, band, detail) = evaluate(fd, &p, &floors);
                if let Band::Relative { frac, .. } = band {
                    let e = frac * fd.paper.abs();
                    band_lohi = (fd.paper - e, fd.paper + e);
                }
                let paper = if fd.what == What::Identical {
                    floors.iter().filter(|b| !**b).count() as f64
                } else {
                    fd.paper
                };
                pts.push(Point {
                    x: achieved.get(&(sw.name, xi)).copied().unwrap_or(x),
                    value,
                    grade: grade::grade(paper, value, band),
                    detail,
                });
            }
            let mut t = Table::new(&[sw.label, "value", "grade", "detail"]);
            for p in &pts {
                t.row(vec![
                    f(p.x, 3),
                    f(p.value, 2),
                    p.grade.word().to_string(),
                    p.detail.clone(),
                ]);
            }
            let _ = writeln!(body, "{}", t.render());
            flips_t.row(vec![
                fd.id.to_string(),
                sw.label.to_string(),
                f(sw.nominal, 3),
                flips(&pts),
            ]);
            curves.push(Curve {
                title: sw.label.to_string(),
                x_label: sw.label.to_string(),
                points: pts
                    .iter()
                    .map(|p| (p.x, p.value, p.grade as usize))
                    .collect(),
                nominal: sw.nominal,
            });
        }
        if !args.no_figures {
            let name = format!("fig-sensitivity-{}.png", fd.id);
            figures::sensitivity_figure(
                &opts.out.join(&name),
                &format!("{} {} — paper {}", fd.id, fd.text, f(fd.paper, 2)),
                fd.text,
                (fd.paper, band_lohi),
                &curves,
            )?;
            let _ = writeln!(body, "![{}]({name})\n", fd.id);
        }
    }
    let _ = writeln!(md, "## Flip points\n\n{}\n{body}", flips_t.render());
    Ok(md)
}

/// Below this magnitude a finding's value prints as 0.00: no effect.
const NO_EFFECT: f64 = 0.005;

/// The flips along a sweep: consecutive values whose grade or sign differ, or where
/// an effect appears or vanishes (a value of 0.00 next to a non-zero one).
fn flips(pts: &[Point]) -> String {
    let mut out = Vec::new();
    for w in pts.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let none = |v: f64| v.abs() < NO_EFFECT;
        let sign_change = a.value.signum() != b.value.signum() && !none(a.value) && !none(b.value);
        if a.grade != b.grade || sign_change || none(a.value) != none(b.value) {
            out.push(format!(
                "between {} and {}: {} ({}) → {} ({})",
                f(a.x, 3),
                f(b.x, 3),
                a.grade.word(),
                f(a.value, 2),
                b.grade.word(),
                f(b.value, 2)
            ));
        }
    }
    if out.is_empty() {
        match pts.first() {
            Some(p) => format!("none: {} over the whole sweep", p.grade.word()),
            None => "—".to_string(),
        }
    } else {
        out.join("; ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swept_catalogue_hits_the_requested_strip_cost() {
        let v = VehicleParams::default();
        for c in [0.012, 0.05, 0.12] {
            let (_, got) = catalogue_with_strip_cost(c, &v).unwrap();
            assert!((got - c).abs() < 1e-9, "{c} → {got}");
        }
        let (cat, got) = catalogue_with_strip_cost(0.0, &v).unwrap();
        assert_eq!(got, 0.0);
        // The other surfaces are untouched.
        let gravel = |c: &SurfaceCatalogue| vehicle_sinkage(c.get(sid::GRAVEL).unwrap(), &v).c;
        assert_eq!(gravel(&cat), gravel(&SurfaceCatalogue::builtin()));
    }

    #[test]
    fn swept_catalogue_hits_the_requested_grass_cost() {
        let v = VehicleParams::default();
        for c in [0.04, 0.083, 0.2, 0.3] {
            let (cat, got) = catalogue_with_grass_cost(c, &v).unwrap();
            assert!((got - c).abs() < 1e-9, "{c} → {got}");
            let g = cat.get(sid::GRASS).unwrap();
            let b = SurfaceCatalogue::builtin();
            let g0 = b.get(sid::GRASS).unwrap();
            // Both moduli scaled by the same factor; n kept.
            assert_eq!(g.n, g0.n);
            assert!((g.k_c / g0.k_c - g.k_phi / g0.k_phi).abs() < 1e-9);
        }
    }

    #[test]
    fn flips_bracket_grade_and_sign_changes() {
        let p = |x, value, grade| Point {
            x,
            value,
            grade,
            detail: String::new(),
        };
        let pts = [
            p(1.0, -40.0, Grade::Reproduced),
            p(2.0, -30.0, Grade::Reproduced),
            p(3.0, -5.0, Grade::DirectionOnly),
            p(4.0, 2.0, Grade::NotReproduced),
        ];
        let s = flips(&pts);
        assert!(s.contains("between 2.000 and 3.000: reproduced (-30.00) → direction only (-5.00)"));
        assert!(s.contains("between 3.000 and 4.000"));
        assert!(!s.contains("between 1.000"));
        assert_eq!(flips(&pts[..2]), "none: reproduced over the whole sweep");
        // An effect that appears (0.00 → +110 %) is a flip even within one grade.
        let pts = [
            p(0.25, 110.5, Grade::NotReproduced),
            p(0.5, 0.0, Grade::NotReproduced),
            p(1.0, 0.001, Grade::NotReproduced),
        ];
        assert_eq!(
            flips(&pts),
            "between 0.250 and 0.500: not reproduced (110.50) → not reproduced (0.00)"
        );
    }
}
