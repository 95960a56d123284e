//! The per-(cell, heading) query kernel (docs/design.md §4): samples, plane fit, hard
//! constraints and the method's finite cost. A pure function of the map layers
//! read through the stencils, so the result is bit-identical whatever the
//! evaluation order or thread.

#![allow(clippy::needless_range_loop)] // parallel per-sample arrays

use crate::clearance::ObstructionTable;
use crate::method::{AttitudeTerm, SurfaceQuery};
use crate::params::CompilerParams;
use crate::simd::atan_lanes;
use crate::stencil::{
    runs_of, ClearRow, Stencils, BODY_CENTRE, CONTACTS, CONTACT_SAMPLES, PATCH, SAMPLES,
};
use crate::{CostError, Method};
use ipc_types::{reasons, CellCost, HeadingCost};
use terrain::{Heading, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Lanes of the row-block fast path of full rebuilds.
const LANES: usize = 8;

/// Fewest wanted lanes for which the row-block path is used.
const BLOCK_MIN_LANES: usize = 3;

/// Fit results of `N` lanes (the fast path's row block, or one pair).
struct FastFit<const N: usize> {
    a: [f32; N],
    b: [f32; N],
    c: [f32; N],
    rho: [f32; N],
    delta: [f32; N],
    variation: [f32; N],
    /// Pitch α = atan a, rad.
    alpha: [f32; N],
    /// Roll β = atan(b / √(1 + a²)), rad.
    beta: [f32; N],
}

impl<const N: usize> FastFit<N> {
    /// The fit of planes `(a, b, c)` with their support figures; pitch and roll are
    /// computed here, lane-wise (one vectorised atan per angle for a row block).
    #[inline(always)]
    fn new([a, b, c]: [[f32; N]; 3], rho: [f32; N], delta: [f32; N], variation: [f32; N]) -> Self {
        let mut r = [0.0f32; N];
        for l in 0..N {
            r[l] = b[l] / (1.0 + a[l] * a[l]).sqrt();
        }
        Self {
            alpha: atan_lanes(&a),
            beta: atan_lanes(&r),
            a,
            b,
            c,
            rho,
            delta,
            variation,
        }
    }

    /// Whether lane `l` had every sample observed (NaN propagates into the plane).
    #[inline(always)]
    fn usable(&self, l: usize) -> bool {
        !(self.a[l].is_nan() || self.b[l].is_nan() || self.c[l].is_nan())
    }
}

/// Marks a contact cell outside the grid.
const NO_CELL: u32 = u32::MAX;

/// Hard limits of the policy and vehicle, in the kernel's f32 units.
#[derive(Debug, Clone, Copy)]
struct Limits {
    alpha_max_rad: f32,
    beta_max_rad: f32,
    rho_max_m: f32,
    delta_max_m: f32,
}

/// Effective weights of the method (terms a method does not use are not read).
#[derive(Debug, Clone, Copy)]
struct Weights {
    w_a: f32,
    w_s: f32,
    w_u: f32,
}

/// Normalisers of the body cost (see [`crate::BodyCostParams`]).
#[derive(Debug, Clone, Copy)]
struct BodyNorm {
    weight_third: f32,
    per_m_variation: f32,
    per_rad_lateral: f32,
    per_m_interference: f32,
    clip: f32,
}

/// The compiled query of one vehicle, policy and method on one grid resolution.
#[derive(Debug, Clone)]
pub(crate) struct Kernel {
    pub stencils: Stencils,
    pub method: Method,
    /// Union over headings of the fit footprints (for methods coupling headings).
    pub fit_union: Vec<ClearRow>,
    limits: Limits,
    weights: Weights,
    body: BodyNorm,
}

/// One call of [`Kernel::eval_run`] as a value, for [`crate::simd::run`]: its
/// `call` is `#[inline(always)]`, so the whole kernel is compiled into the
/// dispatched (e.g. AVX2) function.
pub(crate) struct RunJob<'a, 'v, M> {
    kernel: &'a Kernel,
    view: &'a View<'v>,
    i0: u32,
    j: u32,
    cells: &'a mut [CellCost],
    mask_of: M,
}

impl<'a, 'v, M> RunJob<'a, 'v, M>
where
    M: Fn(usize) -> u8,
{
    /// The job of `kernel.eval_run(view, i0, j, cells, mask_of)` (the bounds here
    /// let closures passed in infer their signatures).
    pub(crate) fn new(
        kernel: &'a Kernel,
        view: &'a View<'v>,
        (i0, j): (u32, u32),
        cells: &'a mut [CellCost],
        mask_of: M,
    ) -> Self {
        Self {
            kernel,
            view,
            i0,
            j,
            cells,
            mask_of,
        }
    }
}

impl<M> pulp::NullaryFnOnce for RunJob<'_, '_, M>
where
    M: Fn(usize) -> u8,
{
    type Output = u64;

    #[inline(always)]
    fn call(self) -> u64 {
        self.kernel
            .eval_run(self.view, self.i0, self.j, self.cells, self.mask_of)
    }
}

/// The geometric result of one pair before the method's cost is applied.
#[derive(Debug, Clone, Copy, Default)]
struct Probe {
    reasons: u8,
    fitted: bool,
    /// Plane slope along body x and y.
    a: f32,
    b: f32,
    alpha: f32,
    beta: f32,
    rho: f32,
    delta: f32,
    f_dir: f32,
    /// |z̄_front − z̄_rear|, m.
    variation: f32,
    contact: [u32; CONTACTS],
}

/// A map as the kernel reads it: layers plus per-heading linear sample offsets.
pub(crate) struct View<'a> {
    z: &'a [f32],
    surface: &'a [u8],
    confidence: &'a [f32],
    obstructions: &'a ObstructionTable,
    w: usize,
    width: i64,
    height: i64,
    /// Linear index offset of each sample's lower-left bilinear corner.
    offsets: [[isize; SAMPLES]; Heading::COUNT],
    /// Linear index offset of each contact cell.
    contact_offsets: [[isize; CONTACTS]; Heading::COUNT],
}

