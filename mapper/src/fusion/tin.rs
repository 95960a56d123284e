//! Rasterising the support TIN at the cell centres (docs/design.md §12.2), in
//! bands of grid rows, the bands in parallel. Each band takes the triangles that
//! reach its rows in triangulation order, so a centre on an edge two triangles
//! share gets the first one's value whatever the thread count: the result is the
//! one a single pass over the triangles gives, bit for bit.

use super::surface::CellRect;
use rayon::prelude::*;
use terrain::GridGeometry;

/// Regions with fewer cells are rasterised in one band (threads cost more there).
pub(super) const PARALLEL_MIN_CELLS: usize = 32_768;

/// The writable support layers of the rows `region.j0..region.j1` of a grid,
/// whole rows (row-major, grid width), as `Surface` holds them.
pub(super) struct Layers<'a> {
    /// Support height at the centre, m (NaN where none yet).
    pub z_m: &'a mut [f32],
    /// Gradient along x, m/m.
    pub gx: &'a mut [f32],
    /// Gradient along y, m/m.
    pub gy: &'a mut [f32],
    /// Support confidence.
    pub confidence: &'a mut [f32],
}

/// One triangle, checked and prepared: vertices (x, y, z) m, the plane's
/// gradient, and the region's centres inside its bounding box.
struct Facet {
    a: (f64, f64, f64),
    b: (f64, f64, f64),
    c: (f64, f64, f64),
    u: (f64, f64),
    v: (f64, f64),
    det: f64,
    gradient: (f64, f64),
    cols: (u32, u32),
    rows: (u32, u32),
}

fn d2(p: (f64, f64, f64), q: (f64, f64, f64)) -> f64 {
    (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)
}

impl Facet {
    /// The triangle `v` of `pts`/`zs`, or `None` when an edge is longer than
    /// `max_edge_m`, it is degenerate or no centre of `region` is in its box.
    fn new(
        g: &GridGeometry,
        region: CellRect,
        max_edge_m: f64,
        pts: &[delaunator::Point],
        zs: &[f64],
        v: [usize; 3],
    ) -> Option<Self> {
        let [a, b, c] = v.map(|k| (pts[k].x, pts[k].y, zs[k]));
        let e2 = max_edge_m * max_edge_m;
        if d2(a, b) > e2 || d2(b, c) > e2 || d2(c, a) > e2 {
            return None;
        }
        // Plane through the three vertices: z = a.z + gx·(x − a.x) + gy·(y − a.y).
        let (ux, uy, uz) = (b.0 - a.0, b.1 - a.1, b.2 - a.2);
        let (vx, vy, vz) = (c.0 - a.0, c.1 - a.1, c.2 - a.2);
        let det = ux * vy - uy * vx;
        if det.abs() <= 1e-12 * (e2 + 1e-12) {
            return None; // degenerate (collinear)
        }
        let gx = (uz * vy - vz * uy) / det;
        let gy = (ux * vz - vx * uz) / det;
        let res = f64::from(g.resolution_m);
        let span = |lo: f64, hi: f64, origin: f64, n0: u32, n1: u32| {
            let first = ((lo - origin) / res - 0.5).ceil().max(f64::from(n0));
            let last = ((hi - origin) / res - 0.5).floor().min(f64::from(n1) - 1.0);
            (first, last)
        };
        let (xlo, xhi) = (a.0.min(b.0).min(c.0), a.0.max(b.0).max(c.0));
        let (ylo, yhi) = (a.1.min(b.1).min(c.1), a.1.max(b.1).max(c.1));
        let (i_first, i_last) = span(xlo, xhi, g.origin_x_m, region.i0, region.i1);
        let (j_first, j_last) = span(ylo, yhi, g.origin_y_m, region.j0, region.j1);
        if i_first > i_last || j_first > j_last {
            return None;
        }
        Some(Self {
            a,
            b,
            c,
            u: (ux, uy),
            v: (vx, vy),
            det,
            gradient: (gx, gy),
            cols: (i_first as u32, i_last as u32),
            rows: (j_first as u32, j_last as u32),
        })
    }

