//! Per-heading query stencils, precomputed once per (vehicle, grid resolution):
//! the 29 support samples (docs/design.md §4), contact cells, clearance cells and the
//! dependency footprints used by selective updates.

#![allow(clippy::needless_range_loop)] // parallel per-sample arrays

use crate::params::CompilerParams;
use crate::CostError;
use terrain::catalogue::sinkage_cost;
use terrain::{BilinearStencil, Heading, SurfaceCatalogue, VehicleParams};

/// Number of wheel contacts.
pub(crate) const CONTACTS: usize = 4;
/// Samples per contact patch (centre, ±b/2 along body x, ±b/2 along body y).
pub(crate) const PATCH: usize = 5;
/// Contact samples (first in the sample order).
pub(crate) const CONTACT_SAMPLES: usize = CONTACTS * PATCH;
/// All samples: 20 contact samples, then the 3 × 3 body grid.
pub(crate) const SAMPLES: usize = CONTACT_SAMPLES + 9;
/// Index of the body-centre sample (x = 0, y = 0).
pub(crate) const BODY_CENTRE: usize = CONTACT_SAMPLES + 4;
/// Weight of a contact sample.
const CONTACT_WEIGHT: f64 = 1.0;
/// Weight of a body sample.
const BODY_WEIGHT: f64 = 0.25;

/// One row of a clearance region: offsets (lo..=hi, dj) relative to the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ClearRow {
    /// Row offset.
    pub dj: i32,
    /// First column offset.
    pub lo: i32,
    /// Last column offset (inclusive).
    pub hi: i32,
}

/// The offsets as maximal runs of consecutive columns per row.
pub(crate) fn runs_of(points: &[(i32, i32)]) -> Vec<ClearRow> {
    let mut p: Vec<(i32, i32)> = points.iter().map(|&(di, dj)| (dj, di)).collect();
    p.sort_unstable();
    p.dedup();
    let mut runs: Vec<ClearRow> = Vec::new();
    for (dj, di) in p {
        match runs.last_mut() {
            Some(r) if r.dj == dj && r.hi + 1 == di => r.hi = di,
            _ => runs.push(ClearRow { dj, lo: di, hi: di }),
        }
    }
    runs
}

/// An inclusive rectangle of cell offsets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct OffsetBox {
    /// Smallest column offset.
    pub di0: i32,
    /// Smallest row offset.
    pub dj0: i32,
    /// Largest column offset.
    pub di1: i32,
    /// Largest row offset.
    pub dj1: i32,
}

impl OffsetBox {
    fn of(points: impl Iterator<Item = (i32, i32)>) -> Option<Self> {
        let mut b: Option<Self> = None;
        for (di, dj) in points {
            b = Some(match b {
                None => Self {
                    di0: di,
                    dj0: dj,
                    di1: di,
                    dj1: dj,
                },
                Some(b) => Self {
                    di0: b.di0.min(di),
                    dj0: b.dj0.min(dj),
                    di1: b.di1.max(di),
                    dj1: b.dj1.max(dj),
                },
            });
        }
        b
    }
}

/// The stencil of one heading.
#[derive(Debug, Clone)]
pub(crate) struct HeadingStencil {
    /// Bilinear stencils of the 29 samples at c + R(ψ_h)·p_k.
    pub samples: [BilinearStencil; SAMPLES],
    /// Cell offsets of the cells under the four contacts.
    pub contact_cells: [(i32, i32); CONTACTS],
    /// Bounding box of every cell a sample or contact reads (bilinear corners).
    pub sample_box: OffsetBox,
    /// Obstruction cells checked for clearance, row by row (contiguous per row).
    pub clearance_rows: Vec<ClearRow>,
    /// Bounding box of the clearance cells (`None`: no cell, e.g. degenerate body).
    pub clearance_box: Option<OffsetBox>,
    /// The clearance cells are exactly `clearance_box` (every row, full width).
    pub clearance_is_box: bool,
    /// Offsets of every cell whose layers the fit or surface term reads (bilinear
    /// corners of all samples, contact cells, the centre cell), duplicate-free.
    pub fit_footprint: Vec<(i32, i32)>,
    /// `fit_footprint` as row runs.
    pub fit_runs: Vec<ClearRow>,
}

