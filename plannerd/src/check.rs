//! Feasibility checks shared by search, retention and assessment: admissibility and
//! ∫K ds of a primitive, the conservative swept-rectangle obstruction check, and the
//! independent fine checker (≤ 1.25 cm or 0.5°, endpoints included).
//!
//! The fine checker does not trust the search's bookkeeping: it re-samples every
//! segment's exact geometry (start connection, primitive steps, final connection),
//! verifies that the segments form one chain (each starts where and at the body
//! heading the previous one ended; the first at the requested start: exactly when it
//! is a connection, within the lattice snapping tolerance when it is a primitive),
//! and derives curvature from consecutive
//! fine samples (Δψ / chord) rather than reading the primitive's nominal κ. What it
//! shares with the search is the field lookup: attitude and admissibility are read
//! from the query field at the cell nearest each fine sample and the heading bin
//! nearest its body heading (the field has no finer resolution), so a fine sample
//! is judged by the same (cell, heading) pairs the field defines.

use crate::field::{AttitudeLimits, CostView};
use crate::lattice::{ConnSample, Connector, Primitive, PrimitiveSet};
pub use crate::obstacles::Obstacles;
use crate::route::{Route, RouteSample};
use terrain::{Heading, Policy, VehicleParams};

/// m(d)-free ∫K ds of `prim` applied at cell (i, j); `None` when a sample leaves the
/// grid or enters an inadmissible pair.
#[inline]
pub fn primitive_k_integral<F: CostView + ?Sized>(
    field: &F,
    prim: &Primitive,
    i: i64,
    j: i64,
) -> Option<f64> {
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
    swept_clear(obstacles, prim, i, j, 1e-9)
}

/// [`primitive_clear`] whose distance early-out (no obstruction centre within the
/// swept cells' disk) asks for `slack_m` beyond the disk's radius.
#[inline]
pub(crate) fn swept_clear(
    obstacles: &Obstacles,
    prim: &Primitive,
    i: i64,
    j: i64,
    slack_m: f64,
) -> bool {
    let (ci, cj) = (
        i + i64::from(prim.swept_centre.0),
        j + i64::from(prim.swept_centre.1),
    );
    if let Some(d) = obstacles.distance(ci, cj) {
        if f64::from(d) > prim.swept_radius_m + slack_m {
            return true;
        }
    }
    !prim.swept_rows.iter().any(|&(dj, di0, di1)| {
        obstacles.row_any(j + i64::from(dj), i + i64::from(di0), i + i64::from(di1))
    })
}

/// A connector sample's term of ∫K ds (K of the cell containing it, nearest heading
/// bin, × its weight); `None` off the grid or on an inadmissible pair.
#[inline]
fn connector_k_term<F: CostView + ?Sized>(field: &F, q: &ConnSample) -> Option<f64> {
    let g = field.geometry();
    let (i, j) = g.cell_at(q.pose.x_m, q.pose.y_m)?;
    let k = field.k(g.index(i, j), Heading::nearest(q.pose.psi_rad))?;
    Some(f64::from(k) * q.weight_m)
}

/// Conservative swept-rectangle check of connector samples (rectangle of half
/// extents (`half_length_m`, `half_width_m`) grown by the largest displacement of
/// any rectangle point between adjacent samples, as for primitives): true when clear.
pub(crate) fn connector_clear(
    obstacles: &Obstacles,
    samples: &[ConnSample],
    half_length_m: f64,
    half_width_m: f64,
) -> bool {
    let rho = half_length_m.hypot(half_width_m);
    let margin = samples
        .windows(2)
        .map(|w| (w[1].s_m - w[0].s_m) + rho * wrap(w[1].pose.psi_rad - w[0].pose.psi_rad).abs())
        .fold(0.0, f64::max);
    let (hl, hw) = (half_length_m + margin, half_width_m + margin);
    !samples
        .iter()
        .any(|q| obstacles.rect_hits(q.pose.x_m, q.pose.y_m, q.pose.psi_rad, hl, hw))
}

