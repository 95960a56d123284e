//! The route, the vehicle footprint and the obstructions as `foxglove.SceneUpdate`
//! entities (pure: no I/O). Each goes on its own topic so that a fast-changing
//! one (the vehicle, at pose rate) does not resend the others.

use crate::footprint::{contacts, footprint, PlanarPose};
use crate::layers::FRAME;
use crate::msg::{
    ArrowPrimitive, Color, CubePrimitive, DeletionType, LinePrimitive, LineType, Point3, Pose,
    SceneEntity, SceneEntityDeletion, SceneUpdate, TextPrimitive, Timestamp, Vector3,
};
use ipc_types::{RouteEvent, RouteSample};
use terrain::{Sample, TerrainMap, VehicleParams};

/// Topic of the route entity.
pub const ROUTE_TOPIC: &str = "/vctp/scene/route";
/// Topic of the vehicle entity.
pub const VEHICLE_TOPIC: &str = "/vctp/scene/vehicle";
/// Topic of the obstruction entity.
pub const OBSTRUCTION_TOPIC: &str = "/vctp/scene/obstruction";

/// Most obstruction cells drawn as cubes; beyond, the rest are left out (the
/// `/vctp/map/obstruction` grid still shows every one) and the entity says so.
pub const MAX_OBSTRUCTION_CUBES: usize = 20_000;

/// Height above the ground at which lines are drawn, m (so the terrain grids do
/// not hide them).
const LIFT_M: f64 = 0.05;

const FORWARD: Color = Color::rgba(0.10, 0.80, 0.25, 1.0);
const REVERSE: Color = Color::rgba(1.00, 0.55, 0.00, 1.0);
const WITHDRAWN: Color = Color::rgba(0.90, 0.10, 0.10, 0.9);
const BODY: Color = Color::rgba(0.15, 0.45, 0.95, 0.45);
const OUTLINE: Color = Color::rgba(0.15, 0.45, 0.95, 1.0);
const CLEARANCE: Color = Color::rgba(0.15, 0.45, 0.95, 0.5);
const REVEALED: Color = Color::rgba(0.90, 0.10, 0.10, 0.85);
const KNOWN: Color = Color::rgba(0.45, 0.45, 0.45, 0.7);
const LABEL: Color = Color::rgba(1.0, 1.0, 1.0, 1.0);

/// Ground height under (x, y): the map's bilinear support where observed, else the
/// support of the cell under the point, else 0 m. Always finite.
pub fn ground_z(map: Option<&TerrainMap>, x_m: f64, y_m: f64) -> f64 {
    let Some(map) = map else {
        return 0.0;
    };
    if let Sample::Observed(z) = map.sample_support(x_m, y_m) {
        if z.is_finite() {
            return f64::from(z);
        }
    }
    map.geometry()
        .cell_at(x_m, y_m)
        .map(|(i, j)| map.z_support()[map.geometry().index(i, j)])
        .filter(|z| z.is_finite())
        .map_or(0.0, f64::from)
}

/// What the view shows of the route stream.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteView {
    /// The route event that produced it.
    pub event: RouteEvent,
    /// Its outcome code (docs/ipc.md §4.5).
    pub outcome: u32,
    /// The goal answered.
    pub goal_id: u64,
    /// Route length, m (of the samples shown).
    pub length_m: f64,
    /// The samples shown: the held route, or after a withdrawal the route that was
    /// withdrawn (drawn red).
    pub samples: Vec<RouteSample>,
    /// Whether the samples are a withdrawn route rather than a held one.
    pub withdrawn: bool,
}

fn deletion(id: &str, stamp: Timestamp) -> SceneUpdate {
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: stamp,
            kind: DeletionType::MatchingId,
            id: id.to_string(),
        }],
        entities: Vec::new(),
    }
}

fn label(x: f64, y: f64, z: f64, text: String) -> TextPrimitive {
    TextPrimitive {
        pose: Pose::at(x, y, z, 0.0),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: LABEL,
        text,
    }
}

fn event_name(e: RouteEvent) -> &'static str {
    match e {
        RouteEvent::Planned => "planned",
        RouteEvent::Retained => "retained",
        RouteEvent::Withdrawn => "withdrawn",
        RouteEvent::Repaired => "repaired",
        RouteEvent::NoContinuation => "no continuation",
        RouteEvent::Failed => "failed",
        RouteEvent::Arrived => "arrived",
    }
}

