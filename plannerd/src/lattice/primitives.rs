//! Ackermann motion primitives on the grid lattice (docs/design.md §6, paper Sec. III-C).
//!
//! Per start heading: a one-cell straight (axis or diagonal) and 45° left/right turns
//! that join straight tangents (lengths a before, b after) to an arc of the turning
//! radius and end exactly on a lattice pose. Among the 5 × 5 endpoint neighbourhood
//! of the bare arc's end, the connection with the shortest added tangents a + b
//! (a, b ≥ 0) is taken. Every primitive exists forward and reverse; a reverse
//! primitive keeps the body heading and moves backwards: it traces the forward
//! geometry of the opposite heading with the body turned by π.
//!
//! All geometry is precomputed in cell offsets from the start cell's centre: K samples
//! (10 cm on straights, 5 cm on arcs) with their cell, heading bin and integration
//! weight, and the conservative swept-rectangle cell set.

use std::f64::consts::FRAC_PI_4;
use terrain::Heading;

/// Travel direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    /// Driving forwards (body heading = direction of travel).
    Forward,
    /// Driving backwards (body heading = direction of travel + π).
    Reverse,
}

impl Direction {
    /// +1 forward, −1 reverse.
    pub fn sign(self) -> i8 {
        match self {
            Direction::Forward => 1,
            Direction::Reverse => -1,
        }
    }
    /// 0 forward, 1 reverse.
    pub fn index(self) -> usize {
        match self {
            Direction::Forward => 0,
            Direction::Reverse => 1,
        }
    }
}

/// Shape of a primitive, seen in its direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// One-cell straight.
    Straight,
    /// 45° counter-clockwise turn of the path (the body heading turns +45°, in
    /// either direction of travel).
    Left,
    /// 45° clockwise turn of the path (body heading −45°).
    Right,
}

/// Parameters of primitive generation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimitiveParams {
    /// Grid resolution, m.
    pub resolution_m: f64,
    /// Turning radius of the arcs, m.
    pub turning_radius_m: f64,
    /// K sample spacing on straights, m (10 cm).
    pub straight_spacing_m: f64,
    /// K sample spacing on arcs, m (5 cm).
    pub arc_spacing_m: f64,
    /// Half body length + d_safe, m (swept rectangle, forward axis).
    pub half_length_m: f64,
    /// Half body width + d_safe, m (swept rectangle, lateral axis).
    pub half_width_m: f64,
}

/// One sample along a primitive, relative to the start cell centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimSample {
    /// Offset east, m.
    pub x_m: f64,
    /// Offset north, m.
    pub y_m: f64,
    /// Body heading, rad.
    pub psi_rad: f64,
    /// Signed path curvature, 1/m (+ left of the travel direction).
    pub kappa: f64,
    /// Arc length from the primitive start, m.
    pub s_m: f64,
    /// Nearest cell, column offset.
    pub di: i32,
    /// Nearest cell, row offset.
    pub dj: i32,
    /// Heading bin nearest the body heading.
    pub heading: Heading,
    /// Integration weight (trapezoid), m.
    pub weight_m: f64,
}

/// A precomputed motion primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Body heading at the start.
    pub start: Heading,
    /// Body heading at the end.
    pub end: Heading,
    /// Travel direction.
    pub dir: Direction,
    /// Shape in the travel direction.
    pub shape: Shape,
    /// End cell offset, columns.
    pub end_di: i32,
    /// End cell offset, rows.
    pub end_dj: i32,
    /// Tangent before the arc, m (0 for straights).
    pub tangent_in_m: f64,
    /// Tangent after the arc, m (the whole length for straights).
    pub tangent_out_m: f64,
    /// Arc length, m (0 for straights).
    pub arc_m: f64,
    /// Total length, m.
    pub length_m: f64,
    /// Samples, including both endpoints.
    pub samples: Vec<PrimSample>,
    /// Cell offsets whose centres lie in the conservatively inflated swept rectangles.
    pub swept: Vec<(i32, i32)>,
    /// The same cells as runs along rows: (row offset, first column offset, last
    /// column offset), inclusive, by row then column (the swept-rectangle check reads
    /// the obstruction bits a run at a time).
    pub swept_rows: Vec<(i32, i32, i32)>,
    /// Centre cell of the swept set's bounding disk.
    pub swept_centre: (i32, i32),
    /// Radius of that disk (distance between cell centres), m.
    pub swept_radius_m: f64,
    /// Bounding box of the cell offsets of `swept`, of the samples and of
    /// `swept_centre`: (first column, first row, last column, last row), inclusive.
    pub cells_box: (i32, i32, i32, i32),
}

