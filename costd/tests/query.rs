//! Hand-computed checks of the query kernel (docs/design.md §4).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{cell, centre, map_from, RES};
use costd::{Compiler, Method, QueryField};
use ipc_types::{cell_flags, reasons, HeadingCost};
use terrain::catalogue::sinkage_cost;
use terrain::{Heading, Policy, Sample, SurfaceCatalogue, TerrainMap, VehicleParams};

const W: u32 = 40;
const H: u32 = 30;
const CI: u32 = 20;
const CJ: u32 = 15;

fn compile(map: &TerrainMap, method: Method, policy: &str) -> QueryField {
    Compiler::new(
        &VehicleParams::default(),
        &Policy::builtin(policy).unwrap(),
        method,
        &SurfaceCatalogue::builtin(),
        RES,
    )
    .unwrap()
    .full(map)
    .unwrap()
}

fn at(field: &QueryField, i: u32, j: u32, h: u8) -> HeadingCost {
    *field.get(field.geometry().index(i, j), Heading::new(h))
}

fn sand_cost() -> f32 {
    let v = VehicleParams::default();
    let c = SurfaceCatalogue::builtin();
    sinkage_cost(
        c.get(5).unwrap(),
        v.wheel_loads_kn()[0],
        v.wheel_radius_m,
        v.wheel_width_m,
    ) as f32
}

/// An independent f64 reference of the plane fit at (i, j, h) through
/// `TerrainMap::sample_support` at the rotated sample points: (α, β, ρ, δ).
fn reference_fit(map: &TerrainMap, i: u32, j: u32, h: u8) -> (f64, f64, f64, f64) {
    let v = VehicleParams::default();
    let hb = v.wheel_width_m / 2.0;
    let mut pts = Vec::new();
    for c in &v.contacts {
        for (ox, oy) in [(0.0, 0.0), (hb, 0.0), (-hb, 0.0), (0.0, hb), (0.0, -hb)] {
            pts.push((c.x_m + ox, c.y_m + oy, 1.0, true));
        }
    }
    for x in [-1.2, 0.0, 1.2] {
        for y in [-0.7, 0.0, 0.7] {
            pts.push((x, y, 0.25, false));
        }
    }
    let psi = Heading::new(h).psi_rad();
    let (s, c) = psi.sin_cos();
    let (cx, cy) = centre(i, j);
    let z: Vec<f64> = pts
        .iter()
        .map(|&(px, py, _, _)| {
            match map.sample_support(cx + c * px - s * py, cy + s * px + c * py) {
                Sample::Observed(z) => f64::from(z),
                other => panic!("sample {other:?}"),
            }
        })
        .collect();
    let mut n = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for (k, &(px, py, w, _)) in pts.iter().enumerate() {
        let u = [px, py, 1.0];
        for a in 0..3 {
            for b in 0..3 {
                n[a][b] += w * u[a] * u[b];
            }
            r[a] += w * u[a] * z[k];
        }
    }
    let m = nalgebra::Matrix3::from_fn(|a, b| n[a][b]);
    let q = m.lu().solve(&nalgebra::Vector3::from(r)).unwrap();
    let plane = |px: f64, py: f64| q[0] * px + q[1] * py + q[2];
    let mut rho = 0.0f64;
    let mut delta = f64::NEG_INFINITY;
    for (k, &(px, py, _, contact)) in pts.iter().enumerate() {
        let d = z[k] - plane(px, py);
        if contact {
            rho = rho.max(d.abs());
        } else {
            delta = delta.max(d);
        }
    }
    let alpha = q[0].atan();
    let beta = (q[1] / (1.0 + q[0] * q[0]).sqrt()).atan();
    (alpha, beta, rho, delta)
}

