//! Feasibility checks shared by search, retention and assessment: admissibility and
//! ∫K ds of a primitive, the conservative swept-rectangle obstruction check, and the
//! independent fine checker (≤ 1.25 cm or 0.5°, endpoints included).

use crate::edt;
use crate::lattice::primitives::in_rect;
use crate::lattice::{Primitive, PrimitiveSet};
use crate::route::Route;
use costd::QueryField;
use mapper::{GridGeometry, Heading, Policy, TerrainMap, VehicleParams};

/// The map's stamped obstruction layer with its distance transform.
#[derive(Debug, Clone)]
pub struct Obstacles {
    geometry: GridGeometry,
    obstruction: Vec<bool>,
    distance_m: Vec<f32>,
}

impl Obstacles {
    /// From the map's stamped obstruction layer.
    pub fn from_map(map: &TerrainMap) -> Self {
        Self::new(*map.geometry(), map.obstruction().to_vec())
    }

    /// From an explicit obstruction layer (row-major, one flag per cell).
    pub fn new(geometry: GridGeometry, obstruction: Vec<bool>) -> Self {
        let distance_m = edt::distance_m(&geometry, &obstruction);
        Self {
            geometry,
            obstruction,
            distance_m,
        }
    }

    /// Grid geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Whether cell (i, j) (signed) is an obstruction; outside the grid: no.
    #[inline]
    pub fn at(&self, i: i64, j: i64) -> bool {
        self.geometry.contains(i, j)
            && self.obstruction[j as usize * self.geometry.width as usize + i as usize]
    }

    /// Distance from cell (i, j)'s centre to the nearest obstruction centre, m
    /// (`None` outside the grid).
    #[inline]
    pub fn distance(&self, i: i64, j: i64) -> Option<f32> {
        self.geometry
            .contains(i, j)
            .then(|| self.distance_m[j as usize * self.geometry.width as usize + i as usize])
    }