/// The route entity (`route`): a line strip through the samples, green forward and
/// orange in reverse (red when withdrawn), with a label at its end; a deletion when
/// there is nothing to show.
pub fn route_update(
    route: Option<&RouteView>,
    map: Option<&TerrainMap>,
    stamp: Timestamp,
) -> SceneUpdate {
    let Some(route) = route.filter(|r| !r.samples.is_empty()) else {
        return deletion("route", stamp);
    };
    let points: Vec<Point3> = route
        .samples
        .iter()
        .map(|s| Point3 {
            x: s.x_m,
            y: s.y_m,
            z: ground_z(map, s.x_m, s.y_m) + LIFT_M,
        })
        .collect();
    let colors = route
        .samples
        .iter()
        .map(|s| match (route.withdrawn, s.dir < 0) {
            (true, _) => WITHDRAWN,
            (false, true) => REVERSE,
            (false, false) => FORWARD,
        })
        .collect();
    let end = points[points.len() - 1];
    let mut e = SceneEntity::new("route", FRAME, stamp)
        .with_meta("event", event_name(route.event))
        .with_meta("outcome", route.outcome)
        .with_meta("goal_id", route.goal_id)
        .with_meta("length_m", format!("{:.2}", route.length_m))
        .with_meta("samples", route.samples.len());
    e.lines.push(LinePrimitive {
        kind: LineType::Strip,
        pose: Pose::default(),
        thickness: if route.withdrawn { 0.10 } else { 0.15 },
        scale_invariant: false,
        points,
        color: if route.withdrawn { WITHDRAWN } else { FORWARD },
        colors,
        indices: Vec::new(),
    });
    let text = if route.withdrawn {
        format!("withdrawn route, {:.1} m", route.length_m)
    } else {
        format!("{} route, {:.1} m", event_name(route.event), route.length_m)
    };
    e.texts.push(label(end.x, end.y, end.z + 1.0, text));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// Where the vehicle is drawn and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleView {
    /// The pose.
    pub pose: PlanarPose,
    /// Speed, m/s (NaN when unknown, e.g. the route's start).
    pub speed_mps: f64,
    /// Where the pose comes from (`pose` service or `route start`).
    pub source: &'static str,
}

/// Body height drawn, m (the model has no height; for the picture only).
const BODY_HEIGHT_M: f64 = 1.0;