#[test]
fn flat_field_costs_only_surface() {
    let map = map_from(W, H, |_, _| cell(1.0, 5, 0.8));
    let f = compile(&map, Method::Vctp, "A");
    let (t, u) = (0.8 * sand_cost(), 0.2f32);
    for h in 0..8 {
        let q = at(&f, CI, CJ, h);
        assert_eq!(q.reasons, 0, "h{h}");
        assert_eq!(q.unknown, 0);
        assert_eq!((q.pitch_rad, q.roll_rad), (0.0, 0.0), "h{h}");
        assert_eq!((q.f, q.rho_m, q.delta_m), (0.0, 0.0, 0.0));
        assert!((q.t - t).abs() < 1e-6 && (q.u - u).abs() < 1e-6, "{q:?}");
        assert!((q.k - (1.0 + 4.0 * t + 0.5 * u)).abs() < 1e-5, "{q:?}");
    }
}

#[test]
fn dry_sand_under_all_wheels() {
    let map = map_from(W, H, |_, _| cell(0.0, 5, 1.0));
    let f = compile(&map, Method::Vctp, "A");
    for h in 0..8 {
        let q = at(&f, CI, CJ, h);
        assert!((q.t - 0.17).abs() < 0.005, "T = {}", q.t);
        assert_eq!(q.u, 0.0);
        assert!((q.k - (1.0 + 4.0 * q.t)).abs() < 1e-6);
    }
}

#[test]
fn plane_of_known_slope_gives_exact_pitch_and_roll() {
    let slope_deg = 10.0f64;
    let s = slope_deg.to_radians().tan() as f32;
    let map = map_from(W, H, |i, _| cell(s * (i as f32 + 0.5) * RES, 1, 1.0));
    let f = compile(&map, Method::Vctp, "A");
    let a = (slope_deg as f32).to_radians();
    let tol = 2e-5;
    let q0 = at(&f, CI, CJ, 0);
    assert!(
        (q0.pitch_rad - a).abs() < tol && q0.roll_rad.abs() < tol,
        "{q0:?}"
    );
    let q2 = at(&f, CI, CJ, 2);
    assert!(
        q2.pitch_rad.abs() < tol && (q2.roll_rad + a).abs() < tol,
        "{q2:?}"
    );
    let q4 = at(&f, CI, CJ, 4);
    assert!(
        (q4.pitch_rad + a).abs() < tol && q4.roll_rad.abs() < tol,
        "{q4:?}"
    );
    let q6 = at(&f, CI, CJ, 6);
    assert!(
        q6.pitch_rad.abs() < tol && (q6.roll_rad - a).abs() < tol,
        "{q6:?}"
    );
    // Diagonal: a = s·cos45°, b = −s·sin45°.
    let q1 = at(&f, CI, CJ, 1);
    let (a1, b1) = (
        f64::from(s) * std::f64::consts::FRAC_1_SQRT_2,
        -f64::from(s) * std::f64::consts::FRAC_1_SQRT_2,
    );
    assert!((f64::from(q1.pitch_rad) - a1.atan()).abs() < 1e-5);
    assert!((f64::from(q1.roll_rad) - (b1 / (1.0 + a1 * a1).sqrt()).atan()).abs() < 1e-5);
    // F = (max(|α|/20°, |β|/15°))²: heading 0 uses pitch, heading 2 roll.
    assert!((q0.f - (10.0f32 / 20.0).powi(2)).abs() < 1e-4);
    assert!((q2.f - (10.0f32 / 15.0).powi(2)).abs() < 1e-4);
    assert!(
        (q2.k - (1.0 + 4.0 * q2.f)).abs() < 1e-6,
        "pavement: T = U = 0"
    );
    assert_eq!(q0.reasons | q2.reasons, 0);
}

#[test]
fn steep_cross_slope_excludes_for_roll_only() {
    let s = 17.0f32.to_radians().tan();
    let map = map_from(W, H, |i, _| cell(s * i as f32 * RES, 1, 1.0));
    let f = compile(&map, Method::Vctp, "A");
    assert_eq!(at(&f, CI, CJ, 0).reasons, 0, "17° pitch < 20°");
    let q2 = at(&f, CI, CJ, 2);
    assert_eq!(q2.reasons, reasons::ROLL);
    assert!(q2.k.is_infinite() && q2.f == 1.0, "F still filled: {q2:?}");
    // Policy F (5° pitch) excludes heading 0 for pitch.
    let f = compile(&map, Method::Vctp, "F");
    assert_eq!(at(&f, CI, CJ, 0).reasons, reasons::PITCH);
}

