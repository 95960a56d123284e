//! Reference speed profile (paper Eq. 5): per interval v ≤ min(v_nom, √(a_safe/|κ|))
//! (no curvature cap on straights), a forward pass with a+, a backward pass with a−,
//! and zero speed at the start, the goal and both sides of every gear change.

use crate::route::Route;

/// Speed limits of the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLimits {
    /// Nominal speed v_nom, m/s.
    pub v_nom_mps: f64,
    /// Acceleration bound a+, m/s².
    pub a_plus_mps2: f64,
    /// Braking bound a−, m/s².
    pub a_minus_mps2: f64,
    /// Lateral acceleration bound a_safe, m/s².
    pub a_safe_mps2: f64,
}

impl SpeedLimits {
    /// From the vehicle parameters.
    pub fn from_vehicle(v: &terrain::VehicleParams) -> Self {
        Self {
            v_nom_mps: v.v_nom_mps,
            a_plus_mps2: v.a_plus_mps2,
            a_minus_mps2: v.a_minus_mps2,
            a_safe_mps2: v.a_safe_mps2,
        }
    }

    /// Speed cap of an interval of curvature κ, m/s.
    pub fn cap(&self, kappa: f64) -> f64 {
        if kappa.abs() < 1e-12 {
            self.v_nom_mps
        } else {
            self.v_nom_mps.min((self.a_safe_mps2 / kappa.abs()).sqrt())
        }
    }
}

/// Speeds at n + 1 points joined by n intervals (`len_m[i]`, `kappa[i]`) where
/// `stop[k]` forces v = 0 at point k (start and end are always stops).
pub fn profile(len_m: &[f64], kappa: &[f64], stop: &[bool], lim: &SpeedLimits) -> Vec<f64> {
    let n = len_m.len();
    let mut v = vec![lim.v_nom_mps; n + 1];
    for i in 0..n {
        let c = lim.cap(kappa[i]);
        v[i] = v[i].min(c);
        v[i + 1] = v[i + 1].min(c);
    }
    for (k, s) in stop.iter().enumerate().take(n + 1) {
        if *s {
            v[k] = 0.0;
        }
    }
    v[0] = 0.0;
    v[n] = 0.0;
    for i in 0..n {
        let reach = (v[i] * v[i] + 2.0 * lim.a_plus_mps2 * len_m[i]).sqrt();
        v[i + 1] = v[i + 1].min(reach);
    }
    for i in (0..n).rev() {
        let reach = (v[i + 1] * v[i + 1] + 2.0 * lim.a_minus_mps2 * len_m[i]).sqrt();
        v[i] = v[i].min(reach);
    }
    v
}

/// Fills `v_mps` of every route sample; a gear change (direction differs between
/// consecutive samples) stops on both sides.
pub(crate) fn apply(route: &mut Route, lim: &SpeedLimits) {
    let n = route.samples.len();
    if n == 0 {
        return;
    }
    let mut len = Vec::with_capacity(n - 1);
    let mut kap = Vec::with_capacity(n - 1);
    let mut stop = vec![false; n];
    for k in 1..n {
        let (a, b) = (&route.samples[k - 1], &route.samples[k]);
        len.push((b.s_m - a.s_m).max(0.0));
        kap.push(b.kappa);
        if a.dir != b.dir {
            stop[k - 1] = true;
            stop[k] = true;
        }
    }
    let v = profile(&len, &kap, &stop, lim);
    for (s, vk) in route.samples.iter_mut().zip(v) {
        s.v_mps = vk;
    }
}