    /// Writes the plane at the centres inside the triangle (inclusive edges) of
    /// rows `rows` (intersected with its own), where no value is set yet;
    /// `layers` hold rows from `row0` on.
    fn raster(
        &self,
        g: &GridGeometry,
        max_edge_m: f64,
        rows: (u32, u32),
        row0: u32,
        layers: &mut Layers<'_>,
    ) {
        let (a, b, c) = (self.a, self.b, self.c);
        let ((ux, uy), (vx, vy), det) = (self.u, self.v, self.det);
        let (gx, gy) = self.gradient;
        let eps = 1e-9 * det.abs();
        let base = row0 as usize * g.width as usize;
        for j in self.rows.0.max(rows.0)..=self.rows.1.min(rows.1) {
            for i in self.cols.0..=self.cols.1 {
                let (x, y) = g.cell_center(i, j);
                // Barycentric coordinates (inclusive edges).
                let (px, py) = (x - a.0, y - a.1);
                let s = (px * vy - py * vx) / det;
                let t = (ux * py - uy * px) / det;
                if s < -eps || t < -eps || s + t > 1.0 + eps {
                    continue;
                }
                let k = g.index(i, j) - base;
                if layers.z_m[k].is_finite() {
                    continue; // on a shared edge: the first triangle's value (the TIN is continuous)
                }
                let z = a.2 + gx * px + gy * py;
                let near = d2((x, y, 0.0), a)
                    .min(d2((x, y, 0.0), b))
                    .min(d2((x, y, 0.0), c));
                layers.z_m[k] = z as f32;
                layers.gx[k] = gx as f32;
                layers.gy[k] = gy as f32;
                layers.confidence[k] = (1.0 - near.sqrt() / max_edge_m).clamp(0.0, 1.0) as f32;
            }
        }
    }
}

/// A triangulation: vertices (x, y) with heights `zs`, m, and index triples.
#[derive(Clone, Copy)]
pub(super) struct Tin<'a> {
    /// Vertex positions, m.
    pub pts: &'a [delaunator::Point],
    /// Vertex heights, m.
    pub zs: &'a [f64],
    /// Triangles, three vertex indices each.
    pub triangles: &'a [usize],
}