/// The search's acceptance of a connection: every sample admissible and the swept
/// rectangle clear. Returns the m(d)-free ∫K ds when accepted.
pub fn connector_accepted<F: CostView + ?Sized>(
    field: &F,
    obstacles: &Obstacles,
    prims: &PrimitiveSet,
    c: &Connector,
) -> Option<f64> {
    let pp = prims.params();
    // m(d)-free ∫K ds over the samples (cell containing each, nearest heading bin),
    // sampling stopped at the first that leaves the grid or is inadmissible.
    let mut samples = Vec::new();
    let mut k = 0.0;
    for q in c.sample_iter(pp.straight_spacing_m, pp.arc_spacing_m) {
        k += connector_k_term(field, &q)?;
        samples.push(q);
    }
    connector_clear(obstacles, &samples, pp.half_length_m, pp.half_width_m).then_some(k)
}

/// Tolerance of a join between consecutive steps, m (numerical: lattice ends are
/// exact up to rounding of the resolution; a real gap is at least one cell).
pub(crate) const JOIN_TOLERANCE_M: f64 = 1e-4;
/// Tolerance of a join between consecutive steps on body heading, rad.
pub(crate) const JOIN_TOLERANCE_RAD: f64 = 1e-6;
/// Relative tolerance of the turning checks: R_turn·|κ| and v²|κ|/a_safe may exceed 1
/// by this much (a chord is shorter than its arc by ~Δψ²/24, and rounding).
pub(crate) const TURN_TOLERANCE: f64 = 1e-3;

/// Violations found by the fine checker, as route lengths and sample counts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Violations {
    /// Fine samples checked.
    pub samples: u32,
    /// Samples whose body + d_safe rectangle contains an obstruction centre.
    pub clearance: u32,
    /// Samples with observed pitch or roll beyond the policy limits.
    pub attitude: u32,
    /// Fine intervals (counted at their end sample) with u_i > 1: |κ| > 1/R_turn or
    /// v²|κ|/a_safe > 1, κ = Δψ / chord of consecutive fine samples, v = the larger
    /// route reference speed at the interval's ends.
    pub turning: u32,
    /// Samples on an inadmissible pair (any reason) or outside the grid.
    pub inadmissible: u32,
    /// Breaks of the segment chain: a segment that does not start where (position
    /// within [`JOIN_TOLERANCE_M`], body heading within [`JOIN_TOLERANCE_RAD`]) the
    /// previous one ended, a route whose first pose is farther from its requested
    /// start than those tolerances (first segment a connection, or no segment) or
    /// than the lattice snap (first segment a primitive: half a cell diagonal, half a
    /// heading bin), or a step naming no primitive or no cell of the grid.
    pub discontinuities: u32,
    /// Route length with a clearance violation, m.
    pub clearance_m: f64,
    /// Route length with an attitude violation, m.
    pub attitude_m: f64,
    /// Route length with a turning violation, m.
    pub turning_m: f64,
}

impl Violations {
    /// Number of violations of the safety checks (clearance, attitude and turning
    /// samples, and breaks of the step chain).
    pub fn count(&self) -> u32 {
        self.clearance + self.attitude + self.turning + self.discontinuities
    }
    /// Whether the route passes every check (including admissibility).
    pub fn is_clear(&self) -> bool {
        self.count() == 0 && self.inadmissible == 0
    }
}

/// ψ wrapped to [−π, π].
pub(crate) fn wrap(psi: f64) -> f64 {
    psi.sin().atan2(psi.cos())
}

/// Whether two poses (x, y, ψ) differ by more than (`tol_m`, `tol_rad`).
fn apart(a: (f64, f64, f64), b: (f64, f64, f64), tol_m: f64, tol_rad: f64) -> bool {
    let d = (a.0 - b.0).hypot(a.1 - b.1);
    let dpsi = wrap(a.2 - b.2).abs();
    d.is_nan() || dpsi.is_nan() || d > tol_m || dpsi > tol_rad
}

/// Route reference speed at arc length `s_m`, linear between samples, m/s.
#[cfg(test)]
fn speed_at(samples: &[RouteSample], s_m: f64) -> f64 {
    speed_between(samples, samples.partition_point(|x| x.s_m < s_m), s_m)
}

/// The speed at `s_m` given `i`, the index of the first sample at or beyond it.
fn speed_between(samples: &[RouteSample], i: usize, s_m: f64) -> f64 {
    let before = i.checked_sub(1).and_then(|k| samples.get(k));
    match (before, samples.get(i)) {
        (Some(a), Some(b)) if b.s_m > a.s_m => {
            let t = ((s_m - a.s_m) / (b.s_m - a.s_m)).clamp(0.0, 1.0);
            a.v_mps + (b.v_mps - a.v_mps) * t
        }
        (Some(a), Some(b)) => a.v_mps.max(b.v_mps),
        (Some(x), None) | (None, Some(x)) => x.v_mps,
        (None, None) => 0.0,
    }
}