/// Pose on the continuous geometry of a primitive in its direction of travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPose {
    /// Offset east, m.
    pub x_m: f64,
    /// Offset north, m.
    pub y_m: f64,
    /// Tangent (travel) heading, rad.
    pub tangent_rad: f64,
    /// Signed curvature, 1/m.
    pub kappa: f64,
}

/// Exact geometry: tangent a, arc of radius r with sign σ through 45°, tangent b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Initial travel heading, rad.
    pub psi0_rad: f64,
    /// +1 left, −1 right, 0 straight.
    pub sigma: f64,
    /// Turning radius, m.
    pub radius_m: f64,
    /// Tangent before, m.
    pub a_m: f64,
    /// Tangent after (or the straight length), m.
    pub b_m: f64,
}

impl Geometry {
    /// Arc length, m.
    pub fn arc_m(&self) -> f64 {
        if self.sigma == 0.0 {
            0.0
        } else {
            self.radius_m * FRAC_PI_4
        }
    }
    /// Total length, m.
    pub fn length_m(&self) -> f64 {
        self.a_m + self.arc_m() + self.b_m
    }

    /// Pose at arc length s ∈ [0, length].
    pub fn pose_at(&self, s: f64) -> PathPose {
        self.poser()(s)
    }

    /// [`Geometry::pose_at`] as a function of s whose parts that do not depend on s
    /// (cos and sin of the initial heading, the arc's centre) are computed once: the
    /// same operations on the same values, so the same poses to the bit.
    pub fn poser(&self) -> impl Fn(f64) -> PathPose {
        let g = *self;
        let (c0, s0) = (g.psi0_rad.cos(), g.psi0_rad.sin());
        let r = g.radius_m;
        let sg = g.sigma;
        let (ax, ay) = (g.a_m * c0, g.a_m * s0);
        let (cx, cy) = (ax - sg * r * s0, ay + sg * r * c0);
        let arc = g.arc_m();
        move |s: f64| {
            if g.sigma == 0.0 || s <= g.a_m {
                let t = s.min(g.length_m());
                return PathPose {
                    x_m: t * c0,
                    y_m: t * s0,
                    tangent_rad: g.psi0_rad,
                    kappa: 0.0,
                };
            }
            let phi = ((s - g.a_m) / r).min(FRAC_PI_4);
            let psi = g.psi0_rad + sg * phi;
            let (px, py) = (cx + sg * r * psi.sin(), cy - sg * r * psi.cos());
            if s <= g.a_m + arc {
                return PathPose {
                    x_m: px,
                    y_m: py,
                    tangent_rad: psi,
                    kappa: sg / r,
                };
            }
            let t = s - g.a_m - arc;
            PathPose {
                x_m: px + t * psi.cos(),
                y_m: py + t * psi.sin(),
                tangent_rad: psi,
                kappa: 0.0,
            }
        }
    }
}

/// The geometry of a forward primitive from travel heading `h`, in metres.
fn solve(h: Heading, shape: Shape, p: &PrimitiveParams) -> Option<(Geometry, i32, i32)> {
    let psi0 = h.psi_rad();
    let res = p.resolution_m;
    if shape == Shape::Straight {
        let (di, dj) = h.grid_step();
        let len = res * f64::from(di * di + dj * dj).sqrt();
        let g = Geometry {
            psi0_rad: psi0,
            sigma: 0.0,
            radius_m: p.turning_radius_m,
            a_m: 0.0,
            b_m: len,
        };
        return Some((g, di, dj));
    }
    let sigma = if shape == Shape::Left { 1.0 } else { -1.0 };
    let bare = Geometry {
        psi0_rad: psi0,
        sigma,
        radius_m: p.turning_radius_m,
        a_m: 0.0,
        b_m: 0.0,
    };
    let end = bare.pose_at(bare.length_m());
    let psi1 = psi0 + sigma * FRAC_PI_4;
    let (u0x, u0y, u1x, u1y) = (psi0.cos(), psi0.sin(), psi1.cos(), psi1.sin());
    let det = u0x * u1y - u0y * u1x;
    let (ci, cj) = (
        (end.x_m / res).round() as i32,
        (end.y_m / res).round() as i32,
    );
    let mut best: Option<(f64, Geometry, i32, i32)> = None;
    for dj in -2..=2 {
        for di in -2..=2 {
            let (ei, ej) = (ci + di, cj + dj);
            let rx = f64::from(ei) * res - end.x_m;
            let ry = f64::from(ej) * res - end.y_m;
            let a = (rx * u1y - ry * u1x) / det;
            let b = (u0x * ry - u0y * rx) / det;
            if a < -1e-9 || b < -1e-9 {
                continue;
            }
            let (a, b) = (a.max(0.0), b.max(0.0));
            let total = a + b;
            if best.as_ref().is_none_or(|(t, ..)| total < *t - 1e-12) {
                let g = Geometry {
                    a_m: a,
                    b_m: b,
                    ..bare
                };
                best = Some((total, g, ei, ej));
            }
        }
    }
    best.map(|(_, g, i, j)| (g, i, j))
}