#[test]
fn step_under_one_wheel_raises_rho() {
    // Heading 0: contact 0 at (+0.96, +0.60) lies over cell (CI+5, CJ+3).
    let map = map_from(W, H, |i, j| {
        let under = (CI + 4..=CI + 6).contains(&i) && (CJ + 2..=CJ + 4).contains(&j);
        cell(if under { 0.25 } else { 0.0 }, 1, 1.0)
    });
    let f = compile(&map, Method::Vctp, "A");
    let q = at(&f, CI, CJ, 0);
    let (_, _, rho, _) = reference_fit(&map, CI, CJ, 0);
    assert!(rho > 0.05, "reference ρ = {rho}");
    assert!((f64::from(q.rho_m) - rho).abs() < 1e-4, "{q:?} vs {rho}");
    let flat = compile(&map_from(W, H, |_, _| cell(0.0, 1, 1.0)), Method::Vctp, "A");
    assert_eq!(at(&flat, CI, CJ, 0).rho_m, 0.0);
    // A bigger step exceeds ρ_max = 0.20 m (and is below the 0.30 m stamping step).
    let map = map_from(W, H, |i, j| {
        let under = (CI + 3..=CI + 7).contains(&i) && (CJ + 1..=CJ + 5).contains(&j);
        cell(if under { 0.29 } else { 0.0 }, 1, 1.0)
    });
    assert!(map.obstruction().iter().all(|&o| !o));
    let (_, _, rho, _) = reference_fit(&map, CI, CJ, 0);
    let q = at(&compile(&map, Method::Vctp, "A"), CI, CJ, 0);
    assert!((f64::from(q.rho_m) - rho).abs() < 1e-4);
    assert_eq!(q.reasons & reasons::RESIDUAL != 0, rho > 0.2, "ρ = {rho}");
}

#[test]
fn ridge_under_body_raises_delta() {
    // Triangular ridge along y at the test cell's column, 0.45 m high, 0.6 m half-width:
    // neighbour steps stay below the 0.30 m obstruction threshold.
    let x0 = centre(CI, CJ).0 as f32;
    let map = map_from(W, H, |i, _| {
        let x = (i as f32 + 0.5) * RES;
        cell(0.45 * (1.0 - (x - x0).abs() / 0.6).max(0.0), 1, 1.0)
    });
    assert!(map.obstruction().iter().all(|&o| !o));
    let q = at(&compile(&map, Method::Vctp, "A"), CI, CJ, 0);
    let (alpha, _, _, delta) = reference_fit(&map, CI, CJ, 0);
    assert!(delta > 0.3, "reference δ = {delta}");
    assert!(
        (f64::from(q.delta_m) - delta).abs() < 1e-4,
        "{q:?} vs {delta}"
    );
    assert!((f64::from(q.pitch_rad) - alpha).abs() < 1e-5);
    assert_ne!(q.reasons & reasons::DEPARTURE, 0);
}