/// Everything about the vehicle that does not depend on the map.
#[derive(Debug, Clone)]
pub(crate) struct Stencils {
    /// Body-frame sample offsets (p_x, p_y), m.
    pub body: [[f32; 2]; SAMPLES],
    /// Plane-fit weights ω_k.
    pub weight: [f32; SAMPLES],
    /// With all samples observed, q = Σ_k gain_k · z_k (gain_k = N⁻¹ ω_k u_k).
    pub gain: [[f32; 3]; SAMPLES],
    /// One stencil per heading bin.
    pub headings: Vec<HeadingStencil>,
    /// Load shares η_j.
    pub eta: [f32; CONTACTS],
    /// Contacts in front of (p_x > 0) and behind (p_x < 0) the body centre.
    pub front: [bool; CONTACTS],
    /// See `front`.
    pub rear: [bool; CONTACTS],
    /// Number of front contacts (as f32).
    pub n_front: f32,
    /// Number of rear contacts (as f32).
    pub n_rear: f32,
    /// Normalised sinkage cost c_{j,r} per wheel and surface ID (0 if not catalogued).
    pub sinkage: Vec<[f32; 256]>,
    /// Whether a surface ID is catalogued (uncatalogued IDs count as missing labels).
    pub known: [bool; 256],
}

impl Stencils {
    /// Precomputes the stencils of `vehicle` on a grid of `resolution_m`.
    pub(crate) fn new(
        vehicle: &VehicleParams,
        catalogue: &SurfaceCatalogue,
        resolution_m: f32,
        params: &CompilerParams,
    ) -> Result<Self, CostError> {
        // The contract's range: stencil size grows with (body / resolution)², so a
        // tiny resolution from untrusted input must not reach the stencil builder.
        let range = ipc_types::check::MIN_RESOLUTION_M..=ipc_types::check::MAX_RESOLUTION_M;
        if !(resolution_m.is_finite() && range.contains(&resolution_m)) {
            return Err(CostError::InvalidResolution(resolution_m));
        }
        vehicle.validate()?;
        crate::bounds::check_stencil(vehicle, f64::from(resolution_m))?;
        let half_b = vehicle.wheel_width_m / 2.0;
        let (hl, hw) = (vehicle.body_length_m / 2.0, vehicle.body_width_m / 2.0);
        let mut body = [[0.0f64; 2]; SAMPLES];
        let mut weight = [0.0f64; SAMPLES];
        for (j, c) in vehicle.contacts.iter().take(CONTACTS).enumerate() {
            let patch = [
                (0.0, 0.0),
                (half_b, 0.0),
                (-half_b, 0.0),
                (0.0, half_b),
                (0.0, -half_b),
            ];
            for (m, (ox, oy)) in patch.into_iter().enumerate() {
                body[j * PATCH + m] = [c.x_m + ox, c.y_m + oy];
                weight[j * PATCH + m] = CONTACT_WEIGHT;
            }
        }
        let mut k = CONTACT_SAMPLES;
        for x in [-hl, 0.0, hl] {
            for y in [-hw, 0.0, hw] {
                body[k] = [x, y];
                weight[k] = BODY_WEIGHT;
                k += 1;
            }
        }
        let gain = full_gain(&body, &weight);
        let mut headings = Vec::with_capacity(Heading::COUNT);
        for h in Heading::ALL {
            headings.push(heading_stencil(
                h,
                &body,
                vehicle,
                resolution_m,
                params.boundary_tolerance_m,
            ));
        }
        let shares = vehicle.load_shares();
        let loads = vehicle.wheel_loads_kn();
        let mut eta = [0.0f32; CONTACTS];
        let mut front = [false; CONTACTS];
        let mut rear = [false; CONTACTS];
        let mut sinkage = vec![[0.0f32; 256]; CONTACTS];
        for j in 0..CONTACTS {
            eta[j] = shares[j] as f32;
            front[j] = vehicle.contacts[j].x_m > 0.0;
            rear[j] = vehicle.contacts[j].x_m < 0.0;
            for r in 0..256usize {
                if let Some(s) = catalogue.get(r as u8) {
                    sinkage[j][r] =
                        sinkage_cost(s, loads[j], vehicle.wheel_radius_m, vehicle.wheel_width_m)
                            as f32;
                }
            }
        }
        let mut known = [false; 256];
        for (r, slot) in known.iter_mut().enumerate() {
            *slot = catalogue.get(r as u8).is_some();
        }
        Ok(Self {
            body: body.map(|[x, y]| [x as f32, y as f32]),
            weight: weight.map(|w| w as f32),
            gain,
            headings,
            eta,
            front,
            rear,
            n_front: front.iter().filter(|&&f| f).count() as f32,
            n_rear: rear.iter().filter(|&&r| r).count() as f32,
            sinkage,
            known,
        })
    }
}

