//! Route assessment (docs/design.md §7, paper Sec. III-D): coverage, family costs, turning
//! demand, the policy score Q_Θ (Eq. 6) with full-route bounds, and the fine checker's
//! violations. Shared by experiments and the daemons' reports.
//!
//! The route is assessed per sample interval (≤ 10 cm): weight ℓ_i = interval length,
//! pose = interval midpoint with the end sample's body heading, κ_i = the interval's
//! curvature, v_peak = the peak speed of the maximal run of intervals with the same
//! curvature and direction (the primitive segment).

use crate::check::{self, Obstacles, Violations};
use crate::error::AssessError;
use crate::field::{AttitudeLimits, CostView};
use crate::lattice::PrimitiveSet;
use crate::route::Route;
use ipc_types::cell_flags;
use serde::Serialize;
use terrain::catalogue::sinkage_cost;
use terrain::QueryField;
use terrain::{Heading, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Assessment metrics of one route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Metrics {
    /// The route ends within the goal tolerance.
    pub reached: bool,
    /// L = Σ ℓ_i, m.
    pub length_m: f64,
    /// C_Z: route fraction with observed body and support heights (not inferred).
    pub c_z: f64,
    /// C_S: load-weighted fraction of tire travel on accepted surface IDs.
    pub c_s: f64,
    /// Route fraction with observed (fitted, not inferred) support: F̄'s coverage.
    pub c_f: f64,
    /// Route fraction whose attitude was checked: the support under the vehicle
    /// fitted, on observed or inferred cells (the evidence of
    /// [`crate::judge_support`]).
    pub support_checked: f64,
    /// Route fraction with fitted support where a contact stands on an inferred
    /// (interpolated) cell: `support_checked − c_f`.
    pub inferred_share: f64,
    /// F̄ over observed support (`None` without any).
    pub f_bar: Option<f64>,
    /// T̄_known over identified contacts, weights ℓ_i·η_j (`None` without any).
    pub t_known: Option<f64>,
    /// Ū = L⁻¹ Σ ℓ_i Σ_j η_j (1 − γ_ij).
    pub u_bar: f64,
    /// Ḡ = L⁻¹ Σ ℓ_i clip(u_i, 0, 1)².
    pub g_bar: f64,
    /// Q_Θ (Eq. 6); `None` when a nonzero-weight term is unavailable.
    pub q: Option<f64>,
    /// Full-route bounds of F: [C_F·F̄, C_F·F̄ + 1 − C_F].
    pub f_bounds: (f64, f64),
    /// Full-route bounds of T: [C_S·T̄, C_S·T̄ + 1 − C_S].
    pub t_bounds: (f64, f64),
    /// Gear changes.
    pub gear_changes: u32,
    /// Route objective J (Eq. 4), cost metres.
    pub j: f64,
}

/// What the assessment reads besides the route.
#[derive(Debug)]
pub struct AssessInputs<'a, F: ?Sized = QueryField> {
    /// Terrain map (observation flags, surfaces, confidence).
    pub map: &'a TerrainMap,
    /// Query field the route was planned on.
    pub field: &'a F,
    /// Obstruction layer (fine checker).
    pub obstacles: &'a Obstacles,
    /// Primitives (fine checker).
    pub prims: &'a PrimitiveSet,
    /// Vehicle.
    pub vehicle: &'a VehicleParams,
    /// Policy (weights of Q_Θ and attitude limits of the checker).
    pub policy: &'a Policy,
    /// Surface catalogue (accepted IDs and c_{j,S}).
    pub catalogue: &'a SurfaceCatalogue,
    /// Goal position, m.
    pub goal_xy_m: (f64, f64),
    /// Goal tolerance, m.
    pub goal_tolerance_m: f64,
    /// Fine checker spacing, m.
    pub check_spacing_m: f64,
    /// Fine checker angular spacing, rad.
    pub check_angle_rad: f64,
}