fn wrap(psi: f64) -> f64 {
    psi.sin().atan2(psi.cos())
}

/// Sample arc lengths: piece boundaries plus ≤ spacing interior points.
fn sample_s(g: &Geometry, p: &PrimitiveParams) -> Vec<f64> {
    let mut s = vec![0.0];
    let mut at = 0.0;
    for (len, spacing) in [
        (g.a_m, p.straight_spacing_m),
        (g.arc_m(), p.arc_spacing_m),
        (g.b_m, p.straight_spacing_m),
    ] {
        if len <= 1e-9 {
            continue;
        }
        let n = (len / spacing - 1e-9).ceil().max(1.0) as usize;
        for k in 1..=n {
            s.push(at + len * k as f64 / n as f64);
        }
        at += len;
    }
    s
}

/// Whether a point lies in the rectangle of half extents (hl, hw) at pose (x, y, ψ)
/// (the tests' reference for [`in_rect_cs`]).
#[cfg(test)]
pub(crate) fn in_rect(px: f64, py: f64, x: f64, y: f64, psi: f64, hl: f64, hw: f64) -> bool {
    in_rect_cs(px, py, x, y, (psi.cos(), psi.sin()), hl, hw)
}

/// Whether a point lies in the rectangle of half extents (hl, hw) at pose (x, y, ψ),
/// with (cos ψ, sin ψ) given.
#[inline]
fn in_rect_cs(px: f64, py: f64, x: f64, y: f64, (c, s): (f64, f64), hl: f64, hw: f64) -> bool {
    let (dx, dy) = (px - x, py - y);
    let lx = c * dx + s * dy;
    let ly = -s * dx + c * dy;
    lx.abs() <= hl && ly.abs() <= hw
}

fn build(h: Heading, shape: Shape, dir: Direction, p: &PrimitiveParams) -> Option<Primitive> {
    // Reverse: forward geometry of the opposite travel heading, body turned by π.
    let travel = match dir {
        Direction::Forward => h,
        Direction::Reverse => h.opposite(),
    };
    let (g, end_di, end_dj) = solve(travel, shape, p)?;
    let flip = if dir == Direction::Reverse {
        std::f64::consts::PI
    } else {
        0.0
    };
    let ss = sample_s(&g, p);
    let res = p.resolution_m;
    let mut samples = Vec::with_capacity(ss.len());
    for (k, &s) in ss.iter().enumerate() {
        let q = g.pose_at(s);
        let psi = wrap(q.tangent_rad + flip);
        let lo = if k == 0 { s } else { ss[k - 1] };
        let hi = if k + 1 == ss.len() { s } else { ss[k + 1] };
        samples.push(PrimSample {
            x_m: q.x_m,
            y_m: q.y_m,
            psi_rad: psi,
            kappa: q.kappa,
            s_m: s,
            di: (q.x_m / res).round() as i32,
            dj: (q.y_m / res).round() as i32,
            heading: Heading::nearest(psi),
            weight_m: 0.5 * (hi - lo),
        });
    }
    // Conservative sweep: any body point moves at most ds + ρ·Δψ between adjacent
    // samples (ρ = half-diagonal of the expanded rectangle), so the swept union lies
    // inside the union of the sample rectangles grown by that margin.
    let rho = p.half_length_m.hypot(p.half_width_m);
    let mut margin: f64 = 0.0;
    for w in samples.windows(2) {
        let ds = w[1].s_m - w[0].s_m;
        let dpsi = wrap(w[1].psi_rad - w[0].psi_rad).abs();
        margin = margin.max(ds + rho * dpsi);
    }
    let (hl, hw) = (p.half_length_m + margin, p.half_width_m + margin);
    let reach = ((hl.hypot(hw)) / res).ceil() as i32 + 1;
    let swept = swept_cells(&samples, reach, res, (hl, hw));
    let (mut lo_i, mut hi_i, mut lo_j, mut hi_j) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    for &(i, j) in &swept {
        lo_i = lo_i.min(i);
        hi_i = hi_i.max(i);
        lo_j = lo_j.min(j);
        hi_j = hi_j.max(j);
    }
    let swept_rows = row_runs(&swept);
    let centre = ((lo_i + hi_i) / 2, (lo_j + hi_j) / 2);
    let radius = swept
        .iter()
        .map(|&(i, j)| f64::from(i - centre.0).hypot(f64::from(j - centre.1)) * res)
        .fold(0.0, f64::max);
    let end_psi = wrap(g.pose_at(g.length_m()).tangent_rad + flip);
    let cells_box = samples
        .iter()
        .map(|q| (q.di, q.dj))
        .chain(std::iter::once(centre))
        .fold((lo_i, lo_j, hi_i, hi_j), |(i0, j0, i1, j1), (i, j)| {
            (i0.min(i), j0.min(j), i1.max(i), j1.max(j))
        });
    Some(Primitive {
        start: h,
        end: Heading::nearest(end_psi),
        dir,
        shape,
        end_di,
        end_dj,
        tangent_in_m: g.a_m,
        tangent_out_m: g.b_m,
        arc_m: g.arc_m(),
        length_m: g.length_m(),
        samples,
        swept,
        swept_rows,
        swept_centre: centre,
        swept_radius_m: radius,
        cells_box,
    })
}