/// Rasterises the triangles of `tin` at the centres of `region` whose height is
/// still NaN in `layers` (rows `region.j0..region.j1`), skipping triangles with
/// an edge longer than `max_edge_m`; in bands of rows, in parallel, for regions
/// of [`PARALLEL_MIN_CELLS`] or more.
pub(super) fn rasterize(
    g: &GridGeometry,
    region: CellRect,
    max_edge_m: f64,
    tin: Tin<'_>,
    mut layers: Layers<'_>,
    parallel_min_cells: usize,
) {
    let _span = tracing::trace_span!("rasterize_tin").entered();
    let Tin { pts, zs, triangles } = tin;
    let facet = |t: &[usize]| Facet::new(g, region, max_edge_m, pts, zs, [t[0], t[1], t[2]]);
    let cells = (region.i1 - region.i0) as usize * (region.j1 - region.j0) as usize;
    let threads = rayon::current_num_threads();
    if cells < parallel_min_cells || threads < 2 {
        for f in triangles.chunks_exact(3).filter_map(facet) {
            f.raster(
                g,
                max_edge_m,
                (region.j0, region.j1 - 1),
                region.j0,
                &mut layers,
            );
        }
        return;
    }
    // Only the rows each triangle reaches are kept (12 bytes a triangle, not the
    // prepared facet); a band prepares its triangles again.
    let reach: Vec<Option<(u32, u32)>> = triangles
        .par_chunks_exact(3)
        .map(|t| facet(t).map(|f| f.rows))
        .collect();
    // Bands of whole rows, a few per thread for balance; each lists the
    // triangles reaching it, in triangulation order.
    let band_rows = (region.j1 - region.j0).div_ceil(threads as u32 * 4).max(1);
    let bands = (region.j1 - region.j0).div_ceil(band_rows) as usize;
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (n, rows) in reach.iter().enumerate() {
        let Some((j_first, j_last)) = *rows else {
            continue;
        };
        let first = ((j_first - region.j0) / band_rows) as usize;
        let last = ((j_last - region.j0) / band_rows) as usize;
        for list in &mut lists[first..=last] {
            list.push(n as u32);
        }
    }
    drop(reach);
    let chunk = band_rows as usize * g.width as usize;
    let Layers {
        z_m,
        gx,
        gy,
        confidence,
    } = layers;
    z_m.par_chunks_mut(chunk)
        .zip(gx.par_chunks_mut(chunk))
        .zip(gy.par_chunks_mut(chunk))
        .zip(confidence.par_chunks_mut(chunk))
        .zip(lists.par_iter())
        .enumerate()
        .for_each(|(b, ((((z_m, gx), gy), confidence), list))| {
            let row0 = region.j0 + b as u32 * band_rows;
            let rows = (row0, (row0 + band_rows).min(region.j1) - 1);
            let mut band = Layers {
                z_m,
                gx,
                gy,
                confidence,
            };
            for &n in list {
                let t = 3 * n as usize;
                if let Some(f) = facet(&triangles[t..t + 3]) {
                    f.raster(g, max_edge_m, rows, row0, &mut band);
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Support layers of `g` (NaN heights) rasterised from a jittered lattice of
    /// points (many co-circular quadruples, so shared edges and ties are common).
    fn layers_after(g: &GridGeometry, region: CellRect, parallel_min_cells: usize) -> Vec<u32> {
        let n = g.len();
        let (mut z, mut gx, mut gy, mut conf) =
            (vec![f32::NAN; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut pts = Vec::new();
        let mut zs = Vec::new();
        for k in 0..2_000u32 {
            let (a, b) = (f64::from(k % 50), f64::from(k / 50));
            let jitter = if k % 3 == 0 {
                0.0
            } else {
                f64::from(k % 7) * 0.013
            };
            pts.push(delaunator::Point {
                x: 0.4 * a + jitter,
                y: 0.4 * b,
            });
            zs.push((0.3 * a).sin() + 0.05 * b);
        }
        let tin = delaunator::triangulate(&pts);
        let rows = region.j0 as usize * g.width as usize..region.j1 as usize * g.width as usize;
        let layers = Layers {
            z_m: &mut z[rows.clone()],
            gx: &mut gx[rows.clone()],
            gy: &mut gy[rows.clone()],
            confidence: &mut conf[rows],
        };
        let tin = Tin {
            pts: &pts,
            zs: &zs,
            triangles: &tin.triangles,
        };
        rasterize(g, region, 0.9, tin, layers, parallel_min_cells);
        [z, gx, gy, conf]
            .iter()
            .flatten()
            .map(|v| v.to_bits())
            .collect()
    }

    #[test]
    fn bands_in_parallel_give_the_single_pass_bit_for_bit() {
        let g = GridGeometry::new(0.0, 0.0, 0.1, 200, 160).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        for region in [
            CellRect::all(&g),
            CellRect {
                i0: 17,
                j0: 5,
                i1: 150,
                j1: 131,
            },
        ] {
            let single = layers_after(&g, region, usize::MAX);
            let banded = pool.install(|| layers_after(&g, region, 0));
            assert_eq!(single, banded);
            let set = single[..g.len()]
                .iter()
                .filter(|b| f32::from_bits(**b).is_finite())
                .count();
            assert!(
                set > 10_000,
                "the TIN covers most of the region ({set} cells)"
            );
        }
    }
}