/// [`speed_at`] for arc lengths asked in increasing order (the fine checker's walk):
/// the sample index moves forward instead of being searched for at every sample;
/// an arc length below the last one asked is searched for, so any order gives the
/// same answers.
struct SpeedCursor<'a> {
    samples: &'a [RouteSample],
    /// First index whose arc length is at or beyond the last one asked.
    next: usize,
}

impl SpeedCursor<'_> {
    fn at(&mut self, s_m: f64) -> f64 {
        let n = self.samples.len();
        if self.next > 0 && self.samples[self.next - 1].s_m >= s_m {
            self.next = self.samples.partition_point(|x| x.s_m < s_m);
        }
        while self.next < n && self.samples[self.next].s_m < s_m {
            self.next += 1;
        }
        speed_between(self.samples, self.next, s_m)
    }
}

/// One segment of a route as the fine checker walks it.
pub(crate) enum Segment<'a> {
    /// A start or final connection.
    Connection(&'a Connector),
    /// A primitive step.
    Step(&'a crate::route::RouteStep),
}

/// The independent fine checker: re-samples the true geometry of every segment of
/// `route` (start connection, primitives, final connection) at ≤ `spacing_m` and
/// ≤ `angle_rad` (endpoints included) and checks the segment chain (joins and start,
/// see [`Violations::discontinuities`]), clearance (body + d_safe rectangle against
/// obstruction centres), observed pitch/roll and admissibility from the field at the
/// nearest cell and heading bin, and turning (u_i > 1 from the sampled curvature and
/// the route's reference speeds, see [`Violations::turning`]).
#[allow(clippy::too_many_arguments)]
pub fn fine_check<F: CostView + ?Sized>(
    route: &Route,
    prims: &PrimitiveSet,
    field: &F,
    obstacles: &Obstacles,
    vehicle: &VehicleParams,
    policy: &Policy,
    spacing_m: f64,
    angle_rad: f64,
) -> Violations {
    let inp = FineInputs {
        prims,
        field,
        obstacles,
        vehicle,
        policy,
        spacing_m,
        angle_rad,
    };
    fine_walk(route, &inp, false)
}

/// Whether [`fine_check`] finds `route` clear, stopping at the first violation
/// (the same verdict: the counts only grow along the walk).
pub(crate) fn fine_clear<F: CostView + ?Sized>(route: &Route, inp: &FineInputs<'_, F>) -> bool {
    fine_walk(route, inp, true).is_clear()
}

/// The walk of [`fine_check`]; with `first_only`, it returns at the first sample
/// or join that makes the route not clear.
fn fine_walk<F: CostView + ?Sized>(
    route: &Route,
    inp: &FineInputs<'_, F>,
    first_only: bool,
) -> Violations {
    let (prims, field) = (inp.prims, inp.field);
    let g = *field.geometry();
    let r = f64::from(g.resolution_m);
    let local = LocalCheck::new(field, inp.obstacles, inp.vehicle, inp.policy);
    let mut v = Violations::default();
    let requested = route.requested_start.map(|p| (p.x_m, p.y_m, p.psi_rad));
    let segments = segments(route);
    if segments.is_empty() {
        let first = route.samples.first().map(|s| (s.x_m, s.y_m, s.psi_rad));
        if let (Some(a), Some(b)) = (first, requested) {
            if apart(a, b, JOIN_TOLERANCE_M, JOIN_TOLERANCE_RAD) {
                v.discontinuities += 1;
            }
        }
        return v;
    }
    // End pose of the previous segment; `None` after one that could not be sampled.
    let mut prev: Option<(f64, f64, f64)> = None;
    let mut s_base = 0.0;
    let mut speeds = SpeedCursor {
        samples: &route.samples,
        next: 0,
    };
    for (n_seg, seg) in segments.iter().enumerate() {
        if first_only && !v.is_clear() {
            return v;
        }
        let shape = match seg_shape(seg, prims, &g) {
            Ok(shape) => shape,
            Err(len) => {
                v.discontinuities += 1;
                prev = None;
                s_base += len;
                continue;
            }
        };
        let begin = (shape.pose)(0.0);
        if n_seg == 0 {
            if requested.is_some_and(|b| starts_apart(&shape, begin, b, r)) {
                v.discontinuities += 1;
            }
        } else if prev.is_some_and(|e| !joins(e, begin)) {
            v.discontinuities += 1;
        }
        let base = s_base;
        let speed = |s: f64| speeds.at(base + s);
        if sample_segment(&shape, inp, &local, speed, &mut v, first_only) {
            return v;
        }
        prev = Some((shape.pose)(shape.len));
        s_base += shape.len;
    }
    v
}

/// The segments of `route` in order: start connection, steps, final connection.
pub(crate) fn segments(route: &Route) -> Vec<Segment<'_>> {
    route
        .head
        .iter()
        .map(Segment::Connection)
        .chain(route.steps.iter().map(Segment::Step))
        .chain(route.tail.iter().map(Segment::Connection))
        .collect()
}