impl<'a> View<'a> {
    pub(crate) fn new(
        kernel: &Kernel,
        map: &'a TerrainMap,
        obstructions: &'a ObstructionTable,
    ) -> Self {
        let g = map.geometry();
        let w = g.width as usize;
        let mut offsets = [[0isize; SAMPLES]; Heading::COUNT];
        let mut contact_offsets = [[0isize; CONTACTS]; Heading::COUNT];
        for (h, hs) in kernel.stencils.headings.iter().enumerate() {
            for (k, s) in hs.samples.iter().enumerate() {
                offsets[h][k] = s.dj as isize * w as isize + s.di as isize;
            }
            for (j, &(di, dj)) in hs.contact_cells.iter().enumerate() {
                contact_offsets[h][j] = dj as isize * w as isize + di as isize;
            }
        }
        Self {
            z: map.z_support(),
            surface: map.surface(),
            confidence: map.confidence(),
            obstructions,
            w,
            width: i64::from(g.width),
            height: i64::from(g.height),
            offsets,
            contact_offsets,
        }
    }

    #[inline(always)]
    fn contains(&self, i: i64, j: i64) -> bool {
        i >= 0 && j >= 0 && i < self.width && j < self.height
    }

    /// Row width of the grid.
    pub(crate) fn width(&self) -> usize {
        self.w
    }
}

/// Solves the symmetric 3 × 3 system `n q = r` by Cramer's rule; `None` when `n`
/// is (numerically) singular or the solution is not finite.
fn solve_sym3(n: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let det = det3(n);
    let scale = n.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    if det.is_nan() || det.abs() <= 1e-12 * scale * scale * scale {
        return None;
    }
    let mut q = [0.0f64; 3];
    for (c, qc) in q.iter_mut().enumerate() {
        let mut m = n;
        for row in 0..3 {
            m[row][c] = r[row];
        }
        *qc = det3(m) / det;
    }
    q.iter().all(|v| v.is_finite()).then_some(q)
}

