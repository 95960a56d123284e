//! Synthetic maps and fields for planner tests (independent of the cost compiler),
//! and the compiled scenario fields and default planners several tests share.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(dead_code)]

use ipc_types::{reasons, CellCost, HeadingCost};
use plannerd::Obstacles;
use terrain::QueryField;
use terrain::{GridGeometry, Heading, VehicleParams};

/// A grid of `w_m` × `h_m` metres at 0.2 m with the origin at (0, 0).
pub(crate) fn geometry(w_m: f64, h_m: f64) -> GridGeometry {
    GridGeometry::new(
        0.0,
        0.0,
        0.2,
        (w_m / 0.2).round() as u32,
        (h_m / 0.2).round() as u32,
    )
    .unwrap()
}

/// Open flat ground of 40 × 24 m for the default vehicle: no obstruction, K = 1
/// everywhere (geometry, obstruction layer, field).
pub(crate) fn open_ground() -> (GridGeometry, Obstacles, QueryField) {
    let g = geometry(40.0, 24.0);
    let o = Obstacles::new(g, vec![false; g.len()]);
    let f = field(&g, &o, &VehicleParams::default(), |_, _, _| 1.0);
    (g, o, f)
}

/// Obstruction layer: everything blocked except cells whose centre lies in one of
/// the free rectangles (x0, y0, x1, y1), m.
pub(crate) fn free_regions(g: &GridGeometry, free: &[(f64, f64, f64, f64)]) -> Vec<bool> {
    (0..g.len())
        .map(|c| {
            let (i, j) = g.cell_of(c);
            let (x, y) = g.cell_center(i, j);
            !free
                .iter()
                .any(|&(x0, y0, x1, y1)| x >= x0 && x <= x1 && y >= y0 && y <= y1)
        })
        .collect()
}

/// Obstruction layer with blocked rectangles.
pub(crate) fn blocked_regions(g: &GridGeometry, blocked: &[(f64, f64, f64, f64)]) -> Vec<bool> {
    (0..g.len())
        .map(|c| {
            let (i, j) = g.cell_of(c);
            let (x, y) = g.cell_center(i, j);
            blocked
                .iter()
                .any(|&(x0, y0, x1, y1)| x >= x0 && x <= x1 && y >= y0 && y <= y1)
        })
        .collect()
}

/// A field in the manner of costd on flat observed ground: K from `k(x, y, h)`,
/// clearance from the obstruction layer (body + d_safe at the cell centre), and
/// `outside` when a body corner leaves the domain of cell centres.
pub(crate) fn field(
    g: &GridGeometry,
    obstacles: &Obstacles,
    vehicle: &VehicleParams,
    k: impl Fn(f64, f64, Heading) -> f32,
) -> QueryField {
    let hl = 0.5 * vehicle.body_length_m + vehicle.d_safe_m;
    let hw = 0.5 * vehicle.body_width_m + vehicle.d_safe_m;
    let (bl, bw) = (0.5 * vehicle.body_length_m, 0.5 * vehicle.body_width_m);
    let r = f64::from(g.resolution_m);
    let (xmin, ymin) = (g.origin_x_m + 0.5 * r, g.origin_y_m + 0.5 * r);
    let (xmax, ymax) = (
        g.origin_x_m + (f64::from(g.width) - 0.5) * r,
        g.origin_y_m + (f64::from(g.height) - 0.5) * r,
    );
    let mut cells = vec![CellCost::default(); g.len()];
    for (c, cell) in cells.iter_mut().enumerate() {
        let (i, j) = g.cell_of(c);
        let (x, y) = g.cell_center(i, j);
        for h in Heading::ALL {
            let psi = h.psi_rad();
            let mut why = 0u8;
            if obstacles.rect_hits(x, y, psi, hl, hw) {
                why |= reasons::CLEARANCE;
            }
            for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let px = x + psi.cos() * sx * bl - psi.sin() * sy * bw;
                let py = y + psi.sin() * sx * bl + psi.cos() * sy * bw;
                if px < xmin || px > xmax || py < ymin || py > ymax {
                    why |= reasons::OUTSIDE;
                }
            }
            cell.headings[h.index()] = HeadingCost {
                k: if why == 0 { k(x, y, h) } else { f32::INFINITY },
                reasons: why,
                ..Default::default()
            };
        }
    }
    QueryField::from_cells(*g, cells).unwrap()
}

/// Cells whose field entries differ between two fields.
pub(crate) fn changed_cells(a: &QueryField, b: &QueryField) -> Vec<u32> {
    a.cells()
        .iter()
        .zip(b.cells())
        .enumerate()
        .filter(|(_, (x, y))| x != y)
        .map(|(c, _)| c as u32)
        .collect()
}

/// A terrain map on the scenario grid built from `incs` (a scenario's increments or
/// a prefix of them).
pub(crate) fn scenario_map(incs: &[terrain::Increment]) -> terrain::TerrainMap {
    let mut map = terrain::TerrainMap::new(
        terrain::scenario::geometry(),
        incs[0].header.map_id,
        terrain::MapParams::default(),
    )
    .unwrap();
    for inc in incs {
        map.apply(&inc.header, &inc.cells).unwrap();
    }
    map
}

/// costd's compiler (VCTP method, default vehicle, built-in catalogue, 0.2 m) and
/// the full field of `map` under `policy`.
pub(crate) fn compile(
    map: &terrain::TerrainMap,
    policy: &terrain::Policy,
) -> (costd::Compiler, QueryField) {
    let c = costd::Compiler::new(
        &VehicleParams::default(),
        policy,
        costd::Method::Vctp,
        &terrain::SurfaceCatalogue::builtin(),
        0.2,
    )
    .unwrap();
    let f = c.full(map).unwrap();
    (c, f)
}

/// A planner for the default vehicle under `policy` with default parameters at 0.2 m.
pub(crate) fn planner(policy: &terrain::Policy) -> plannerd::Planner {
    plannerd::Planner::new(
        VehicleParams::default(),
        policy.clone(),
        plannerd::PlannerParams::default(),
        0.2,
    )
    .unwrap()
}
