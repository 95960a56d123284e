//! The fine checker's verdict on one lattice step alone, proven without walking its
//! fine samples where it can be (docs/design.md §6, ours: "Failing steps").
//!
//! A step's fine samples are the primitive's, translated to its cell centre, so what
//! they read does not depend on the cell but through rounding: per primitive, the
//! (cell offset, heading bin) pairs their nearest pairs can be (both cells where a
//! sample lies within the rounding bound of a cell boundary) and whether every
//! interval's turning passes with that bound to spare. A step passes
//! [`check::segment_alone`] when those pairs are admissible and within the attitude
//! limits, its turning passes and its swept-rectangle cells (the search's
//! conservative continuous sweep, which holds every fine sample's rectangle with
//! half its growth margin, ≥ 2.5 cm, to spare) hold no obstruction. Otherwise, the
//! rare case, the fine samples are walked ([`check::segment_alone`]): the verdict
//! and the end poses are that function's in every case (test below).

use crate::check::{self, FineInputs, Segment, SegmentEnds};
use crate::field::{AttitudeLimits, CostView};
use crate::route::RouteStep;
use terrain::{GridGeometry, Heading};

/// Slack of the swept check's disk early-out, m (the distances are f32: an
/// obstruction centre on the disk's edge may read ~1e-7 m farther).
const DISK_SLACK_M: f64 = 1e-3;

/// What the proofs of one primitive need, relative to its start cell.
#[derive(Debug, Clone)]
struct Template {
    /// Body pose at the start and at the end, relative to the cell centre (what
    /// `PrimitiveSet::body_pose_at` adds to it).
    begin: (f64, f64, f64),
    end: (f64, f64, f64),
    /// Every (column offset, row offset, heading bin) a fine sample's nearest pair
    /// can be, for any start cell of the grid.
    pairs: Vec<(i32, i32, Heading)>,
    /// Whether every fine interval's turning passes for any start cell.
    turning_ok: bool,
}

/// The proofs' constants for one search's inputs.
#[derive(Debug, Clone, Copy)]
struct Consts {
    /// Rounding bound of a fine sample's position, in cells.
    tol_cells: f64,
    /// Rounding bound of a fine sample's position, m.
    tol_m: f64,
    limits: AttitudeLimits,
    /// Whether the primitives' swept rectangle is the fine checker's (body + d_safe)
    /// on this grid's resolution: only then does the swept check prove clearance.
    swept_is_fine: bool,
}

/// Per-primitive templates, built on first use (at most 48), for one search (the
/// field, obstacles, primitives and fine-check parameters do not change in it).
#[derive(Debug, Clone, Default)]
pub(super) struct FineSteps {
    consts: Option<Consts>,
    templates: Vec<Option<Template>>,
}

impl FineSteps {
    /// [`check::segment_alone`] of `step`: the same verdict and end poses.
    pub(super) fn alone<F: CostView + ?Sized>(
        &mut self,
        step: &RouteStep,
        inp: &FineInputs<'_, F>,
    ) -> Option<SegmentEnds> {
        if let Some(e) = self.proven(step, inp) {
            return Some(e);
        }
        check::segment_alone(&Segment::Step(step), inp)
    }

    /// The end poses of `step` when the proofs show that it passes; `None` when
    /// they do not show it (it may pass or fail).
    fn proven<F: CostView + ?Sized>(
        &mut self,
        step: &RouteStep,
        inp: &FineInputs<'_, F>,
    ) -> Option<SegmentEnds> {
        let g = *inp.field.geometry();
        let prim = inp
            .prims
            .from_heading(step.start)
            .get(usize::from(step.prim))?;
        if step.cell as usize >= g.len() {
            return None;
        }
        let c = *self.consts.get_or_insert_with(|| consts(inp));
        if !c.swept_is_fine {
            return None;
        }
        let slot = step.start.index() * 6 + usize::from(step.prim);
        if self.templates.len() <= slot {
            self.templates.resize(48.max(slot + 1), None);
        }
        let t = self.templates[slot].get_or_insert_with(|| template(prim, inp, &c));
        if !t.turning_ok {
            return None;
        }
        let (ci, cj) = g.cell_of(step.cell as usize);
        let (ci, cj) = (i64::from(ci), i64::from(cj));
        for &(di, dj, h) in &t.pairs {
            let (i, j) = (ci + i64::from(di), cj + i64::from(dj));
            if !g.contains(i, j) {
                return None;
            }
            let cell = g.index(i as u32, j as u32);
            if inp.field.reasons(cell, h) != 0 || inp.field.attitude_exceeded(cell, h, &c.limits) {
                return None;
            }
        }
        if !check::swept_clear(inp.obstacles, prim, ci, cj, DISK_SLACK_M) {
            return None;
        }
        let (cx, cy) = g.cell_center(ci as u32, cj as u32);
        let at = |q: (f64, f64, f64)| (cx + q.0, cy + q.1, q.2);
        Some(SegmentEnds {
            begin: at(t.begin),
            end: at(t.end),
        })
    }
}

