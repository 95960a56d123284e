//! The gated local-plane fill of a small start patch (paper Sec. III-E, field-recording set-up: "missing
//! cells in a gated 3 m starting patch filled by a local plane"; its inferred mask is
//! excluded from coverage). Off by default ([`super::FusionParams::start_fill`]).

use super::bins::Bins;
use super::params::{FusionParams, StartFill};
use ipc_types::{cell_flags, MapCell};
use terrain::grid::GridGeometry;

/// Inferred heights are multiples of 1/`FILL_LATTICE` m.
const FILL_LATTICE: f64 = 1024.0;

/// A fitted plane z = z0 + gx·(x − cx) + gy·(y − cy), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Height at the patch centre, m.
    pub z0_m: f64,
    /// Gradient along x, m/m.
    pub gx: f64,
    /// Gradient along y, m/m.
    pub gy: f64,
    /// RMS residual of the fit, m.
    pub rms_m: f64,
    /// Cells fitted.
    pub cells: usize,
}

/// Cells (i, j) whose centres lie within `half_m` of (x, y) in both axes.
fn cells_within(g: &GridGeometry, x: f64, y: f64, half_m: f64) -> impl Iterator<Item = (u32, u32)> {
    let r = f64::from(g.resolution_m);
    let range = |c: f64, origin: f64, n: u32| {
        let lo = ((c - half_m - origin) / r - 0.5).ceil().max(0.0);
        let hi = ((c + half_m - origin) / r - 0.5)
            .floor()
            .min(f64::from(n) - 1.0);
        (lo as u32, hi.max(-1.0) as i64)
    };
    let (i0, i1) = range(x, g.origin_x_m, g.width);
    let (j0, j1) = range(y, g.origin_y_m, g.height);
    (i64::from(j0)..=j1).flat_map(move |j| (i64::from(i0)..=i1).map(move |i| (i as u32, j as u32)))
}

/// Least-squares plane through the observed supports in the fit window, if the
/// gate passes.
pub fn fit_plane(
    fill: &StartFill,
    p: &FusionParams,
    bins: &Bins,
    g: &GridGeometry,
) -> Option<Plane> {
    let half = 0.5 * fill.side_m + fill.fit_margin_m;
    let mut pts: Vec<(f64, f64, f64)> = Vec::new();
    for (i, j) in cells_within(g, fill.x_m, fill.y_m, half) {
        let Some(acc) = bins.get(g.index(i, j)) else {
            continue;
        };
        let cell = acc.finalize(p);
        if cell.flags & cell_flags::GEOMETRY_OBSERVED == 0 {
            continue;
        }
        let (x, y) = g.cell_center(i, j);
        pts.push((x - fill.x_m, y - fill.y_m, f64::from(cell.z_support_m)));
    }
    if pts.len() < fill.min_fit_cells.max(3) {
        return None;
    }
    // Collinear or degenerate windows (or a NaN) give no plane.
    let (a, gx, gy) = super::plane::fit(&pts, (0.0, 0.0))?;
    let n = pts.len() as f64;
    let rms = (pts
        .iter()
        .map(|&(u, v, z)| (z - (a + gx * u + gy * v)).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let slope_deg = gx.hypot(gy).atan().to_degrees();
    let plane = Plane {
        z0_m: a,
        gx,
        gy,
        rms_m: rms,
        cells: pts.len(),
    };
    (rms.is_finite() && rms <= fill.max_rms_m && slope_deg <= fill.max_slope_deg).then_some(plane)
}

/// The inferred cells of the start patch now: every patch cell without observed
/// geometry, at the fitted plane's height (none when the gate fails).
pub fn fill_start_patch(
    fill: &StartFill,
    p: &FusionParams,
    bins: &Bins,
    g: &GridGeometry,
) -> Vec<(u32, MapCell)> {
    let Some(plane) = fit_plane(fill, p, bins, g) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, j) in cells_within(g, fill.x_m, fill.y_m, 0.5 * fill.side_m) {
        let k = g.index(i, j);
        let observed = bins
            .get(k)
            .is_some_and(|a| a.finalize(p).flags & cell_flags::GEOMETRY_OBSERVED != 0);
        if observed {
            continue;
        }
        let (x, y) = g.cell_center(i, j);
        let z = plane.z0_m + plane.gx * (x - fill.x_m) + plane.gy * (y - fill.y_m);
        // On a 1/1024 m lattice: a refit moves an inferred height by 0 or by more
        // than the map's 1e-4 change tolerance, so the published fill never lags
        // the current one (increments in order = one batch, exactly).
        let z = (z * FILL_LATTICE).round() / FILL_LATTICE;
        if z.is_nan() || z.abs() > p.max_abs_z_m {
            continue; // a steep plane extrapolated out of the elevation range
        }
        let z = z as f32;
        out.push((
            k as u32,
            MapCell {
                z_support_m: z,
                z_upper_m: z,
                flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::INFERRED,
                ..MapCell::UNOBSERVED
            },
        ));
    }
    out
}

/// Merges the current fill into a batch's updates (sorted by cell): filled cells
/// take their inferred value, cells filled before but not now return to
/// unobserved unless the batch observed them. `inferred` becomes the new fill set.
pub fn merge_fill(
    updates: &mut Vec<(u32, MapCell)>,
    inferred: &mut Vec<u32>,
    filled: Vec<(u32, MapCell)>,
) {
    let now: Vec<u32> = filled.iter().map(|f| f.0).collect();
    let in_updates = |u: &[(u32, MapCell)], c: u32| u.binary_search_by_key(&c, |x| x.0).is_ok();
    let mut extra: Vec<(u32, MapCell)> = Vec::new();
    for &c in inferred.iter() {
        if now.binary_search(&c).is_err() && !in_updates(updates, c) {
            extra.push((c, MapCell::UNOBSERVED));
        }
    }
    for (c, cell) in filled {
        match updates.binary_search_by_key(&c, |x| x.0) {
            Ok(k) => updates[k].1 = cell,
            Err(_) => extra.push((c, cell)),
        }
    }
    updates.extend(extra);
    updates.sort_unstable_by_key(|u| u.0);
    *inferred = now;
}
