//! Motion primitive geometry: lattice endpoints, curvature bound, forward/reverse symmetry.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plannerd::{Direction, PrimitiveParams, PrimitiveSet, Shape};
use std::f64::consts::FRAC_PI_4;
use terrain::{Heading, VehicleParams};

fn set() -> PrimitiveSet {
    let v = VehicleParams::default();
    PrimitiveSet::new(PrimitiveParams {
        resolution_m: 0.2,
        turning_radius_m: v.turning_radius_m,
        straight_spacing_m: 0.10,
        arc_spacing_m: 0.05,
        half_length_m: 0.5 * v.body_length_m + v.d_safe_m,
        half_width_m: 0.5 * v.body_width_m + v.d_safe_m,
    })
    .unwrap()
}

fn ang(a: f64, b: f64) -> f64 {
    (a - b).sin().atan2((a - b).cos()).abs()
}

#[test]
fn every_primitive_ends_exactly_on_a_lattice_pose_with_its_heading() {
    let s = set();
    assert_eq!(s.iter().count(), 48);
    for p in s.iter() {
        let geo = s.geometry(p);
        let end = geo.pose_at(geo.length_m());
        assert!((end.x_m - 0.2 * f64::from(p.end_di)).abs() < 1e-9, "{p:?}");
        assert!((end.y_m - 0.2 * f64::from(p.end_dj)).abs() < 1e-9);
        let last = p.samples.last().unwrap();
        assert!((last.x_m - end.x_m).abs() < 1e-12 && (last.y_m - end.y_m).abs() < 1e-12);
        assert!(
            ang(last.psi_rad, p.end.psi_rad()) < 1e-9,
            "end body heading"
        );
        assert!(ang(p.samples[0].psi_rad, p.start.psi_rad()) < 1e-9);
        let expect = match p.shape {
            Shape::Straight => p.start,
            // Left = counter-clockwise path; the body (tangent or tangent + π) turns with it.
            Shape::Left => p.start.rotated(1),
            Shape::Right => p.start.rotated(-1),
        };
        assert_eq!(p.end, expect, "{:?} {:?} {:?}", p.start, p.dir, p.shape);
        assert!(p.tangent_in_m >= 0.0 && p.tangent_out_m >= 0.0);
        if p.shape == Shape::Straight {
            let (di, dj) = match p.dir {
                Direction::Forward => p.start.grid_step(),
                Direction::Reverse => p.start.opposite().grid_step(),
            };
            assert_eq!((p.end_di, p.end_dj), (di, dj));
        } else {
            assert!((p.arc_m - 3.0 * FRAC_PI_4).abs() < 1e-12);
            // Added tangents are short: at most the 5 × 5 neighbourhood's reach.
            assert!(p.tangent_in_m + p.tangent_out_m < 2.0 * 0.2 * 2.0 * 2f64.sqrt());
        }
    }
}

#[test]
fn turn_tangents_are_the_shortest_in_the_5x5_neighbourhood() {
    // Heading 0, left: the bare arc ends at (2.121, 0.879) m; (12, 5) cells needs
    // a = 0.157 m, b = 0.172 m, the smallest sum (hand computation).
    let s = set();
    let p = &s.from_heading(Heading::new(0))[1];
    assert_eq!((p.dir, p.shape), (Direction::Forward, Shape::Left));
    assert_eq!((p.end_di, p.end_dj), (12, 5));
    let r = 3.0;
    let (ex, ey) = (r * FRAC_PI_4.sin(), r * (1.0 - FRAC_PI_4.cos()));
    let b = (1.0 - ey) * 2f64.sqrt();
    let a = 2.4 - ex - b / 2f64.sqrt();
    assert!((p.tangent_in_m - a).abs() < 1e-9 && (p.tangent_out_m - b).abs() < 1e-9);
}