/// Whether segment end pose `end` joins the next segment's begin pose `begin`
/// (within [`JOIN_TOLERANCE_M`] and [`JOIN_TOLERANCE_RAD`]).
pub(crate) fn joins(end: (f64, f64, f64), begin: (f64, f64, f64)) -> bool {
    !apart(end, begin, JOIN_TOLERANCE_M, JOIN_TOLERANCE_RAD)
}

/// Whether a route whose first segment is `shape`, beginning at `begin`, starts too
/// far from the requested pose `requested`: beyond the join tolerances for a
/// connection, beyond the lattice snap (half a diagonal of a cell of `resolution_m`,
/// half a heading bin) for a primitive step.
fn starts_apart(
    shape: &SegShape<'_>,
    begin: (f64, f64, f64),
    requested: (f64, f64, f64),
    resolution_m: f64,
) -> bool {
    if shape.is_step {
        apart(
            begin,
            requested,
            resolution_m * std::f64::consts::FRAC_1_SQRT_2 + JOIN_TOLERANCE_M,
            std::f64::consts::PI / 8.0 + JOIN_TOLERANCE_RAD,
        )
    } else {
        apart(begin, requested, JOIN_TOLERANCE_M, JOIN_TOLERANCE_RAD)
    }
}

/// Walks the fine samples of one segment into `v` (clearance, admissibility and
/// attitude of each sample; turning of each interval at the reference speed
/// `speed(s)`, s from the segment's start). With `first_only`, returns true at the
/// first sample that makes `v` not clear.
fn sample_segment<F: CostView + ?Sized>(
    shape: &SegShape<'_>,
    inp: &FineInputs<'_, F>,
    local: &LocalCheck<'_, F>,
    mut speed: impl FnMut(f64) -> f64,
    v: &mut Violations,
    first_only: bool,
) -> bool {
    let vehicle = inp.vehicle;
    let umax = 1.0 + TURN_TOLERANCE;
    let len = shape.len;
    let n = sample_intervals(len, shape.radius, inp.spacing_m, inp.angle_rad);
    let ds = len / n as f64;
    let mut last: Option<(f64, f64, f64, f64)> = None;
    for k in 0..=n {
        let s = len * k as f64 / n as f64;
        let (x, y, psi) = (shape.pose)(s);
        // Each sample stands for ds of route (endpoints for half).
        let wlen = if k == 0 || k == n { 0.5 * ds } else { ds };
        local.sample(v, (x, y, psi), wlen);
        if let Some((x0, y0, psi0, s0)) = last {
            let chord = (x - x0).hypot(y - y0);
            // wrap(0) is 0: a straight's samples skip the trigonometry.
            let dpsi = if psi == psi0 {
                0.0
            } else {
                wrap(psi - psi0).abs()
            };
            if dpsi > 0.0 {
                let kappa = dpsi / chord;
                let vmax = speed(s0).max(speed(s));
                let u = (vehicle.turning_radius_m * kappa)
                    .max(vmax * vmax * kappa / vehicle.a_safe_mps2);
                if u.is_nan() || u > umax {
                    v.turning += 1;
                    v.turning_m += chord;
                }
            }
        }
        last = Some((x, y, psi, s));
        if first_only && !v.is_clear() {
            return true;
        }
    }
    false
}

/// A segment that passes the fine checker's checks of a segment alone at zero
/// reference speed ([`segment_alone`]): where it begins and ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SegmentEnds {
    /// Body pose (x, y, ψ) at the segment's start.
    pub begin: (f64, f64, f64),
    /// Body pose (x, y, ψ) at its end.
    pub end: (f64, f64, f64),
}

