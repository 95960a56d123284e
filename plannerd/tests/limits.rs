//! The planner's documented resource bounds (docs/design.md §11.1), tested at each
//! bound: the smallest resolution for the Table II vehicle, the largest turning
//! radius and the largest body at the default 0.2 m resolution. Just inside a
//! bound the primitive set is built; just outside it is refused before anything
//! is allocated, with a message naming the inputs and the limit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plannerd::PlanError;
use plannerd::{primitive_work, MAX_SWEPT_ENTRIES, MAX_SWEPT_VISITS};
use plannerd::{Planner, PlannerParams};
use terrain::{Policy, VehicleParams};

fn fits(v: &VehicleParams, res: f64) -> bool {
    let w = primitive_work(v, &PlannerParams::default(), res);
    w.entries <= MAX_SWEPT_ENTRIES && w.visits <= MAX_SWEPT_VISITS
}

/// The boundary value of a monotone predicate on [lo, hi] (fits at `lo`).
fn bisect(mut lo: f64, mut hi: f64, ok: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn build(v: &VehicleParams, res: f64) -> Result<Planner, PlanError> {
    Planner::new(v.clone(), Policy::default(), PlannerParams::default(), res)
}

#[test]
fn smallest_resolution_for_the_table_iii_vehicle() {
    let v = VehicleParams::default();
    // Coarser resolutions fit: find the smallest that does.
    let finest = 1.0 / bisect(1.0 / 0.2, 1.0 / 0.005, |inv| fits(&v, 1.0 / inv));
    eprintln!("Table II: smallest resolution {finest:.4} m");
    assert!((0.03..0.05).contains(&finest), "{finest}");
    let at = build(&v, finest * 1.001);
    assert!(at.is_ok(), "{:?}", at.err());
    let e = build(&v, finest * 0.9).unwrap_err();
    assert!(matches!(e, PlanError::TooLarge(_)), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("resolution") && text.contains("limits"),
        "{text}"
    );
    // The case: 0.01 m.
    assert!(matches!(build(&v, 0.01), Err(PlanError::TooLarge(_))));
}

#[test]
fn largest_turning_radius_at_the_default_resolution() {
    let mut v = VehicleParams {
        turning_radius_m: terrain::vehicle::MAX_TURNING_RADIUS_M,
        ..VehicleParams::default()
    };
    assert!(fits(&v, 0.2));
    assert!(build(&v, 0.2).is_ok());
    v.turning_radius_m = 1000.0;
    let e = build(&v, 0.2).unwrap_err().to_string();
    assert!(e.contains("turning_radius_m"), "{e}");
}

#[test]
fn largest_body_at_the_default_resolution() {
    let base = VehicleParams::default();
    let with = |extra_m: f64| {
        let mut v = base.clone();
        v.body_length_m += extra_m;
        v.body_width_m += extra_m;
        v
    };
    let extra = bisect(0.0, 20.0, |x| fits(&with(x), 0.2));
    let v = with(extra * 0.999);
    eprintln!(
        "largest body at 0.2 m (d_safe 1 m): {:.2} × {:.2} m",
        v.body_length_m, v.body_width_m
    );
    assert!(build(&v, 0.2).is_ok());
    let e = build(&with(extra * 1.05), 0.2).unwrap_err();
    assert!(matches!(e, PlanError::TooLarge(_)), "{e}");
    // The case: a 49 × 49 m body with d_safe 49 m (outside the config ranges).
    let mut huge = base;
    huge.body_length_m = 49.0;
    huge.body_width_m = 49.0;
    huge.d_safe_m = 49.0;
    assert!(build(&huge, 0.2).is_err());
}