/// The constants of the proofs on `inp`'s grid.
fn consts<F: CostView + ?Sized>(inp: &FineInputs<'_, F>) -> Consts {
    let g: GridGeometry = *inp.field.geometry();
    let r = f64::from(g.resolution_m);
    let (ew, eh) = g.extent_m();
    // Largest coordinate magnitude a fine sample can have (a step starts in the grid
    // and is a few metres long).
    let m = g.origin_x_m.abs().max(g.origin_y_m.abs()) + ew.max(eh) + 100.0;
    // A sample is cx + q (cx = origin + (i + 0.5)·r), then (x − origin)/r − 0.5 is
    // rounded to its cell: a few roundings of magnitude ≤ m, bounded generously.
    let tol_m = 32.0 * m * f64::EPSILON;
    let pp = inp.prims.params();
    let (hl, hw) = check::body_half_extents(inp.vehicle);
    Consts {
        tol_cells: tol_m / r + 1e-9,
        tol_m,
        limits: AttitudeLimits::of(inp.policy),
        // The primitives are built at the resolution asked for (0.2), the grid's is
        // an f32 (0.2000000030): offsets of a few metres differ by ~1e-7 m.
        swept_is_fine: pp.half_length_m == hl
            && pp.half_width_m == hw
            && (pp.resolution_m - r).abs() <= 1e-6 * r,
    }
}

/// The template of `prim` for the fine sampling of `inp`.
fn template<F: CostView + ?Sized>(
    prim: &crate::lattice::Primitive,
    inp: &FineInputs<'_, F>,
    c: &Consts,
) -> Template {
    let prims = inp.prims;
    let r = f64::from(inp.field.geometry().resolution_m);
    let geo = prims.geometry(prim);
    let len = geo.length_m();
    let radius = if geo.sigma == 0.0 {
        f64::INFINITY
    } else {
        geo.radius_m
    };
    let n = check::sample_intervals(len, radius, inp.spacing_m, inp.angle_rad);
    let umax = 1.0 + check::TURN_TOLERANCE;
    let rt = inp.vehicle.turning_radius_m;
    let near = |t: f64| {
        let (lo, hi) = ((t - c.tol_cells).round(), (t + c.tol_cells).round());
        (lo as i32, hi as i32)
    };
    let mut pairs = Vec::new();
    let mut turning_ok = c.tol_cells < 0.25;
    let mut last: Option<(f64, f64, f64)> = None;
    for k in 0..=n {
        let s = len * k as f64 / n as f64;
        let (x, y, psi) = prims.body_pose_at(prim, 0.0, 0.0, s);
        let h = Heading::nearest(psi);
        let ((i0, i1), (j0, j1)) = (near(x / r), near(y / r));
        for di in i0..=i1 {
            for dj in j0..=j1 {
                pairs.push((di, dj, h));
            }
        }
        if let Some((x0, y0, psi0)) = last {
            let dpsi = check::wrap(psi - psi0).abs();
            if dpsi > 0.0 || dpsi.is_nan() {
                // The chord between the translated samples differs from this one by
                // at most 2·tol_m (each coordinate rounded once more).
                let chord = (x - x0).hypot(y - y0) * (1.0 - 1e-12) - 2.0 * c.tol_m;
                let ok = chord > 0.0 && rt * dpsi * (1.0 + 1e-12) < umax * chord;
                turning_ok &= ok;
            }
        }
        last = Some((x, y, psi));
    }
    pairs.sort_unstable_by_key(|&(i, j, h)| (j, i, h.index()));
    pairs.dedup();
    Template {
        begin: prims.body_pose_at(prim, 0.0, 0.0, 0.0),
        end: prims.body_pose_at(prim, 0.0, 0.0, len),
        pairs,
        turning_ok,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::Obstacles;
    use crate::test_map::map;
    use crate::{Planner, PlannerParams};
    use terrain::{Policy, QueryField};

    /// Every primitive's step from every fifth cell of the test map (obstructions,
    /// inadmissible pairs, the map's edges) and of a copy of it far from the origin:
    /// the proven verdict is the fine checker's, with the same end poses, and the
    /// proofs decide most steps.
    #[test]
    fn proven_steps_are_the_fine_checkers_verdicts() {
        let vehicle = terrain::VehicleParams::default();
        let map = map();
        let near = crate::test_map::field(&map, &vehicle);
        let planner =
            Planner::new(vehicle, Policy::default(), PlannerParams::default(), 0.2).unwrap();
        let g = *near.geometry();
        let far_g =
            GridGeometry::new(652_431.3, 6_862_017.9, g.resolution_m, g.width, g.height).unwrap();
        let far = QueryField::from_cells(far_g, near.cells().to_vec()).unwrap();
        for (field, geo) in [(&near, g), (&far, far_g)] {
            let obstacles = Obstacles::new(geo, map.obstruction().to_vec());
            let p = planner.params();
            let inp = FineInputs {
                prims: planner.primitive_set(),
                field,
                obstacles: &obstacles,
                vehicle: planner.vehicle(),
                policy: planner.policy(),
                spacing_m: p.check_spacing_m,
                angle_rad: p.check_angle_rad,
            };
            let mut steps = FineSteps::default();
            let (mut proven, mut walked_pass, mut walked_fail) = (0, 0, 0);
            for cell in (0..geo.len() as u32).step_by(5) {
                for h in Heading::ALL {
                    for prim in 0..6u8 {
                        let st = RouteStep {
                            cell,
                            start: h,
                            prim,
                        };
                        let exact = check::segment_alone(&Segment::Step(&st), &inp);
                        let by_proof = steps.proven(&st, &inp);
                        if by_proof.is_some() {
                            proven += 1;
                            assert_eq!(by_proof, exact, "{st:?} at origin {:?}", geo.origin_x_m);
                        } else if exact.is_some() {
                            walked_pass += 1;
                        } else {
                            walked_fail += 1;
                        }
                        assert_eq!(steps.alone(&st, &inp), exact, "{st:?}");
                    }
                }
            }
            assert!(
                proven > 10 * walked_pass && walked_fail > 100,
                "origin {}: proven {proven}, walked {walked_pass} passing, {walked_fail} failing",
                geo.origin_x_m
            );
        }
    }
}