/// N⁻¹ ω_k u_k for the full sample set (N = Σ ω u uᵀ, u = (p_x, p_y, 1)).
fn full_gain(body: &[[f64; 2]; SAMPLES], weight: &[f64; SAMPLES]) -> [[f32; 3]; SAMPLES] {
    let mut n = nalgebra::Matrix3::<f64>::zeros();
    for (p, &w) in body.iter().zip(weight) {
        let u = nalgebra::Vector3::new(p[0], p[1], 1.0);
        n += w * u * u.transpose();
    }
    // The contacts span a rectangle, so N is invertible for every valid vehicle;
    // a degenerate layout falls back to the general solve (gain 0 is never used
    // because `fast` is only taken when the inverse exists).
    let inv = n.try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros);
    let mut gain = [[0.0f32; 3]; SAMPLES];
    for (k, (p, &w)) in body.iter().zip(weight).enumerate() {
        let g = inv * (w * nalgebra::Vector3::new(p[0], p[1], 1.0));
        gain[k] = [g[0] as f32, g[1] as f32, g[2] as f32];
    }
    gain
}

/// Snaps values within 1e-6 of an integer (as [`BilinearStencil::from_offset`]).
fn snap(f: f64) -> f64 {
    let r = f.round();
    if (f - r).abs() < 1e-6 {
        r
    } else {
        f
    }
}