    /// Whether any obstruction centre lies in the rectangle of half extents (hl, hw)
    /// at the map pose (x, y, ψ) (boundary included).
    pub fn rect_hits(&self, x: f64, y: f64, psi: f64, hl: f64, hw: f64) -> bool {
        let g = &self.geometry;
        let r = f64::from(g.resolution_m);
        let fi = (x - g.origin_x_m) / r - 0.5;
        let fj = (y - g.origin_y_m) / r - 0.5;
        let (ci, cj) = (fi.round() as i64, fj.round() as i64);
        let half_diag = hl.hypot(hw);
        if let Some(d) = self.distance(ci, cj) {
            if f64::from(d) > half_diag + r * std::f64::consts::FRAC_1_SQRT_2 + 1e-9 {
                return false;
            }
        }
        let reach = (half_diag / r).ceil() as i64 + 1;
        for j in cj - reach..=cj + reach {
            for i in ci - reach..=ci + reach {
                if self.at(i, j) {
                    let px = g.origin_x_m + (i as f64 + 0.5) * r;
                    let py = g.origin_y_m + (j as f64 + 0.5) * r;
                    if in_rect(px, py, x, y, psi, hl, hw) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// m(d)-free ∫K ds of `prim` applied at cell (i, j); `None` when a sample leaves the
/// grid or enters an inadmissible pair.
#[inline]
pub fn primitive_k_integral(field: &QueryField, prim: &Primitive, i: i64, j: i64) -> Option<f64> {
    let g = field.geometry();
    let w = i64::from(g.width);
    let mut sum = 0.0;
    for q in &prim.samples {
        let (si, sj) = (i + i64::from(q.di), j + i64::from(q.dj));
        if !g.contains(si, sj) {
            return None;
        }
        let k = field.k((sj * w + si) as usize, q.heading)?;
        sum += f64::from(k) * q.weight_m;
    }
    Some(sum)
}

/// Conservative swept-rectangle check of `prim` at cell (i, j): true when clear.
#[inline]
pub fn primitive_clear(obstacles: &Obstacles, prim: &Primitive, i: i64, j: i64) -> bool {
    let (ci, cj) = (
        i + i64::from(prim.swept_centre.0),
        j + i64::from(prim.swept_centre.1),
    );
    if let Some(d) = obstacles.distance(ci, cj) {
        if f64::from(d) > prim.swept_radius_m + 1e-9 {
            return true;
        }
    }
    !prim
        .swept
        .iter()
        .any(|&(di, dj)| obstacles.at(i + i64::from(di), j + i64::from(dj)))
}

/// Violations found by the fine checker, as route lengths and sample counts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Violations {
    /// Fine samples checked.
    pub samples: u32,
    /// Samples whose body + d_safe rectangle contains an obstruction centre.
    pub clearance: u32,
    /// Samples with observed pitch or roll beyond the policy limits.
    pub attitude: u32,
    /// Samples with |κ| > 1/R_turn.
    pub turning: u32,
    /// Samples on an inadmissible pair (any reason) or outside the grid.
    pub inadmissible: u32,
    /// Route length with a clearance violation, m.
    pub clearance_m: f64,
    /// Route length with an attitude violation, m.
    pub attitude_m: f64,
    /// Route length with a turning violation, m.
    pub turning_m: f64,
}

impl Violations {
    /// Number of violating samples of the safety checks (clearance, attitude, turning).
    pub fn count(&self) -> u32 {
        self.clearance + self.attitude + self.turning
    }
    /// Whether the route passes every check (including admissibility).
    pub fn is_clear(&self) -> bool {
        self.count() == 0 && self.inadmissible == 0
    }
}

/// The independent fine checker: re-samples the true primitive geometry of `route`
/// at ≤ `spacing_m` and ≤ `angle_rad` (endpoints included) and checks clearance
/// (body + d_safe rectangle against obstruction centres), observed pitch/roll from the
/// field at the nearest cell and heading, and turning (|κ| > 1/R_turn).
#[allow(clippy::too_many_arguments)]
pub fn fine_check(
    route: &Route,
    prims: &PrimitiveSet,
    field: &QueryField,
    obstacles: &Obstacles,
    vehicle: &VehicleParams,
    policy: &Policy,
    spacing_m: f64,
    angle_rad: f64,
) -> Violations {
    let g = *field.geometry();
    let r = f64::from(g.resolution_m);
    let hl = 0.5 * vehicle.body_length_m + vehicle.d_safe_m;
    let hw = 0.5 * vehicle.body_width_m + vehicle.d_safe_m;
    let (pmax, rmax) = (policy.pitch_max_rad(), policy.roll_max_rad());
    let kmax = 1.0 / vehicle.turning_radius_m;
    let mut v = Violations::default();
    for st in &route.steps {
        let p = &prims.from_heading(st.start)[st.prim as usize];
        let geo = prims.geometry(p);
        let (ci, cj) = g.cell_of(st.cell as usize);
        let (cx, cy) = g.cell_center(ci, cj);
        let flip = if p.dir == crate::lattice::Direction::Reverse {
            std::f64::consts::PI
        } else {
            0.0
        };
        let len = geo.length_m();
        let step = spacing_m.min(angle_rad * geo.radius_m).max(1e-4);
        let n = (len / step).ceil().max(1.0) as usize;
        let ds = len / n as f64;
        for k in 0..=n {
            let s = len * k as f64 / n as f64;
            let q = geo.pose_at(s);
            let (x, y, psi) = (cx + q.x_m, cy + q.y_m, q.tangent_rad + flip);
            // Each sample stands for ds of route (endpoints for half).
            let wlen = if k == 0 || k == n { 0.5 * ds } else { ds };
            v.samples += 1;
            if obstacles.rect_hits(x, y, psi, hl, hw) {
                v.clearance += 1;
                v.clearance_m += wlen;
            }
            if q.kappa.abs() > kmax * (1.0 + 1e-9) {
                v.turning += 1;
                v.turning_m += wlen;
            }
            let fi = ((x - g.origin_x_m) / r - 0.5).round() as i64;
            let fj = ((y - g.origin_y_m) / r - 0.5).round() as i64;
            if !g.contains(fi, fj) {
                v.inadmissible += 1;
                continue;
            }
            let cell = fi as usize + fj as usize * g.width as usize;
            let hc = field.get(cell, Heading::nearest(psi));
            if !hc.admissible() {
                v.inadmissible += 1;
            }
            if hc.unknown == 0
                && (f64::from(hc.pitch_rad).abs() > pmax || f64::from(hc.roll_rad).abs() > rmax)
            {
                v.attitude += 1;
                v.attitude_m += wlen;
            }
        }
    }
    v
}