#[test]
fn obstruction_excludes_exactly_the_covering_headings() {
    let v = VehicleParams::default();
    let (ex, ey) = (
        v.body_length_m / 2.0 + v.d_safe_m,
        v.body_width_m / 2.0 + v.d_safe_m,
    );
    for (di, dj) in [(10i32, 0i32), (11, 0), (0, 9), (7, 7), (-9, 4)] {
        let (oi, oj) = ((CI as i32 + di) as u32, (CJ as i32 + dj) as u32);
        let map = map_from(W, H, |i, j| {
            let mut c = cell(0.0, 1, 1.0);
            if (i, j) == (oi, oj) {
                c.flags |= cell_flags::OBSTRUCTION;
            }
            c
        });
        let f = compile(&map, Method::Vctp, "A");
        for h in 0..8u8 {
            let (s, c) = Heading::new(h).psi_rad().sin_cos();
            let (dx, dy) = (f64::from(di) * 0.2, f64::from(dj) * 0.2);
            let (px, py) = (c * dx + s * dy, -s * dx + c * dy);
            let covered = px.abs() <= ex + 1e-9 && py.abs() <= ey + 1e-9;
            let q = at(&f, CI, CJ, h);
            assert_eq!(
                q.reasons & reasons::CLEARANCE != 0,
                covered,
                "offset ({di},{dj}) h{h}: {q:?}"
            );
        }
    }
    // Hand-checked case: 2.0 m east is inside at headings 0, 1, 3, 4, 5, 7 only.
    let map = map_from(W, H, |i, j| {
        let mut c = cell(0.0, 1, 1.0);
        if (i, j) == (CI + 10, CJ) {
            c.flags |= cell_flags::OBSTRUCTION;
        }
        c
    });
    let f = compile(&map, Method::Vctp, "A");
    let blocked: Vec<u8> = (0..8u8)
        .filter(|&h| at(&f, CI, CJ, h).reasons & reasons::CLEARANCE != 0)
        .collect();
    assert_eq!(blocked, [0, 1, 3, 4, 5, 7]);
}

#[test]
fn unknown_support_is_a_flag_not_an_exclusion() {
    // Unobserve the cells around contact 0 at heading 0.
    let map = map_from(W, H, |i, j| {
        if (CI + 3..=CI + 7).contains(&i) && (CJ + 1..=CJ + 5).contains(&j) {
            ipc_types::MapCell::UNOBSERVED
        } else {
            cell(0.3, 5, 1.0)
        }
    });
    let f = compile(&map, Method::Vctp, "A");
    let q = at(&f, CI, CJ, 0);
    assert_eq!(q.unknown, 1);
    assert_eq!(q.reasons, 0);
    assert_eq!((q.f, q.t, q.u), (0.0, 0.0, 1.0));
    assert_eq!(q.k, 1.0 + 0.5, "K = 1 + w_u");
    // The opposite heading puts contact 3 there instead: also unknown.
    assert_eq!(at(&f, CI, CJ, 4).unknown, 1);
    // Far from the hole support is fitted.
    assert_eq!(at(&f, 8, 5, 0).unknown, 0);
}

#[test]
fn outside_the_map_near_edges() {
    let map = map_from(W, H, |_, _| cell(0.0, 1, 1.0));
    let f = compile(&map, Method::Vctp, "A");
    // Heading 0 reaches 6 cells back (corners −6, −5) and 7 forward (6, 7);
    // sideways 4 down (−4, −3) and 4 up (3, 4).
    assert_eq!(at(&f, 6, CJ, 0).reasons, 0);
    assert_eq!(at(&f, 5, CJ, 0).reasons, reasons::OUTSIDE);
    assert_eq!(at(&f, W - 8, CJ, 0).reasons, 0);
    assert_eq!(at(&f, W - 7, CJ, 0).reasons, reasons::OUTSIDE);
    assert_eq!(at(&f, CI, 4, 0).reasons, 0);
    assert_eq!(at(&f, CI, 3, 0).reasons, reasons::OUTSIDE);
    assert_eq!(at(&f, CI, H - 5, 0).reasons, 0);
    assert_eq!(at(&f, CI, H - 4, 0).reasons, reasons::OUTSIDE);
    let q = at(&f, 0, 0, 3);
    assert!(q.k.is_infinite() && q.reasons & reasons::OUTSIDE != 0);
}