fn heading_stencil(
    h: Heading,
    body: &[[f64; 2]; SAMPLES],
    vehicle: &VehicleParams,
    res: f32,
    tol_m: f64,
) -> HeadingStencil {
    let (s, c) = h.psi_rad().sin_cos();
    let rot = |p: [f64; 2]| (c * p[0] - s * p[1], s * p[0] + c * p[1]);
    let samples = body.map(|p| {
        let (dx, dy) = rot(p);
        BilinearStencil::from_offset(dx, dy, res)
    });
    let r = f64::from(res);
    let mut contact_cells = [(0i32, 0i32); CONTACTS];
    for (j, cell) in contact_cells.iter_mut().enumerate() {
        let (dx, dy) = rot(body[j * PATCH]);
        *cell = (
            (snap(dx / r) + 0.5).floor() as i32,
            (snap(dy / r) + 0.5).floor() as i32,
        );
    }
    let mut fit_footprint: Vec<(i32, i32)> = Vec::with_capacity(4 * SAMPLES + CONTACTS + 1);
    for st in &samples {
        for (ei, ej) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            fit_footprint.push((st.di + ei, st.dj + ej));
        }
    }
    fit_footprint.extend_from_slice(&contact_cells);
    fit_footprint.push((0, 0));
    fit_footprint.sort_unstable();
    fit_footprint.dedup();
    let sample_box = OffsetBox::of(fit_footprint.iter().copied()).unwrap_or(OffsetBox {
        di0: 0,
        dj0: 0,
        di1: 0,
        dj1: 0,
    });
    // Clearance: cell centres inside the body rectangle expanded by d_safe.
    let ex = vehicle.body_length_m / 2.0 + vehicle.d_safe_m;
    let ey = vehicle.body_width_m / 2.0 + vehicle.d_safe_m;
    let reach = ((ex * ex + ey * ey).sqrt() / r).ceil() as i32 + 1;
    let mut clearance_rows = Vec::new();
    for dj in -reach..=reach {
        let mut lo = i32::MAX;
        let mut hi = i32::MIN;
        for di in -reach..=reach {
            let (dx, dy) = (f64::from(di) * r, f64::from(dj) * r);
            // Into the body frame: R(−ψ)·d.
            let (px, py) = (c * dx + s * dy, -s * dx + c * dy);
            if px.abs() <= ex + tol_m && py.abs() <= ey + tol_m {
                lo = lo.min(di);
                hi = hi.max(di);
            }
        }
        if lo <= hi {
            clearance_rows.push(ClearRow { dj, lo, hi });
        }
    }
    let clearance_box = OffsetBox::of(
        clearance_rows
            .iter()
            .flat_map(|r| [(r.lo, r.dj), (r.hi, r.dj)]),
    );
    let clearance_is_box = clearance_box.is_some_and(|b| {
        clearance_rows.len() == (b.dj1 - b.dj0 + 1) as usize
            && clearance_rows
                .iter()
                .all(|r| r.lo == b.di0 && r.hi == b.di1)
    });
    HeadingStencil {
        samples,
        contact_cells,
        sample_box,
        clearance_rows,
        clearance_box,
        clearance_is_box,
        fit_runs: runs_of(&fit_footprint),
        fit_footprint,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn stencils() -> Stencils {
        Stencils::new(
            &VehicleParams::default(),
            &SurfaceCatalogue::builtin(),
            0.2,
            &CompilerParams::default(),
        )
        .unwrap()
    }

    #[test]
    fn heading_zero_layout() {
        let s = stencils();
        let h0 = &s.headings[0];
        assert_eq!(h0.contact_cells[0], (5, 3));
        assert_eq!(h0.contact_cells[3], (-5, -3));
        // Axis-aligned rectangle 2.2 × 1.7 m half-extents: 23 columns, 17 rows... the
        // boundary (11 cells, 8.5 cells) is included where it hits a centre.
        assert_eq!(h0.clearance_rows.len(), 17);
        assert!(h0.clearance_rows.iter().all(|r| r.lo == -11 && r.hi == 11));
        // Heading 2 swaps the extents.
        let h2 = &s.headings[2];
        assert_eq!(h2.clearance_rows.len(), 23);
        assert!(h2.clearance_rows.iter().all(|r| r.lo == -8 && r.hi == 8));
        assert!(h0.clearance_is_box && h2.clearance_is_box);
        assert!(!s.headings[1].clearance_is_box);
        // The full-observation gains reproduce a plane exactly.
        let (a, b, z0) = (0.3f32, -0.2f32, 1.5f32);
        let mut q = [0.0f32; 3];
        for k in 0..SAMPLES {
            let z = a * s.body[k][0] + b * s.body[k][1] + z0;
            for m in 0..3 {
                q[m] += s.gain[k][m] * z;
            }
        }
        assert!((q[0] - a).abs() < 1e-5 && (q[1] - b).abs() < 1e-5 && (q[2] - z0).abs() < 1e-5);
        // Dry sand sinkage cost per wheel.
        assert!((s.sinkage[0][5] - 0.17).abs() < 0.005);
        assert!(!s.known[0] && s.known[5] && s.known[8] && !s.known[9]);
        // Row runs cover exactly the footprint.
        for hs in &s.headings {
            let mut from_runs: Vec<(i32, i32)> = hs
                .fit_runs
                .iter()
                .flat_map(|r| (r.lo..=r.hi).map(move |di| (di, r.dj)))
                .collect();
            from_runs.sort_unstable();
            assert_eq!(from_runs, hs.fit_footprint);
        }
    }
}
