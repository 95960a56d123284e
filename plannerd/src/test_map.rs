//! The unit tests' small map: 30 × 16 m at 0.2 m, a gentle slope and obstruction
//! posts, and its field compiled by costd for the default vehicle and policy.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use costd::{Compiler, Method};
use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
use terrain::VehicleParams;
use terrain::{GridGeometry, MapParams, Policy, QueryField, SurfaceCatalogue, TerrainMap};

/// Cells across.
pub(crate) const W: u32 = 150;
/// Cells up.
pub(crate) const H: u32 = 80;

/// Whether cell (i, j) holds a post.
pub(crate) fn is_post(i: u32, j: u32) -> bool {
    (i % 37 == 20) && (j % 23 == 11)
}

/// The map: z = 0.01·i + 0.004·j m, posts 1.5 m high with the OBSTRUCTION flag.
pub(crate) fn map() -> TerrainMap {
    let g = GridGeometry::new(0.0, 0.0, 0.2, W, H).unwrap();
    let mut m = TerrainMap::new(g, 1, MapParams::default()).unwrap();
    let cells: Vec<MapCell> = (0..g.len())
        .map(|k| {
            let (i, j) = ((k as u32) % W, (k as u32) / W);
            let post = is_post(i, j);
            let z = 0.01 * i as f32 + 0.004 * j as f32;
            MapCell {
                z_support_m: z,
                z_upper_m: z + if post { 1.5 } else { 0.0 },
                confidence: 1.0,
                surface: 1,
                flags: cell_flags::GEOMETRY_OBSERVED
                    | cell_flags::SURFACE_OBSERVED
                    | if post { cell_flags::OBSTRUCTION } else { 0 },
                reserved: 0,
            }
        })
        .collect();
    let h = MapIncrementHeader {
        flags: increment_flags::NEW_MAP,
        patch_w: g.width,
        patch_h: g.height,
        ..m.header_template()
    };
    m.apply(&h, &cells).unwrap();
    m
}

/// The field of `map` for `vehicle` under the default policy (costd's VCTP method).
pub(crate) fn field(map: &TerrainMap, vehicle: &VehicleParams) -> QueryField {
    Compiler::new(
        vehicle,
        &Policy::default(),
        Method::Vctp,
        &SurfaceCatalogue::builtin(),
        0.2,
    )
    .unwrap()
    .full(map)
    .unwrap()
}

/// A trip: start pose (x, y, ψ) and goal (x, y), m and rad.
type Trip = ((f64, f64, f64), (f64, f64));

/// Start poses and goals of the tests' plans on [`map`].
pub(crate) const TRIPS: [Trip; 5] = [
    ((7.8, 4.6, 0.0), (27.0, 13.0)),
    ((7.8, 9.2, -0.4), (26.0, 3.0)),
    ((15.0, 2.5, 1.2), (6.0, 13.0)),
    ((22.6, 9.2, 3.1), (3.0, 4.6)),
    ((15.2, 13.8, -1.5), (22.6, 4.6)),
];

/// The routes `planner` finds for the first `n` of [`TRIPS`], with their starts.
pub(crate) fn plan_trips<F: crate::CostView + ?Sized>(
    planner: &mut crate::Planner,
    field: &F,
    obstacles: &crate::Obstacles,
    n: usize,
) -> Vec<(crate::Pose, crate::Route)> {
    let cancel = std::sync::atomic::AtomicBool::new(false);
    TRIPS
        .iter()
        .take(n)
        .filter_map(|&((x, y, psi), goal)| {
            let start = crate::Pose {
                x_m: x,
                y_m: y,
                psi_rad: psi,
            };
            let r = planner
                .plan(field, obstacles, start, goal, &cancel)
                .unwrap();
            r.route.map(|route| (start, route))
        })
        .collect()
}
