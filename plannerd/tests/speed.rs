//! Speed profile (Eq. 5): curvature caps, acceleration bounds, required stops.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plannerd::{speed_profile, SpeedLimits};
use proptest::prelude::*;

fn lim() -> SpeedLimits {
    SpeedLimits {
        v_nom_mps: 2.0,
        a_plus_mps2: 1.6,
        a_minus_mps2: 1.6,
        a_safe_mps2: 1.0,
    }
}

fn check(len: &[f64], kap: &[f64], stop: &[bool], v: &[f64]) {
    let l = lim();
    assert_eq!(v.len(), len.len() + 1);
    assert_eq!(v[0], 0.0);
    assert_eq!(*v.last().unwrap(), 0.0);
    for (k, s) in stop.iter().enumerate() {
        if *s {
            assert_eq!(v[k], 0.0, "stop at {k}");
        }
    }
    for i in 0..len.len() {
        let cap = if kap[i] == 0.0 {
            2.0
        } else {
            2f64.min((1.0 / kap[i].abs()).sqrt())
        };
        assert!(
            v[i] <= cap + 1e-12 && v[i + 1] <= cap + 1e-12,
            "cap on interval {i}"
        );
        let dv2 = v[i + 1] * v[i + 1] - v[i] * v[i];
        assert!(dv2 <= 2.0 * l.a_plus_mps2 * len[i] + 1e-9, "a+ on {i}");
        assert!(-dv2 <= 2.0 * l.a_minus_mps2 * len[i] + 1e-9, "a- on {i}");
        assert!(v[i] >= 0.0);
    }
}

#[test]
fn straight_then_arc_then_gear_change() {
    // 5 m straight (50 × 10 cm), 2.36 m arc of R = 3 m, stop, 3 m straight.
    let mut len = vec![0.1; 50];
    let mut kap = vec![0.0; 50];
    len.extend(vec![0.05; 47]);
    kap.extend(vec![1.0 / 3.0; 47]);
    let n_gear = len.len();
    len.push(0.0); // duplicated joint at the gear change
    kap.push(0.0);
    len.extend(vec![0.1; 30]);
    kap.extend(vec![0.0; 30]);
    let mut stop = vec![false; len.len() + 1];
    stop[n_gear] = true;
    stop[n_gear + 1] = true;
    let v = speed_profile(&len, &kap, &stop, &lim());
    check(&len, &kap, &stop, &v);
    // The straight reaches v_nom (5 m ≫ v²/(2a) = 1.25 m); the arc peak equals √3 ≈ 1.73.
    let straight_peak = v[..50].iter().cloned().fold(0.0, f64::max);
    assert!((straight_peak - 2.0).abs() < 1e-12);
    let arc_peak = v[51..97].iter().cloned().fold(0.0, f64::max);
    assert!((arc_peak - 3f64.sqrt()).abs() < 1e-9, "arc peak {arc_peak}");
}

proptest! {
    #[test]
    fn random_profiles_respect_every_bound(
        segs in proptest::collection::vec((0.0f64..0.3, prop_oneof![Just(0.0), -0.5f64..0.5]), 1..200),
        stops in proptest::collection::vec(proptest::bool::weighted(0.1), 201),
    ) {
        let len: Vec<f64> = segs.iter().map(|s| s.0).collect();
        let kap: Vec<f64> = segs.iter().map(|s| s.1).collect();
        let stop: Vec<bool> = stops[..=len.len()].to_vec();
        let v = speed_profile(&len, &kap, &stop, &lim());
        check(&len, &kap, &stop, &v);
    }
}