#[test]
fn methods_differ_only_in_finite_costs() {
    let s = 8.0f32.to_radians().tan();
    // Sand at the cell centre only, pavement elsewhere; a plane rising to +x.
    let map = map_from(W, H, |i, j| {
        let sid = if (i, j) == (CI, CJ) { 5 } else { 1 };
        cell(s * i as f32 * RES, sid, 1.0)
    });
    let all: Vec<(Method, QueryField)> = Method::ALL
        .into_iter()
        .map(|m| (m, compile(&map, m, "A")))
        .collect();
    let get = |m: Method, h: u8| at(&all.iter().find(|x| x.0 == m).unwrap().1, CI, CJ, h);
    let sand = sand_cost();
    for h in 0..8u8 {
        let v = get(Method::Vctp, h);
        for (m, _) in &all {
            let q = get(*m, h);
            assert_eq!((q.reasons, q.unknown), (v.reasons, v.unknown), "{m}");
            assert_eq!((q.pitch_rad, q.roll_rad), (v.pitch_rad, v.roll_rad), "{m}");
        }
        assert_eq!(get(Method::Baseline, h).k, 1.0);
        assert_eq!(get(Method::NoSurface, h).k, 1.0 + 4.0 * v.f);
        assert_eq!(v.t, 0.0, "contacts on pavement");
        let cs = get(Method::CenterSurface, h);
        assert!(
            (cs.t - sand).abs() < 1e-6 && cs.f == v.f,
            "centre reads sand"
        );
    }
    // Slope magnitude: heading-independent, θ = 8°, F = (8/15)².
    let f_slope = (8.0f32 / 15.0).powi(2);
    for h in 0..8u8 {
        let q = get(Method::SlopeMagnitude, h);
        assert!((q.f - f_slope).abs() < 1e-4, "{q:?}");
        assert_eq!(q.f, get(Method::SlopeMagnitude, 0).f);
        assert_eq!(get(Method::CenterCell, h).f, q.f);
    }
    // Heading average: the mean of the eight directional F.
    let mean = (0..8u8).map(|h| get(Method::Vctp, h).f).sum::<f32>() / 8.0;
    assert!((get(Method::HeadingAverage, 3).f - mean).abs() < 1e-6);
    // Body cost: on a clean plane the interference term is ~0; heading 2 has roll 8°
    // (lateral term 8/15), heading 0 has front/rear variation 1.92·tan8°/(2.4·tan20°).
    let q2 = get(Method::BodyContacts, 2);
    let v2 = get(Method::Vctp, 2);
    let lat = 8.0f32 / 15.0;
    assert!((q2.k - v2.k - lat / 3.0).abs() < 1e-3, "{} {}", q2.k, v2.k);
    let q0 = get(Method::BodyContacts, 0);
    let v0 = get(Method::Vctp, 0);
    let var = 1.92 * s / (2.4 * 20.0f32.to_radians().tan());
    assert!((q0.k - v0.k - var / 3.0).abs() < 1e-3, "{} {}", q0.k, v0.k);
    let bc = get(Method::BodyCenter, 0);
    assert!((bc.k - q0.k - 4.0 * sand).abs() < 1e-4);
}

#[test]
fn bad_configuration_is_an_error() {
    let v = VehicleParams::default();
    let p = Policy::default();
    let c = SurfaceCatalogue::builtin();
    assert!(Compiler::new(&v, &p, Method::Vctp, &c, 0.0).is_err());
    let map = map_from(W, H, |_, _| cell(0.0, 1, 1.0));
    let comp = Compiler::new(&v, &p, Method::Vctp, &c, 0.25).unwrap();
    assert!(comp.full(&map).is_err(), "resolution mismatch");
}