#[test]
fn curvature_never_exceeds_the_turning_radius_bound() {
    let s = set();
    for p in s.iter() {
        let geo = s.geometry(p);
        let n = 2000;
        let mut prev: Option<(f64, f64, f64)> = None;
        for k in 0..=n {
            let q = geo.pose_at(geo.length_m() * f64::from(k) / f64::from(n));
            assert!(q.kappa.abs() <= 1.0 / 3.0 + 1e-12);
            if let Some((x, y, t)) = prev {
                let ds = (q.x_m - x).hypot(q.y_m - y);
                if ds > 1e-9 {
                    // Numerical curvature: heading change per distance.
                    assert!(ang(q.tangent_rad, t) / ds <= 1.0 / 3.0 + 1e-6);
                    // Positions move along the tangent (continuity).
                    assert!(ds <= geo.length_m() / f64::from(n) + 1e-9);
                }
            }
            prev = Some((q.x_m, q.y_m, q.tangent_rad));
        }
        for q in &p.samples {
            assert!(q.kappa.abs() <= 1.0 / 3.0 + 1e-12);
        }
        let spacing = 0.10;
        for w in p.samples.windows(2) {
            assert!(w[1].s_m - w[0].s_m <= spacing + 1e-9);
            if w[1].kappa != 0.0 {
                assert!(w[1].s_m - w[0].s_m <= 0.05 + 1e-9, "arc spacing");
            }
        }
    }
}

#[test]
fn forward_and_reverse_trace_the_same_geometry() {
    let s = set();
    for r in s.iter().filter(|p| p.dir == Direction::Reverse) {
        // Driving r backwards in time from its end is a forward primitive from the
        // end pose that comes back to r's start.
        let f = s
            .from_heading(r.end)
            .iter()
            .find(|f| f.dir == Direction::Forward && (f.end_di, f.end_dj) == (-r.end_di, -r.end_dj))
            .unwrap_or_else(|| {
                panic!("no forward twin of {:?} {:?} {:?}", r.start, r.shape, r.end)
            });
        assert_eq!(f.end, r.start);
        assert!((f.length_m - r.length_m).abs() < 1e-12);
        let (ox, oy) = (r.samples.last().unwrap().x_m, r.samples.last().unwrap().y_m);
        assert_eq!(f.samples.len(), r.samples.len());
        for (a, b) in f.samples.iter().zip(r.samples.iter().rev()) {
            assert!((a.x_m + ox - b.x_m).abs() < 1e-9 && (a.y_m + oy - b.y_m).abs() < 1e-9);
            assert!(ang(a.psi_rad, b.psi_rad) < 1e-9, "same body heading");
        }
    }
}

#[test]
fn the_set_holds_its_cells_without_spare_capacity() {
    let s = set();
    // The swept cells are collected with many duplicates, then deduplicated: the
    // set must not keep the duplicates' capacity (it did: 8.6 MB at 0.2 m cells).
    for p in s.iter() {
        assert_eq!(p.swept.capacity(), p.swept.len());
        assert_eq!(p.samples.capacity(), p.samples.len());
    }
    let bytes = s.heap_bytes();
    assert!(bytes < 1 << 20, "{bytes} B of primitives");
    eprintln!("primitive set: {bytes} B");
}

#[test]
fn the_cells_box_is_the_tight_bound_of_swept_sample_and_centre_cells() {
    let s = set();
    for p in s.iter() {
        let cells: Vec<(i32, i32)> = p
            .swept
            .iter()
            .copied()
            .chain(p.samples.iter().map(|q| (q.di, q.dj)))
            .chain(std::iter::once(p.swept_centre))
            .collect();
        let lo_i = cells.iter().map(|c| c.0).min().unwrap();
        let lo_j = cells.iter().map(|c| c.1).min().unwrap();
        let hi_i = cells.iter().map(|c| c.0).max().unwrap();
        let hi_j = cells.iter().map(|c| c.1).max().unwrap();
        assert_eq!(
            p.cells_box,
            (lo_i, lo_j, hi_i, hi_j),
            "{:?} {:?}",
            p.start,
            p.shape
        );
    }
}

#[test]
fn the_swept_rows_hold_exactly_the_swept_cells() {
    let s = set();
    for p in s.iter() {
        let mut from_rows: Vec<(i32, i32)> = p
            .swept_rows
            .iter()
            .flat_map(|&(dj, di0, di1)| (di0..=di1).map(move |di| (di, dj)))
            .collect();
        from_rows.sort_unstable();
        let before = from_rows.len();
        from_rows.dedup();
        assert_eq!(before, from_rows.len(), "runs overlap");
        assert_eq!(from_rows, p.swept, "{:?} {:?}", p.start, p.shape);
        // Runs are maximal: two runs of a row never touch.
        for w in p.swept_rows.windows(2) {
            assert!(w[0].0 != w[1].0 || w[0].2 + 1 < w[1].1, "{:?}", w);
        }
    }
}