/// The cells (column, row offsets, sorted) whose centres lie in the rectangle of
/// half extents `hl`, `hw` at any sample, looked for within `reach` cells of each
/// sample: marked on a grid over the samples' reach boxes (each sample's
/// rectangle overlaps its neighbours' ≈ 20 times), cos and sin once per sample.
fn swept_cells(
    samples: &[PrimSample],
    reach: i32,
    res: f64,
    (hl, hw): (f64, f64),
) -> Vec<(i32, i32)> {
    if samples.is_empty() {
        return Vec::new();
    }
    let (mut i0, mut j0, mut i1, mut j1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for q in samples {
        i0 = i0.min(q.di - reach);
        j0 = j0.min(q.dj - reach);
        i1 = i1.max(q.di + reach);
        j1 = j1.max(q.dj + reach);
    }
    // Column-major (i, then j), the order of the sorted (i, j) pairs.
    let (w, h) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    let mut marked = vec![false; w * h];
    for q in samples {
        let cs = (q.psi_rad.cos(), q.psi_rad.sin());
        for dj in q.dj - reach..=q.dj + reach {
            for di in q.di - reach..=q.di + reach {
                let (px, py) = (f64::from(di) * res, f64::from(dj) * res);
                if in_rect_cs(px, py, q.x_m, q.y_m, cs, hl, hw) {
                    marked[(di - i0) as usize * h + (dj - j0) as usize] = true;
                }
            }
        }
    }
    let mut swept = Vec::with_capacity(marked.iter().filter(|&&m| m).count());
    for (k, _) in marked.iter().enumerate().filter(|(_, &m)| m) {
        swept.push((i0 + (k / h) as i32, j0 + (k % h) as i32));
    }
    swept
}

/// Cells (column, row offsets) as runs of consecutive columns within each row:
/// (row, first column, last column), by row then column.
fn row_runs(cells: &[(i32, i32)]) -> Vec<(i32, i32, i32)> {
    let mut by_row: Vec<(i32, i32)> = cells.iter().map(|&(i, j)| (j, i)).collect();
    by_row.sort_unstable();
    by_row.dedup();
    let mut runs: Vec<(i32, i32, i32)> = Vec::new();
    for (j, i) in by_row {
        match runs.last_mut() {
            Some(r) if r.0 == j && r.2 + 1 == i => r.2 = i,
            _ => runs.push((j, i, i)),
        }
    }
    runs.shrink_to_fit();
    runs
}

/// All primitives, indexed by start heading: 6 each (3 shapes × 2 directions).
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveSet {
    params: PrimitiveParams,
    by_heading: Vec<Vec<Primitive>>,
}

impl PrimitiveSet {
    /// Precomputes the set. `None` if a turn has no lattice connection (impossible
    /// for positive radius and resolution).
    pub fn new(params: PrimitiveParams) -> Option<Self> {
        let mut by_heading = Vec::with_capacity(8);
        for h in Heading::ALL {
            let mut v = Vec::with_capacity(6);
            for dir in [Direction::Forward, Direction::Reverse] {
                for shape in [Shape::Straight, Shape::Left, Shape::Right] {
                    v.push(build(h, shape, dir, &params)?);
                }
            }
            by_heading.push(v);
        }
        Some(Self { params, by_heading })
    }

    /// Generation parameters.
    pub fn params(&self) -> &PrimitiveParams {
        &self.params
    }

    /// The primitives starting at body heading `h`.
    pub fn from_heading(&self, h: Heading) -> &[Primitive] {
        &self.by_heading[h.index()]
    }

    /// Every primitive.
    pub fn iter(&self) -> impl Iterator<Item = &Primitive> {
        self.by_heading.iter().flatten()
    }

    /// Heap bytes held (samples and swept cells of every primitive).
    pub fn heap_bytes(&self) -> usize {
        self.iter()
            .map(|p| {
                p.samples.capacity() * std::mem::size_of::<PrimSample>()
                    + p.swept.capacity() * std::mem::size_of::<(i32, i32)>()
                    + p.swept_rows.capacity() * std::mem::size_of::<(i32, i32, i32)>()
            })
            .sum()
    }

    /// Body pose (x, y, ψ) at arc length `s_m` along `prim` applied at the cell
    /// centre (`cx_m`, `cy_m`), from its exact geometry (ψ unwrapped: travel + π in
    /// reverse).
    pub fn body_pose_at(
        &self,
        prim: &Primitive,
        cx_m: f64,
        cy_m: f64,
        s_m: f64,
    ) -> (f64, f64, f64) {
        self.body_poser(prim, cx_m, cy_m)(s_m)
    }

    /// [`PrimitiveSet::body_pose_at`] as a function of the arc length, the parts
    /// that do not depend on it computed once ([`Geometry::poser`]; the same poses
    /// to the bit).
    pub fn body_poser(
        &self,
        prim: &Primitive,
        cx_m: f64,
        cy_m: f64,
    ) -> impl Fn(f64) -> (f64, f64, f64) {
        let geo = self.geometry(prim);
        let flip = match prim.dir {
            Direction::Forward => 0.0,
            Direction::Reverse => std::f64::consts::PI,
        };
        let pose = geo.poser();
        move |s_m: f64| {
            let q = pose(s_m);
            (cx_m + q.x_m, cy_m + q.y_m, q.tangent_rad + flip)
        }
    }

    /// The exact travel geometry of a primitive (for fine re-sampling).
    pub fn geometry(&self, prim: &Primitive) -> Geometry {
        let travel = match prim.dir {
            Direction::Forward => prim.start,
            Direction::Reverse => prim.start.opposite(),
        };
        let sigma = match prim.shape {
            Shape::Straight => 0.0,
            Shape::Left => 1.0,
            Shape::Right => -1.0,
        };
        Geometry {
            psi0_rad: travel.psi_rad(),
            sigma,
            radius_m: self.params.turning_radius_m,
            a_m: prim.tangent_in_m,
            b_m: prim.tangent_out_m,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The definition (and the code before the marked grid): every sample's
    /// rectangle cells pushed, sorted, deduplicated.
    fn reference(
        samples: &[PrimSample],
        reach: i32,
        res: f64,
        hl: f64,
        hw: f64,
    ) -> Vec<(i32, i32)> {
        let mut swept = Vec::new();
        for q in samples {
            for dj in q.dj - reach..=q.dj + reach {
                for di in q.di - reach..=q.di + reach {
                    let (px, py) = (f64::from(di) * res, f64::from(dj) * res);
                    if in_rect(px, py, q.x_m, q.y_m, q.psi_rad, hl, hw) {
                        swept.push((di, dj));
                    }
                }
            }
        }
        swept.sort_unstable();
        swept.dedup();
        swept
    }

    proptest! {
        #[test]
        fn swept_cells_are_the_sorted_union_of_the_sample_rectangles(
            poses in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, -4.0f64..4.0), 0..12),
            res in prop::sample::select(vec![0.1f64, 0.2, 0.4]),
            hl in 0.05f64..1.5,
            hw in 0.05f64..1.0,
        ) {
            let samples: Vec<PrimSample> = poses
                .iter()
                .map(|&(x, y, psi)| PrimSample {
                    x_m: x,
                    y_m: y,
                    psi_rad: psi,
                    kappa: 0.0,
                    s_m: 0.0,
                    di: (x / res).round() as i32,
                    dj: (y / res).round() as i32,
                    heading: Heading::nearest(psi),
                    weight_m: 0.0,
                })
                .collect();
            let reach = (hl.hypot(hw) / res).ceil() as i32 + 1;
            prop_assert_eq!(
                swept_cells(&samples, reach, res, (hl, hw)),
                reference(&samples, reach, res, hl, hw)
            );
        }
    }
}