/// `max(a, b)` as a compare-and-select (one `maxps`); NaN in `b` keeps `a`, like
/// `f32::max`, and a tie keeps `a` (so the sign of a zero is deterministic).
#[inline(always)]
fn fmax(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

#[inline(always)]
fn attitude_f(ratio: f32) -> f32 {
    let c = ratio.clamp(0.0, 1.0);
    c * c
}

impl Kernel {
    pub(crate) fn new(
        vehicle: &VehicleParams,
        policy: &Policy,
        method: Method,
        catalogue: &SurfaceCatalogue,
        resolution_m: f32,
        params: &CompilerParams,
    ) -> Result<Self, CostError> {
        policy
            .validate("compiler")
            .map_err(|e| CostError::Policy(e.to_string()))?;
        params.body.validate()?;
        let stencils = Stencils::new(vehicle, catalogue, resolution_m, params)?;
        let fit_union: Vec<(i32, i32)> = stencils
            .headings
            .iter()
            .flat_map(|h| h.fit_footprint.iter().copied())
            .collect();
        let fit_union = runs_of(&fit_union);
        let (w_s, w_u) = match method.surface() {
            SurfaceQuery::None => (0.0, 0.0),
            _ => (policy.w_s as f32, policy.w_u as f32),
        };
        let w_a = match method.attitude() {
            AttitudeTerm::None => 0.0,
            _ => policy.w_a as f32,
        };
        let b = &params.body;
        Ok(Self {
            stencils,
            method,
            fit_union,
            limits: Limits {
                alpha_max_rad: policy.pitch_max_rad() as f32,
                beta_max_rad: policy.roll_max_rad() as f32,
                rho_max_m: vehicle.rho_max_m as f32,
                delta_max_m: vehicle.delta_max_m as f32,
            },
            weights: Weights { w_a, w_s, w_u },
            body: BodyNorm {
                weight_third: (b.weight / 3.0) as f32,
                per_m_variation: (1.0 / (vehicle.body_length_m * policy.pitch_max_rad().tan()))
                    as f32,
                per_rad_lateral: (b.lateral_priority / policy.roll_max_rad()) as f32,
                per_m_interference: (1.0 / b.interference_m) as f32,
                clip: b.term_clip as f32,
            },
        })
    }

    /// Whether every sample of heading `h` at (i, j) lies inside the bilinear domain.
    #[inline(always)]
    fn interior(&self, v: &View<'_>, i: i64, j: i64, h: usize) -> bool {
        let sb = self.stencils.headings[h].sample_box;
        v.contains(i + i64::from(sb.di0), j + i64::from(sb.dj0))
            && v.contains(i + i64::from(sb.di1), j + i64::from(sb.dj1))
    }

    /// Bilinear samples of heading `h` for the `N` consecutive cells starting at
    /// linear index `base` (all interior). Unobserved cells hold NaN, which the
    /// blend propagates from any corner.
    #[inline(always)]
    fn gather<const N: usize>(
        &self,
        v: &View<'_>,
        base: usize,
        h: usize,
        z: &mut [[f32; N]; SAMPLES],
    ) {
        let hs = &self.stencils.headings[h];
        for k in 0..SAMPLES {
            let s = &hs.samples[k];
            let idx = (base as isize + v.offsets[h][k]) as usize;
            let r0 = &v.z[idx..idx + N + 1];
            let r1 = &v.z[idx + v.w..idx + v.w + N + 1];
            for l in 0..N {
                z[k][l] = s.blend(r0[l], r0[l + 1], r1[l], r1[l + 1]);
            }
        }
    }

    /// The plane fit of `N` lanes with every sample observed, using the precomputed
    /// inverse normal matrix. The same code serves one lane and a row block, so a
    /// pair gets the same bits either way. A lane with an unobserved sample has NaN
    /// plane coefficients.
    #[inline(always)]
    fn fast_fit<const N: usize>(&self, z: &[[f32; N]; SAMPLES]) -> FastFit<N> {
        let st = &self.stencils;
        let zr = z[BODY_CENTRE];
        let mut q = [[0.0f32; N]; 3];
        for k in 0..SAMPLES {
            let g = st.gain[k];
            for l in 0..N {
                let d = z[k][l] - zr[l];
                q[0][l] += g[0] * d;
                q[1][l] += g[1] * d;
                q[2][l] += g[2] * d;
            }
        }
        let mut rho = [0.0f32; N];
        let mut heights = [[0.0f32; N]; CONTACTS];
        for k in 0..CONTACT_SAMPLES {
            let [px, py] = st.body[k];
            let jc = k / PATCH;
            for l in 0..N {
                let d = z[k][l] - zr[l];
                let r = d - (q[0][l] * px + q[1][l] * py + q[2][l]);
                rho[l] = fmax(rho[l], r.abs());
                heights[jc][l] += d;
            }
        }
        let mut delta = [f32::NEG_INFINITY; N];
        for k in CONTACT_SAMPLES..SAMPLES {
            let [px, py] = st.body[k];
            for l in 0..N {
                let d = z[k][l] - zr[l] - (q[0][l] * px + q[1][l] * py + q[2][l]);
                delta[l] = fmax(delta[l], d);
            }
        }
        let mut variation = [0.0f32; N];
        if st.n_front > 0.0 && st.n_rear > 0.0 {
            for l in 0..N {
                let (mut f, mut r) = (0.0f32, 0.0f32);
                for jc in 0..CONTACTS {
                    let m = heights[jc][l] / PATCH as f32;
                    if st.front[jc] {
                        f += m;
                    }
                    if st.rear[jc] {
                        r += m;
                    }
                }
                variation[l] = (f / st.n_front - r / st.n_rear).abs();
            }
        }
        FastFit::new(q, rho, delta, variation)
    }

    /// Contacts and clearance of a pair whose samples are all inside.
    #[inline(always)]
    fn interior_probe(&self, v: &View<'_>, i: u32, j: u32, h: usize) -> Probe {
        let blocked = v.obstructions.blocked(&self.stencils.headings[h], i, j);
        Self::interior_probe_with(v, i, j, h, blocked)
    }

    /// [`Kernel::interior_probe`] with the clearance answer given.
    #[inline(always)]
    fn interior_probe_with(v: &View<'_>, i: u32, j: u32, h: usize, blocked: bool) -> Probe {
        let base = j as usize * v.w + i as usize;
        let mut p = Probe::default();
        for jc in 0..CONTACTS {
            p.contact[jc] = (base as isize + v.contact_offsets[h][jc]) as u32;
        }
        if blocked {
            p.reasons |= reasons::CLEARANCE;
        }
        p
    }

    /// Samples, fit and hard constraints of (cell (i, j), heading h).
    fn probe(&self, v: &View<'_>, i: u32, j: u32, h: usize) -> Probe {
        let st = &self.stencils;
        let hs = &st.headings[h];
        let (ii, jj) = (i64::from(i), i64::from(j));
        let base = j as usize * v.w + i as usize;
        let mut z = [f32::NAN; SAMPLES];
        if self.interior(v, ii, jj, h) {
            let mut z1 = [[f32::NAN; 1]; SAMPLES];
            self.gather::<1>(v, base, h, &mut z1);
            let mut p = self.interior_probe(v, i, j, h);
            let ff = self.fast_fit::<1>(&z1);
            if ff.usable(0) {
                self.finish(&mut p, &ff, 0);
                return p;
            }
            for k in 0..SAMPLES {
                z[k] = z1[k][0];
            }
            self.fit_general(&z, &mut p);
            return p;
        }
        let mut p = Probe::default();
        for k in 0..SAMPLES {
            let s = &hs.samples[k];
            let (i0, j0) = (ii + i64::from(s.di), jj + i64::from(s.dj));
            if v.contains(i0, j0) && v.contains(i0 + 1, j0 + 1) {
                let idx = j0 as usize * v.w + i0 as usize;
                z[k] = s.blend(v.z[idx], v.z[idx + 1], v.z[idx + v.w], v.z[idx + v.w + 1]);
            } else {
                p.reasons |= reasons::OUTSIDE;
            }
        }
        for jc in 0..CONTACTS {
            let (di, dj) = hs.contact_cells[jc];
            let (ci, cj) = (ii + i64::from(di), jj + i64::from(dj));
            p.contact[jc] = if v.contains(ci, cj) {
                (cj as usize * v.w + ci as usize) as u32
            } else {
                NO_CELL
            };
        }
        if v.obstructions.blocked(hs, i, j) {
            p.reasons |= reasons::CLEARANCE;
        }
        self.fit_general(&z, &mut p);
        p
    }

    /// Probes heading `h` of the `LANES` cells starting at (i0, j) (all in the row).
    #[inline(always)]
    fn probe_block(&self, v: &View<'_>, i0: u32, j: u32, h: usize, out: &mut [Probe; LANES]) {
        let (ii, jj) = (i64::from(i0), i64::from(j));
        if !(self.interior(v, ii, jj, h) && self.interior(v, ii + LANES as i64 - 1, jj, h)) {
            for (l, p) in out.iter_mut().enumerate() {
                *p = self.probe(v, i0 + l as u32, j, h);
            }
            return;
        }
        let base = j as usize * v.w + i0 as usize;
        let mut z = [[f32::NAN; LANES]; SAMPLES];
        self.gather::<LANES>(v, base, h, &mut z);
        let ff = self.fast_fit::<LANES>(&z);
        let blocked = v
            .obstructions
            .blocked_run::<LANES>(&self.stencils.headings[h], i0, j);
        for (l, p) in out.iter_mut().enumerate() {
            let i = i0 + l as u32;
            *p = Self::interior_probe_with(v, i, j, h, blocked[l]);
            if ff.usable(l) {
                self.finish(p, &ff, l);
            } else {
                // What `probe` does with an unusable fast fit, on the samples
                // already gathered (a lane's samples and fast fit are the same
                // bits in a block as alone): the general fit.
                let zl: [f32; SAMPLES] = std::array::from_fn(|k| z[k][l]);
                self.fit_general(&zl, p);
            }
        }
    }

    /// Weighted plane fit over the observed samples (general 3 × 3 solve) and the
    /// support checks; leaves the pair unfitted unless every contact has ≥ 3
    /// observed samples.
    fn fit_general(&self, z: &[f32; SAMPLES], p: &mut Probe) {
        let st = &self.stencils;
        for jc in 0..CONTACTS {
            let n = z[jc * PATCH..(jc + 1) * PATCH]
                .iter()
                .filter(|v| !v.is_nan())
                .count();
            if n < 3 {
                return; // unknown support: not fitted
            }
        }
        let Some(zr) = z.iter().copied().find(|v| !v.is_nan()) else {
            return;
        };
        // Normal equations N q = r of the weighted fit (N symmetric).
        let (mut sxx, mut sxy, mut sx, mut syy, mut sy, mut sw) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut rx, mut ry, mut r1) = (0.0f64, 0.0, 0.0);
        for k in 0..SAMPLES {
            if z[k].is_nan() {
                continue;
            }
            let (x, y) = (f64::from(st.body[k][0]), f64::from(st.body[k][1]));
            let w = f64::from(st.weight[k]);
            let d = w * f64::from(z[k] - zr);
            sxx += w * x * x;
            sxy += w * x * y;
            sx += w * x;
            syy += w * y * y;
            sy += w * y;
            sw += w;
            rx += d * x;
            ry += d * y;
            r1 += d;
        }
        let Some(q) = solve_sym3([[sxx, sxy, sx], [sxy, syy, sy], [sx, sy, sw]], [rx, ry, r1])
        else {
            return;
        };
        let (a, b, c) = (q[0] as f32, q[1] as f32, q[2] as f32);
        let plane = |k: usize| a * st.body[k][0] + b * st.body[k][1] + c;
        let mut rho = 0.0f32;
        let mut heights = [0.0f32; CONTACTS];
        for jc in 0..CONTACTS {
            let (mut sum, mut n) = (0.0f32, 0.0f32);
            for k in jc * PATCH..(jc + 1) * PATCH {
                if !z[k].is_nan() {
                    let d = z[k] - zr;
                    rho = fmax(rho, (d - plane(k)).abs());
                    sum += d;
                    n += 1.0;
                }
            }
            heights[jc] = sum / n;
        }
        let mut delta = f32::NEG_INFINITY;
        for k in CONTACT_SAMPLES..SAMPLES {
            if !z[k].is_nan() {
                delta = fmax(delta, z[k] - zr - plane(k));
            }
        }
        let mut variation = 0.0f32;
        if st.n_front > 0.0 && st.n_rear > 0.0 {
            let (mut f, mut r) = (0.0f32, 0.0f32);
            for jc in 0..CONTACTS {
                if st.front[jc] {
                    f += heights[jc];
                }
                if st.rear[jc] {
                    r += heights[jc];
                }
            }
            variation = (f / st.n_front - r / st.n_rear).abs();
        }
        let ff = FastFit::<1>::new([[a], [b], [c]], [rho], [delta], [variation]);
        self.finish(p, &ff, 0);
    }

    /// Attitude, F and the support reasons of lane `lane` of a fit.
    #[inline(always)]
    fn finish<const N: usize>(&self, p: &mut Probe, ff: &FastFit<N>, lane: usize) {
        let l = &self.limits;
        let (rho, delta) = (ff.rho[lane], ff.delta[lane]);
        p.fitted = true;
        p.a = ff.a[lane];
        p.b = ff.b[lane];
        p.alpha = ff.alpha[lane];
        p.beta = ff.beta[lane];
        p.rho = rho;
        // No observed body sample: no departure.
        p.delta = if delta == f32::NEG_INFINITY {
            0.0
        } else {
            delta
        };
        p.variation = ff.variation[lane];
        p.f_dir = attitude_f((p.alpha.abs() / l.alpha_max_rad).max(p.beta.abs() / l.beta_max_rad));
        if p.alpha.abs() > l.alpha_max_rad {
            p.reasons |= reasons::PITCH;
        }
        if p.beta.abs() > l.beta_max_rad {
            p.reasons |= reasons::ROLL;
        }
        if rho > l.rho_max_m {
            p.reasons |= reasons::RESIDUAL;
        }
        if p.delta > l.delta_max_m {
            p.reasons |= reasons::DEPARTURE;
        }
    }

    /// γ and c_{j,S} of a cell for wheel j (missing or uncatalogued label: γ = 0).
    #[inline(always)]
    fn label(&self, v: &View<'_>, cell: u32, wheel: usize) -> (f32, f32) {
        if cell == NO_CELL {
            return (0.0, 0.0);
        }
        let cell = cell as usize;
        let sid = v.surface[cell] as usize;
        if !self.stencils.known[sid] {
            return (0.0, 0.0);
        }
        (v.confidence[cell], self.stencils.sinkage[wheel][sid])
    }

    /// The method's cost of a probed pair, given the attitude term F.
    #[inline(always)]
    fn assemble(&self, v: &View<'_>, p: &Probe, f: f32, centre: u32) -> HeadingCost {
        let st = &self.stencils;
        let (mut t, mut u) = (0.0f32, 0.0f32);
        let surface = self.method.surface();
        let mut f = f;
        if !p.fitted {
            f = 0.0;
            if surface != SurfaceQuery::None {
                u = 1.0;
            }
        } else if surface != SurfaceQuery::None {
            for jc in 0..CONTACTS {
                let cell = if surface == SurfaceQuery::Centre {
                    centre
                } else {
                    p.contact[jc]
                };
                let (gamma, cost) = self.label(v, cell, jc);
                t += st.eta[jc] * gamma * cost;
                u += st.eta[jc] * (1.0 - gamma);
            }
        }
        let w = &self.weights;
        let mut k = 1.0 + w.w_a * f + w.w_s * t + w.w_u * u;
        if self.method.body_cost() && p.fitted {
            let bn = &self.body;
            let term = |x: f32| x.clamp(0.0, bn.clip);
            let body = term(p.variation * bn.per_m_variation)
                + term(p.beta.abs() * bn.per_rad_lateral)
                + term(p.delta.max(0.0) * bn.per_m_interference);
            k += bn.weight_third * body;
        }
        if p.reasons != 0 {
            k = f32::INFINITY;
        }
        HeadingCost {
            k,
            f,
            t,
            u,
            pitch_rad: p.alpha,
            roll_rad: p.beta,
            rho_m: p.rho,
            delta_m: p.delta,
            reasons: p.reasons,
            unknown: u8::from(!p.fitted),
            reserved: 0,
        }
    }

    /// Evaluates a run of consecutive cells of row `j` starting at column `i0`, in
    /// place: `cells[l]` is cell (i0 + l, j), `mask_of(l)` its heading mask (only
    /// those headings are written). Headings wanted by several of `LANES`
    /// consecutive cells go through the row-block fast path (same bits as single
    /// probes). Returns the number of pairs evaluated (written).
    #[inline(always)]
    pub(crate) fn eval_run(
        &self,
        v: &View<'_>,
        i0: u32,
        j: u32,
        cells: &mut [CellCost],
        mask_of: impl Fn(usize) -> u8,
    ) -> u64 {
        let coupled = self.method.couples_headings();
        let mut n = 0u64;
        let mut probes = [[Probe::default(); LANES]; Heading::COUNT];
        for (ci, chunk) in cells.chunks_mut(LANES).enumerate() {
            let bi = i0 + (ci * LANES) as u32;
            let len = chunk.len();
            let mut masks = [0u8; LANES];
            for (l, m) in masks.iter_mut().enumerate().take(len) {
                *m = if coupled {
                    0xFF
                } else {
                    mask_of(ci * LANES + l)
                };
            }
            for (h, ph) in probes.iter_mut().enumerate() {
                let bit = 1u8 << h;
                let wanted = masks.iter().filter(|&&m| m & bit != 0).count();
                // A block costs about as much as two single probes; lanes nobody wants
                // (or past the run) are computed and ignored.
                if wanted >= BLOCK_MIN_LANES && bi as usize + LANES <= v.w {
                    self.probe_block(v, bi, j, h, ph);
                } else {
                    for l in 0..len {
                        if masks[l] & bit != 0 {
                            ph[l] = self.probe(v, bi + l as u32, j, h);
                        }
                    }
                }
            }
            for (l, out) in chunk.iter_mut().enumerate() {
                n += u64::from(self.finish_cell(v, bi + l as u32, j, &probes, l, masks[l], out));
            }
        }
        n
    }

    /// The method's costs of the probed headings of `mask` of lane `lane` (all
    /// eight for methods coupling headings, whose probes must then all be present).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn finish_cell(
        &self,
        v: &View<'_>,
        i: u32,
        j: u32,
        probes: &[[Probe; LANES]; Heading::COUNT],
        lane: usize,
        mask: u8,
        out: &mut CellCost,
    ) -> u32 {
        let centre = (j as usize * v.w + i as usize) as u32;
        let l = &self.limits;
        let f_cell = match self.method.attitude() {
            AttitudeTerm::None | AttitudeTerm::Directional => None,
            // Heading 0's plane; if it is not fitted, the first fitted heading's.
            AttitudeTerm::Slope => Some(
                probes
                    .iter()
                    .map(|ph| &ph[lane])
                    .find(|p| p.fitted)
                    .map_or(0.0, |p| {
                        let theta = atan_lanes(&[(p.a * p.a + p.b * p.b).sqrt()])[0];
                        attitude_f((theta / l.alpha_max_rad).max(theta / l.beta_max_rad))
                    }),
            ),
            AttitudeTerm::Mean => {
                let (mut s, mut n) = (0.0f32, 0.0f32);
                for p in probes.iter().map(|ph| &ph[lane]).filter(|p| p.fitted) {
                    s += p.f_dir;
                    n += 1.0;
                }
                Some(if n > 0.0 { s / n } else { 0.0 })
            }
        };
        let directional = self.method.attitude() == AttitudeTerm::Directional;
        let mut n = 0;
        for (h, ph) in probes.iter().enumerate() {
            let p = &ph[lane];
            if mask & (1 << h) == 0 {
                continue;
            }
            let f = match f_cell {
                Some(f) => f,
                None if directional => p.f_dir,
                None => 0.0,
            };
            out.headings[h] = self.assemble(v, p, f, centre);
            n += 1;
        }
        n
    }
}