/// The fine checker's verdict on `seg` alone for a route whose samples carry zero
/// reference speed (the lattice search's candidates, built by
/// [`Route::assemble`]): every sample's clearance, admissibility and attitude and
/// every interval's turning (then R_turn·|κ| ≤ 1), and that it names a primitive and
/// a cell. `Some` with its end poses when it passes. For such a route,
/// [`fine_check`] is clear exactly when every segment passes alone, each joins the
/// next ([`joins`]) and the first starts at the requested pose ([`starts_at`]): no
/// other check reads more than one segment.
pub(crate) fn segment_alone<F: CostView + ?Sized>(
    seg: &Segment<'_>,
    inp: &FineInputs<'_, F>,
) -> Option<SegmentEnds> {
    let g = *inp.field.geometry();
    let shape = seg_shape(seg, inp.prims, &g).ok()?;
    let local = LocalCheck::new(inp.field, inp.obstacles, inp.vehicle, inp.policy);
    let mut v = Violations::default();
    if sample_segment(&shape, inp, &local, |_| 0.0, &mut v, true) || !v.is_clear() {
        return None;
    }
    Some(SegmentEnds {
        begin: (shape.pose)(0.0),
        end: (shape.pose)(shape.len),
    })
}

/// Whether a route whose first segment is `seg` (passing alone, with `ends`) starts
/// where the fine checker requires for the requested pose `requested` (`None`: not
/// checked).
pub(crate) fn starts_at<F: CostView + ?Sized>(
    seg: &Segment<'_>,
    ends: &SegmentEnds,
    requested: Option<crate::planner::Pose>,
    inp: &FineInputs<'_, F>,
) -> bool {
    let g = *inp.field.geometry();
    let Ok(shape) = seg_shape(seg, inp.prims, &g) else {
        return false;
    };
    requested.is_none_or(|p| {
        !starts_apart(
            &shape,
            ends.begin,
            (p.x_m, p.y_m, p.psi_rad),
            f64::from(g.resolution_m),
        )
    })
}

/// What the fine checker reads besides the route ([`fine_clear`], [`segment_alone`]).
pub(crate) struct FineInputs<'a, F: ?Sized> {
    /// The primitives the route's steps name.
    pub prims: &'a PrimitiveSet,
    /// The query field.
    pub field: &'a F,
    /// The obstruction centres.
    pub obstacles: &'a Obstacles,
    /// The vehicle (body rectangle, d_safe).
    pub vehicle: &'a VehicleParams,
    /// The policy (attitude limits).
    pub policy: &'a Policy,
    /// Largest fine sample spacing, m.
    pub spacing_m: f64,
    /// Largest fine sample heading step, rad.
    pub angle_rad: f64,
}

impl<F: ?Sized> Clone for FineInputs<'_, F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F: ?Sized> Copy for FineInputs<'_, F> {}

/// A fine-check pose function: body pose (x, y, ψ) at arc length s of a segment.
type PoseFn<'b> = Box<dyn Fn(f64) -> (f64, f64, f64) + 'b>;

/// A segment as the fine checker samples it.
struct SegShape<'b> {
    /// Body pose (x, y, ψ) at arc length s.
    pose: PoseFn<'b>,
    /// Length, m.
    len: f64,
    /// Smallest radius, m (∞ for a straight).
    radius: f64,
    /// Whether it is a primitive step (a connection otherwise).
    is_step: bool,
}

/// The shape of `seg`; `Err` with the length to skip (the primitive's; 0 when it
/// names none) when it names no primitive or no cell of the grid.
fn seg_shape<'b>(
    seg: &Segment<'b>,
    prims: &'b PrimitiveSet,
    g: &terrain::GridGeometry,
) -> Result<SegShape<'b>, f64> {
    let st = match seg {
        Segment::Connection(c) => {
            let c: &'b Connector = c;
            let pose = c.poser();
            return Ok(SegShape {
                pose: Box::new(move |s: f64| {
                    let q = pose(s);
                    (q.x_m, q.y_m, q.psi_rad)
                }),
                len: c.length_m(),
                radius: c.min_radius_m(),
                is_step: false,
            });
        }
        Segment::Step(st) => st,
    };
    let Some(p) = prims.from_heading(st.start).get(usize::from(st.prim)) else {
        return Err(0.0);
    };
    if st.cell as usize >= g.len() {
        return Err(p.length_m);
    }
    let geo = prims.geometry(p);
    let (ci, cj) = g.cell_of(st.cell as usize);
    let (cx, cy) = g.cell_center(ci, cj);
    let radius = if geo.sigma == 0.0 {
        f64::INFINITY
    } else {
        geo.radius_m
    };
    Ok(SegShape {
        pose: Box::new(prims.body_poser(p, cx, cy)),
        len: geo.length_m(),
        radius,
        is_step: true,
    })
}