#[test]
fn missing_or_uncatalogued_labels_count_as_unknown_evidence() {
    for sid in [0u8, 9] {
        // ID 0: surface not observed; ID 9: observed but not in the catalogue.
        let map = map_from(W, H, |_, _| {
            let mut c = cell(0.0, sid, 1.0);
            if sid != 0 {
                c.flags |= cell_flags::SURFACE_OBSERVED;
            }
            c
        });
        let q = at(&compile(&map, Method::Vctp, "A"), CI, CJ, 0);
        assert_eq!((q.t, q.u, q.unknown), (0.0, 1.0, 0), "ID {sid}");
        assert_eq!(q.k, 1.0 + 0.5, "K = 1 + w_u·1");
    }
    // Confidence 0.5 on snow under every wheel: T = 0.5·c_snow, U = 0.5.
    let map = map_from(W, H, |_, _| cell(0.0, 7, 0.5));
    let q = at(&compile(&map, Method::Vctp, "A"), CI, CJ, 5);
    assert!((q.t - 0.5 * 0.90).abs() < 0.006 && q.u == 0.5, "{q:?}");
}

/// docs/ipc.md §4.4 "Values of a pair", over every pair of a map with rough
/// ground, holes, an obstruction, steep parts and the map edge, for every method:
/// no NaN anywhere, K = +inf exactly when reasons != 0 (finite K >= 1 otherwise),
/// and an unknown pair has F = T = 0, U = 1 (surface methods) or 0, zero
/// attitude/residual/departure and none of reason bits 0-3.
#[test]
fn pair_values_follow_the_contract() {
    let map = map_from(W, H, |i, j| {
        let hole = (8..=11).contains(&i) && (10..=14).contains(&j);
        let hole2 = (i + 2 * j) % 17 == 0;
        if hole || hole2 {
            return ipc_types::MapCell::UNOBSERVED;
        }
        // Rough, with a steep band (pitch/roll exclusions) and a step (residual).
        let mut z = 0.02 * ((i * 7 + j * 13) % 5) as f32;
        if i > 28 {
            z += 0.3 * (i - 28) as f32;
        }
        if j > 22 && i < 10 {
            z += 0.5;
        }
        let sid = ((i + j) % 9) as u8; // 0 and 8 included: unlabelled and catalogued
        let mut c = cell(z, sid, 0.25 + 0.05 * ((i * j) % 10) as f32);
        if (i, j) == (20, 5) {
            c.flags |= cell_flags::OBSTRUCTION;
        }
        c
    });
    let mut seen = (0u32, 0u32, 0u32, 0u32); // admissible, inadmissible, unknown, unknown + reasons
    for method in Method::ALL {
        let f = compile(&map, method, "A");
        for j in 0..H {
            for i in 0..W {
                for h in 0..8u8 {
                    let q = at(&f, i, j, h);
                    let vals = [q.f, q.t, q.u, q.pitch_rad, q.roll_rad, q.rho_m, q.delta_m];
                    assert!(
                        vals.iter().all(|v| v.is_finite()),
                        "{method} ({i},{j},{h}) {q:?}"
                    );
                    assert!(!q.k.is_nan(), "{method} ({i},{j},{h}) {q:?}");
                    assert_eq!(
                        q.k.is_infinite(),
                        q.reasons != 0,
                        "{method} ({i},{j},{h}) {q:?}"
                    );
                    if q.reasons == 0 {
                        assert!(q.k >= 1.0, "{method} ({i},{j},{h}) {q:?}");
                        seen.0 += 1;
                    } else {
                        seen.1 += 1;
                    }
                    if q.unknown == 1 {
                        let u = if method.surface() == costd::SurfaceQuery::None {
                            0.0
                        } else {
                            1.0
                        };
                        assert_eq!((q.f, q.t, q.u), (0.0, 0.0, u), "{method} ({i},{j},{h})");
                        assert_eq!(
                            (q.pitch_rad, q.roll_rad, q.rho_m, q.delta_m),
                            (0.0, 0.0, 0.0, 0.0),
                            "{method} ({i},{j},{h})"
                        );
                        assert_eq!(q.reasons & 0x0f, 0, "{method} ({i},{j},{h})");
                        seen.2 += 1;
                        if q.reasons != 0 {
                            seen.3 += 1;
                        }
                    }
                }
            }
        }
    }
    // The map exercises every case.
    assert!(
        seen.0 > 0 && seen.1 > 0 && seen.2 > 0 && seen.3 > 0,
        "{seen:?}"
    );
}