/// The vehicle entity (`vehicle`): body outline, the safe-clearance rectangle, a
/// translucent body box, the wheel contacts and a heading arrow; a deletion when
/// there is no pose yet.
pub fn vehicle_update(
    vehicle: &VehicleParams,
    view: Option<&VehicleView>,
    map: Option<&TerrainMap>,
    stamp: Timestamp,
) -> SceneUpdate {
    let Some(view) = view else {
        return deletion("vehicle", stamp);
    };
    let p = view.pose;
    let z = ground_z(map, p.x_m, p.y_m);
    let ring = |margin: f64, color: Color, thickness: f64| LinePrimitive {
        kind: LineType::Loop,
        pose: Pose::default(),
        thickness,
        scale_invariant: false,
        points: footprint(vehicle, p, margin)
            .iter()
            .map(|&(x, y)| Point3 {
                x,
                y,
                z: ground_z(map, x, y) + LIFT_M,
            })
            .collect(),
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    };
    let mut e = SceneEntity::new("vehicle", FRAME, stamp)
        .with_meta("source", view.source)
        .with_meta("x_m", format!("{:.3}", p.x_m))
        .with_meta("y_m", format!("{:.3}", p.y_m))
        .with_meta("psi_deg", format!("{:.1}", p.psi_rad.to_degrees()));
    if view.speed_mps.is_finite() {
        e = e.with_meta("speed_mps", format!("{:.2}", view.speed_mps));
    }
    e.lines.push(ring(0.0, OUTLINE, 0.08));
    e.lines.push(ring(vehicle.d_safe_m, CLEARANCE, 0.04));
    e.cubes.push(CubePrimitive {
        pose: Pose::at(p.x_m, p.y_m, z + 0.5 * BODY_HEIGHT_M, p.psi_rad),
        size: Vector3 {
            x: vehicle.body_length_m,
            y: vehicle.body_width_m,
            z: BODY_HEIGHT_M,
        },
        color: BODY,
    });
    for (x, y) in contacts(vehicle, p) {
        e.cubes.push(CubePrimitive {
            pose: Pose::at(
                x,
                y,
                ground_z(map, x, y) + vehicle.wheel_radius_m,
                p.psi_rad,
            ),
            size: Vector3 {
                x: 2.0 * vehicle.wheel_radius_m,
                y: vehicle.wheel_width_m,
                z: 2.0 * vehicle.wheel_radius_m,
            },
            color: OUTLINE,
        });
    }
    e.arrows.push(ArrowPrimitive {
        pose: Pose::at(p.x_m, p.y_m, z + BODY_HEIGHT_M + 0.2, p.psi_rad),
        shaft_length: 0.5 * vehicle.body_length_m,
        shaft_diameter: 0.08,
        head_length: 0.35,
        head_diameter: 0.25,
        color: OUTLINE,
    });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The obstruction entity (`obstruction`): one box per stamped obstruction cell,
/// from the support up to the observed top (at least 0.3 m tall); red where the
/// cell was revealed after the view's first map (`initial` false), grey where it
/// was an obstruction from the start. At most [`MAX_OBSTRUCTION_CUBES`] boxes.
pub fn obstruction_update(
    map: Option<&TerrainMap>,
    initial: &[bool],
    stamp: Timestamp,
) -> SceneUpdate {
    let Some(map) = map else {
        return deletion("obstruction", stamp);
    };
    let g = map.geometry();
    let res = f64::from(g.resolution_m);
    let mut e = SceneEntity::new("obstruction", FRAME, stamp);
    let (mut total, mut revealed) = (0usize, 0usize);
    for (index, _) in map.obstruction().iter().enumerate().filter(|(_, &o)| o) {
        total += 1;
        let is_new = !initial.get(index).copied().unwrap_or(false);
        revealed += usize::from(is_new);
        if e.cubes.len() >= MAX_OBSTRUCTION_CUBES {
            continue;
        }
        let (i, j) = g.cell_of(index);
        let (x, y) = g.cell_center(i, j);
        let base = f64::from(map.z_support()[index]);
        let top = f64::from(map.z_upper()[index]);
        let base = if base.is_finite() { base } else { 0.0 };
        let height = if top.is_finite() {
            (top - base).max(0.3)
        } else {
            0.3
        };
        e.cubes.push(CubePrimitive {
            pose: Pose::at(x, y, base + 0.5 * height, 0.0),
            size: Vector3 {
                x: res,
                y: res,
                z: height,
            },
            color: if is_new { REVEALED } else { KNOWN },
        });
    }
    let e = e
        .with_meta("cells", total)
        .with_meta("revealed_cells", revealed)
        .with_meta("drawn", total.min(MAX_OBSTRUCTION_CUBES));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::{check::assert_valid, SCENE_UPDATE_JSON};
    use ipc_types::{cell_flags, increment_flags, MapCell, MapIncrementHeader};
    use terrain::{GridGeometry, MapParams};

    fn sample(x: f64, dir: i8) -> RouteSample {
        RouteSample {
            x_m: x,
            y_m: 1.0,
            dir,
            ..RouteSample::default()
        }
    }

    /// A 4 × 2 map at 1 m, flat at 2 m; cell 3 an obstruction with a 1.5 m top.
    fn map() -> TerrainMap {
        let g = GridGeometry::new(0.0, 0.0, 1.0, 4, 2).unwrap_or_else(|e| panic!("{e}"));
        let mut m = TerrainMap::new(g, 1, MapParams::default()).unwrap_or_else(|e| panic!("{e}"));
        let h = MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags: increment_flags::NEW_MAP,
            seq: 1,
            map_id: 1,
            resolution_m: 1.0,
            width: 4,
            height: 2,
            patch_w: 4,
            patch_h: 2,
            ..MapIncrementHeader::default()
        };
        let mut cells = vec![
            MapCell {
                z_support_m: 2.0,
                z_upper_m: 2.0,
                confidence: 1.0,
                surface: 3,
                flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
                reserved: 0,
            };
            8
        ];
        cells[3].z_upper_m = 3.5;
        cells[3].flags |= cell_flags::OBSTRUCTION;
        m.apply(&h, &cells).unwrap_or_else(|e| panic!("{e}"));
        m
    }

    #[test]
    fn the_route_is_a_strip_coloured_by_direction_and_lifted_over_the_ground() {
        let m = map();
        let view = RouteView {
            event: RouteEvent::Repaired,
            outcome: 1,
            goal_id: 9,
            length_m: 2.0,
            samples: vec![sample(0.5, 1), sample(1.5, 1), sample(2.5, -1)],
            withdrawn: false,
        };
        let u = route_update(Some(&view), Some(&m), Timestamp::from_ns(3));
        assert_eq!(u.entities.len(), 1);
        let line = &u.entities[0].lines[0];
        assert_eq!(line.kind, LineType::Strip);
        assert_eq!(line.points.len(), 3);
        assert!((line.points[1].z - (2.0 + LIFT_M)).abs() < 1e-6);
        assert_eq!(line.colors, vec![FORWARD, FORWARD, REVERSE]);
        assert!(u.entities[0].texts[0].text.starts_with("repaired"));
        assert_valid(SCENE_UPDATE_JSON, &u);
        let withdrawn = RouteView {
            withdrawn: true,
            event: RouteEvent::Withdrawn,
            ..view
        };
        let u = route_update(Some(&withdrawn), Some(&m), Timestamp::from_ns(4));
        assert!(u.entities[0].lines[0]
            .colors
            .iter()
            .all(|c| *c == WITHDRAWN));
        assert_valid(SCENE_UPDATE_JSON, &u);
        let gone = route_update(None, Some(&m), Timestamp::from_ns(5));
        assert_eq!((gone.entities.len(), gone.deletions.len()), (0, 1));
        assert_valid(SCENE_UPDATE_JSON, &gone);
    }

    #[test]
    fn the_vehicle_has_its_footprint_clearance_contacts_and_heading() {
        let v = VehicleParams::default();
        let view = VehicleView {
            pose: PlanarPose {
                x_m: 2.0,
                y_m: 1.0,
                psi_rad: 0.3,
            },
            speed_mps: 1.5,
            source: "pose",
        };
        let m = map();
        let u = vehicle_update(&v, Some(&view), Some(&m), Timestamp::default());
        let e = &u.entities[0];
        assert_eq!(e.lines.len(), 2);
        assert_eq!(e.lines[0].kind, LineType::Loop);
        assert_eq!(e.lines[0].points.len(), 4);
        let f = footprint(&v, view.pose, 0.0);
        assert!((e.lines[0].points[0].x - f[0].0).abs() < 1e-12);
        assert_eq!(e.cubes.len(), 1 + v.contacts.len());
        assert_eq!(e.arrows.len(), 1);
        assert!(e
            .metadata
            .iter()
            .any(|kv| kv.key == "speed_mps" && kv.value == "1.50"));
        assert_valid(SCENE_UPDATE_JSON, &u);
        let none = vehicle_update(&v, None, None, Timestamp::default());
        assert_eq!(none.deletions[0].id, "vehicle");
    }

    #[test]
    fn obstructions_are_boxes_red_where_revealed() {
        let m = map();
        let initial_none = vec![false; 8];
        let u = obstruction_update(Some(&m), &initial_none, Timestamp::default());
        let e = &u.entities[0];
        assert_eq!(e.cubes.len(), 1);
        let c = &e.cubes[0];
        assert_eq!((c.pose.position.x, c.pose.position.y), (3.5, 0.5));
        assert!((c.size.z - 1.5).abs() < 1e-6 && (c.pose.position.z - 2.75).abs() < 1e-6);
        assert_eq!(c.color, REVEALED);
        assert_valid(SCENE_UPDATE_JSON, &u);
        let mut initial = initial_none;
        initial[3] = true;
        let u = obstruction_update(Some(&m), &initial, Timestamp::default());
        assert_eq!(u.entities[0].cubes[0].color, KNOWN);
        assert!(u.entities[0]
            .metadata
            .iter()
            .any(|kv| kv.key == "revealed_cells" && kv.value == "0"));
    }

    #[test]
    fn ground_height_is_always_finite() {
        let m = map();
        assert!((ground_z(Some(&m), 1.0, 1.0) - 2.0).abs() < 1e-6);
        assert_eq!(ground_z(Some(&m), -50.0, 3.0), 0.0);
        assert_eq!(ground_z(None, 1.0, 1.0), 0.0);
    }
}