/// Fine sample intervals of a segment of `len` m whose smallest radius is `radius`.
pub(crate) fn sample_intervals(len: f64, radius: f64, spacing_m: f64, angle_rad: f64) -> usize {
    let step = spacing_m.min(angle_rad * radius).max(1e-4);
    (len / step).ceil().max(1.0) as usize
}

/// Half extents (length, width) of the body + d_safe rectangle, m.
pub(crate) fn body_half_extents(vehicle: &VehicleParams) -> (f64, f64) {
    (
        0.5 * vehicle.body_length_m + vehicle.d_safe_m,
        0.5 * vehicle.body_width_m + vehicle.d_safe_m,
    )
}

/// The checks of one fine sample that depend on the sample alone: clearance (body
/// + d_safe rectangle), admissibility and observed attitude at its nearest pair.
struct LocalCheck<'a, F: ?Sized> {
    field: &'a F,
    obstacles: &'a Obstacles,
    limits: AttitudeLimits,
    half_length_m: f64,
    half_width_m: f64,
}

impl<'a, F: CostView + ?Sized> LocalCheck<'a, F> {
    fn new(
        field: &'a F,
        obstacles: &'a Obstacles,
        vehicle: &VehicleParams,
        policy: &Policy,
    ) -> Self {
        Self {
            field,
            obstacles,
            limits: AttitudeLimits::of(policy),
            half_length_m: body_half_extents(vehicle).0,
            half_width_m: body_half_extents(vehicle).1,
        }
    }

    /// Counts the sample at `(x, y, ψ)`, standing for `wlen` m of route, into `v`.
    #[inline]
    fn sample(&self, v: &mut Violations, (x, y, psi): (f64, f64, f64), wlen: f64) {
        v.samples += 1;
        if self
            .obstacles
            .rect_hits(x, y, psi, self.half_length_m, self.half_width_m)
        {
            v.clearance += 1;
            v.clearance_m += wlen;
        }
        let g = self.field.geometry();
        let r = f64::from(g.resolution_m);
        let fi = ((x - g.origin_x_m) / r - 0.5).round() as i64;
        let fj = ((y - g.origin_y_m) / r - 0.5).round() as i64;
        if !g.contains(fi, fj) {
            v.inadmissible += 1;
            return;
        }
        let cell = fi as usize + fj as usize * g.width as usize;
        let hb = Heading::nearest(psi);
        if self.field.reasons(cell, hb) != 0 {
            v.inadmissible += 1;
        }
        if self.field.attitude_exceeded(cell, hb, &self.limits) {
            v.attitude += 1;
            v.attitude_m += wlen;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Direction;

    #[test]
    fn the_speed_cursor_answers_as_the_search_in_any_order() {
        // Repeated arc lengths (a gear change) and a standstill included.
        let s_m = [0.0, 0.5, 0.5, 1.25, 2.0, 2.0, 3.5];
        let v = [0.0, 1.0, 0.8, 2.0, 2.5, 0.0, 1.5];
        let samples: Vec<RouteSample> = s_m
            .iter()
            .zip(v)
            .map(|(&s, v)| RouteSample {
                x_m: s,
                y_m: 0.0,
                psi_rad: 0.0,
                dir: Direction::Forward,
                v_mps: v,
                kappa: 0.0,
                s_m: s,
            })
            .collect();
        let mut cursor = SpeedCursor {
            samples: &samples,
            next: 0,
        };
        let asked = [
            -1.0, 0.0, 0.1, 0.5, 0.5, 0.9, 1.25, 2.0, 2.0, 3.0, 3.5, 4.0, 0.7, 0.5, 2.0, 9.0,
        ];
        for s in asked {
            assert_eq!(
                cursor.at(s).to_bits(),
                speed_at(&samples, s).to_bits(),
                "s = {s}"
            );
        }
    }
}