impl<F: ?Sized> Clone for AssessInputs<'_, F> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<F: ?Sized> Copy for AssessInputs<'_, F> {}

impl<'a, F: CostView + ?Sized> AssessInputs<'a, F> {
    /// The inputs for a route of `planner`: its primitives, vehicle and policy, and
    /// the goal tolerance and fine-checker settings of `params` (normally
    /// `planner.params()`).
    pub fn for_planner(
        planner: &'a crate::Planner,
        params: &crate::PlannerParams,
        map: &'a TerrainMap,
        field: &'a F,
        obstacles: &'a Obstacles,
        catalogue: &'a SurfaceCatalogue,
        goal_xy_m: (f64, f64),
    ) -> Self {
        AssessInputs {
            map,
            field,
            obstacles,
            prims: planner.primitive_set(),
            vehicle: planner.vehicle(),
            policy: planner.policy(),
            catalogue,
            goal_xy_m,
            goal_tolerance_m: params.goal_tolerance_m,
            check_spacing_m: params.check_spacing_m,
            check_angle_rad: params.check_angle_rad,
        }
    }
}

/// Assessment of a route: metrics and the fine checker's violations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// Metrics.
    pub metrics: Metrics,
    /// Fine checker result.
    pub violations: Violations,
}

/// Assesses `route`. The map, the field and the obstruction layer must share one grid
/// (map cell indices are read in the field): otherwise [`AssessError::GeometryMismatch`].
pub fn assess<F: CostView + ?Sized>(
    route: &Route,
    inp: &AssessInputs<'_, F>,
) -> Result<Assessment, AssessError> {
    let map = inp.map;
    let g = *map.geometry();
    if g != *inp.field.geometry() || g != *inp.obstacles.geometry() {
        return Err(AssessError::GeometryMismatch {
            map: g.describe(),
            field: inp.field.geometry().describe(),
            obstacles: inp.obstacles.geometry().describe(),
        });
    }
    let v = inp.vehicle;
    let eta = v.load_shares();
    let loads = v.wheel_loads_kn();
    let s = &route.samples;
    let n = s.len().saturating_sub(1);
    // Peak speed per run of equal (κ, dir).
    let mut peak = vec![0.0f64; n];
    let mut a = 0;
    while a < n {
        let mut b = a;
        while b + 1 < n && s[b + 2].kappa == s[a + 1].kappa && s[b + 2].dir == s[a + 1].dir {
            b += 1;
        }
        let vp = s[a..=b + 1].iter().map(|x| x.v_mps).fold(0.0, f64::max);
        peak[a..=b].iter_mut().for_each(|p| *p = vp);
        a = b + 1;
    }
    let cell_at = |x: f64, y: f64| g.cell_at(x, y).map(|(i, j)| g.index(i, j));
    let limits = AttitudeLimits::of(inp.policy);
    let inferred = |c: usize| map.flags()[c] & cell_flags::INFERRED != 0;
    let (mut len, mut cz, mut cf, mut cs, mut fsum, mut tsum, mut tw, mut usum, mut gsum) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut checked = 0.0;
    for i in 0..n {
        let (p, q) = (&s[i], &s[i + 1]);
        let l = (q.s_m - p.s_m).max(0.0);
        if l <= 0.0 {
            continue;
        }
        len += l;
        let (x, y, psi) = (0.5 * (p.x_m + q.x_m), 0.5 * (p.y_m + q.y_m), q.psi_rad);
        let (c, sn) = (psi.cos(), psi.sin());
        let at = |bx: f64, by: f64| cell_at(x + c * bx - sn * by, y + sn * bx + c * by);
        let hb = Heading::nearest(psi);
        let here = cell_at(x, y);
        let contacts: Vec<Option<usize>> = v.contacts.iter().map(|k| at(k.x_m, k.y_m)).collect();
        let contacts_ok = contacts
            .iter()
            .all(|k| k.is_some_and(|cell| !inferred(cell)));
        let fitted = here.is_some_and(|cell| inp.field.support_known(cell, hb));
        if fitted {
            checked += l;
        }
        let support = fitted && contacts_ok;
        if support {
            cf += l;
            // F̄ is the directional attitude use of Eq. 2 from the fitted pitch/roll,
            // whatever finite cost the planning method used (Baseline's field has
            // F = 0), so every method is assessed on the same scale (Sec. III-D).
            fsum += l * here.map_or(0.0, |cell| inp.field.attitude_use(cell, hb, &limits));
        }
        let (hl, hw) = (0.5 * v.body_length_m, 0.5 * v.body_width_m);
        let body_ok = [-hl, 0.0, hl].iter().all(|&bx| {
            [-hw, 0.0, hw].iter().all(|&by| {
                at(bx, by).is_some_and(|cell| map.geometry_observed(cell) && !inferred(cell))
            })
        });
        if support && body_ok {
            cz += l;
        }
        for (jdx, k) in contacts.iter().enumerate() {
            let Some(cell) = *k else {
                usum += l * eta[jdx];
                continue;
            };
            let observed = map.surface_observed(cell);
            let gamma = if observed {
                f64::from(map.confidence()[cell])
            } else {
                0.0
            };
            usum += l * eta[jdx] * (1.0 - gamma);
            if let Some(surf) = observed
                .then(|| inp.catalogue.get(map.surface()[cell]))
                .flatten()
            {
                cs += l * eta[jdx];
                let cost = sinkage_cost(surf, loads[jdx], v.wheel_radius_m, v.wheel_width_m);
                tsum += l * eta[jdx] * cost;
                tw += l * eta[jdx];
            }
        }
        let k = q.kappa.abs();
        let u = (v.turning_radius_m * k).max(peak[i] * peak[i] * k / v.a_safe_mps2);
        gsum += l * u.clamp(0.0, 1.0).powi(2);
    }
    let frac = |x: f64| {
        if len > 0.0 {
            (x / len).clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    let f_bar = (cf > 0.0).then(|| fsum / cf);
    let t_known = (tw > 0.0).then(|| tsum / tw);
    let (c_z, c_f, c_s, u_bar, g_bar) = (frac(cz), frac(cf), frac(cs), frac(usum), frac(gsum));
    let pw = inp.policy;
    let wsum = pw.w_a + pw.w_s + pw.w_u + pw.w_t;
    let term = |w: f64, x: Option<f64>| {
        if w == 0.0 {
            Some(0.0)
        } else {
            x.map(|x| w * x)
        }
    };
    let q = match (term(pw.w_a, f_bar), term(pw.w_s, t_known)) {
        (Some(fa), Some(ts)) if wsum > 0.0 => {
            Some((fa + ts + pw.w_u * u_bar + pw.w_t * g_bar) / wsum)
        }
        _ => None,
    };
    let bound = |c: f64, x: Option<f64>| {
        let lo = c * x.unwrap_or(0.0);
        (lo, lo + 1.0 - c)
    };
    let reached = route.end_pose().is_some_and(|(x, y, _)| {
        (x - inp.goal_xy_m.0).hypot(y - inp.goal_xy_m.1) <= inp.goal_tolerance_m
    });
    let metrics = Metrics {
        reached,
        length_m: len,
        c_z,
        c_s,
        c_f,
        support_checked: frac(checked),
        inferred_share: (frac(checked) - c_f).max(0.0),
        f_bar,
        t_known,
        u_bar,
        g_bar,
        q,
        f_bounds: bound(c_f, f_bar),
        t_bounds: bound(c_s, t_known),
        gear_changes: route.gear_changes,
        j: route.cost_j,
    };
    let violations = check::fine_check(
        route,
        inp.prims,
        inp.field,
        inp.obstacles,
        inp.vehicle,
        inp.policy,
        inp.check_spacing_m,
        inp.check_angle_rad,
    );
    Ok(Assessment {
        metrics,
        violations,
    })
}
