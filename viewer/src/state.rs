//! What the view knows of the pipeline (pure: the daemon feeds it what arrives on
//! the streams and the snapshots it fetched). The map is mirrored like costd does
//! (`TerrainMap::apply`, the same stamping), the field only for the one heading
//! bin shown; the route and the pose as the newest messages say. Every change sets
//! a dirty flag; the daemon publishes what is dirty when its rate allows.

use crate::footprint::PlanarPose;
use crate::layers::HeadingLayer;
use crate::scene::{RouteView, VehicleView};
use ipc_types::check::{check_cost_update, check_increment, check_route};
use ipc_types::{
    cost_flags, increment_flags, CellCost, CostUpdateHeader, MapCell, MapIncrementHeader,
    RouteEvent, RouteHeader, RouteOutcome, RouteSample, SeqEvent, SeqTracker,
};
use terrain::{GridGeometry, Heading, MapParams, TerrainMap};

/// What changed since it was last published.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Dirty {
    /// Map layers.
    pub map: bool,
    /// The heading's K.
    pub cost: bool,
    /// The route.
    pub route: bool,
    /// The vehicle (a pose, or the route start without a pose).
    pub vehicle: bool,
    /// The obstruction layer.
    pub obstruction: bool,
}

/// Totals over the run (printed as JSON when the stage stops).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    /// Increments applied (including snapshots).
    pub increments: u64,
    /// Map snapshots applied.
    pub map_resyncs: u64,
    /// Cost updates applied (including snapshots).
    pub cost_updates: u64,
    /// Cost snapshots applied.
    pub cost_resyncs: u64,
    /// Route messages received.
    pub routes: u64,
    /// Vehicle poses received.
    pub poses: u64,
    /// Messages refused (bad header or payload).
    pub invalid: u64,
    /// Grid messages published.
    pub grids_published: u64,
    /// Scene updates published.
    pub scenes_published: u64,
}

ipc_types::counter_source!(Counters {
    increments,
    map_resyncs,
    cost_updates,
    cost_resyncs,
    routes,
    poses,
    invalid,
    grids_published,
    scenes_published,
});

/// The view's state.
#[derive(Debug)]
pub struct ViewState {
    heading: Heading,
    map: Option<TerrainMap>,
    initial_obstruction: Vec<bool>,
    map_tracker: SeqTracker,
    map_resync: bool,
    cost: Option<HeadingLayer>,
    cost_map_id: u64,
    cost_tracker: SeqTracker,
    cost_resync: bool,
    route: Option<RouteView>,
    pose: Option<VehicleView>,
    /// What changed since last published.
    pub dirty: Dirty,
    /// Totals.
    pub counters: Counters,
}

fn full_patch(h: &MapIncrementHeader) -> bool {
    h.patch_i0 == 0 && h.patch_j0 == 0 && h.patch_w == h.width && h.patch_h == h.height
}

impl ViewState {
    /// An empty view showing heading bin `heading` of the field.
    pub fn new(heading: Heading) -> Self {
        Self {
            heading,
            map: None,
            initial_obstruction: Vec::new(),
            map_tracker: SeqTracker::new(),
            map_resync: false,
            cost: None,
            cost_map_id: 0,
            cost_tracker: SeqTracker::new(),
            cost_resync: false,
            route: None,
            pose: None,
            dirty: Dirty::default(),
            counters: Counters::default(),
        }
    }

    /// The mirrored map.
    pub fn map(&self) -> Option<&TerrainMap> {
        self.map.as_ref()
    }

    /// The obstruction layer of the first map state the view saw (what is not in
    /// it counts as revealed).
    pub fn initial_obstruction(&self) -> &[bool] {
        &self.initial_obstruction
    }

    /// The heading's cost layer.
    pub fn cost(&self) -> Option<&HeadingLayer> {
        self.cost.as_ref()
    }

    /// The route shown.
    pub fn route(&self) -> Option<&RouteView> {
        self.route.as_ref()
    }

    /// Whether increments were lost and a map snapshot is needed.
    pub fn needs_map_resync(&self) -> bool {
        self.map_resync
    }

    /// Whether cost updates were lost and a cost snapshot is needed.
    pub fn needs_cost_resync(&self) -> bool {
        self.cost_resync
    }

    /// Where to draw the vehicle: the newest pose, else the start of the route
    /// shown (the goal's start pose), else nowhere.
    pub fn vehicle(&self) -> Option<VehicleView> {
        if let Some(p) = self.pose {
            return Some(p);
        }
        let first = self.route.as_ref()?.samples.first()?;
        Some(VehicleView {
            pose: PlanarPose {
                x_m: first.x_m,
                y_m: first.y_m,
                psi_rad: f64::from(first.psi_rad),
            },
            speed_mps: f64::NAN,
            source: "route start",
        })
    }

    /// Marks everything dirty (a full refresh).
    pub fn mark_all(&mut self) {
        self.dirty = Dirty {
            map: self.map.is_some(),
            cost: self.cost.is_some(),
            route: true,
            vehicle: true,
            obstruction: self.map.is_some(),
        };
    }

    fn invalid(&mut self, what: &str, e: impl std::fmt::Display) {
        self.counters.invalid += 1;
        tracing::warn!("{what} refused: {e}");
    }

    /// An increment from publisher `origin`.
    pub fn on_increment(&mut self, origin: u128, h: &MapIncrementHeader, cells: &[MapCell]) {
        if let Err(e) = check_increment(h, cells.len()) {
            self.invalid("increment", e);
            self.map_resync = true;
            return;
        }
        let new_map = h.flags & increment_flags::NEW_MAP != 0;
        match self.map_tracker.observe(origin, h.seq) {
            SeqEvent::Stale { .. } => return,
            SeqEvent::InOrder => {}
            event => {
                tracing::debug!("increment stream: {event:?}");
                if !new_map {
                    self.map_resync = true;
                    return;
                }
            }
        }
        if !new_map && (self.map.is_none() || self.map_resync) {
            self.map_resync = true;
            return;
        }
        self.apply_increment(h, cells, false);
    }

    fn apply_increment(&mut self, h: &MapIncrementHeader, cells: &[MapCell], snapshot: bool) {
        let geometry = GridGeometry::of_increment(h);
        let same_map = self
            .map
            .as_ref()
            .is_some_and(|m| m.map_id() == h.map_id && *m.geometry() == geometry);
        let mut map = match self.map.take() {
            Some(m) if h.flags & increment_flags::NEW_MAP == 0 => m,
            _ => match TerrainMap::new(geometry, h.map_id, MapParams::default()) {
                Ok(m) => m,
                Err(e) => return self.invalid("increment", e),
            },
        };
        match map.apply(h, cells) {
            Ok(changes) => {
                self.counters.increments += 1;
                if changes.reset && !(snapshot && same_map) {
                    // The first state of a map: what is an obstruction now is "known".
                    self.initial_obstruction = map.obstruction().to_vec();
                }
                self.dirty.map = true;
                if changes.reset || !changes.obstruction.is_empty() {
                    self.dirty.obstruction = true;
                }
                if changes.reset {
                    self.map_resync = false;
                }
                self.map = Some(map);
            }
            Err(e) => {
                self.map = Some(map);
                self.map_resync = true;
                self.invalid("increment", e);
            }
        }
    }

    /// A `vctp/map/snapshot` response. Returns false for "no map yet".
    pub fn on_map_snapshot(&mut self, h: &MapIncrementHeader, cells: &[MapCell]) -> bool {
        if h.seq == 0 && cells.is_empty() {
            return false;
        }
        if let Err(e) = check_increment(h, cells.len()) {
            self.invalid("map snapshot", e);
            return false;
        }
        if !full_patch(h) {
            self.invalid("map snapshot", "it does not cover the whole grid");
            return false;
        }
        let mut full = *h;
        full.flags |= increment_flags::NEW_MAP;
        self.apply_increment(&full, cells, true);
        self.map_tracker.resync_to(h.seq);
        self.map_resync = false;
        self.counters.map_resyncs += 1;
        true
    }

    fn apply_cost(&mut self, h: &CostUpdateHeader, cells: &[CellCost]) {
        let geometry = GridGeometry::of_header(h);
        let reset = h.flags & cost_flags::RESET != 0
            || h.map_id != self.cost_map_id
            || self.cost.as_ref().is_none_or(|c| c.geometry != geometry);
        if reset {
            self.cost = Some(HeadingLayer::new(self.heading, geometry));
            self.cost_map_id = h.map_id;
        }
        if let Some(layer) = self.cost.as_mut() {
            layer.apply_rect((h.rect_i0, h.rect_j0, h.rect_w), cells);
        }
        self.counters.cost_updates += 1;
        self.dirty.cost = true;
    }

    /// A cost update from publisher `origin`.
    pub fn on_cost(&mut self, origin: u128, h: &CostUpdateHeader, cells: &[CellCost]) {
        if let Err(e) = check_cost_update(h, cells.len()) {
            self.invalid("cost update", e);
            self.cost_resync = true;
            return;
        }
        let full = h.flags & cost_flags::FULL != 0;
        match self.cost_tracker.observe(origin, h.seq) {
            SeqEvent::Stale { .. } => return,
            SeqEvent::InOrder if !self.cost_resync || full => {}
            event => {
                tracing::debug!("cost stream: {event:?}");
                if !full {
                    self.cost_resync = true;
                    return;
                }
            }
        }
        // costd resynced: the field comes from `vctp/cost/snapshot` (docs/ipc.md §5.2).
        if h.flags & cost_flags::SNAPSHOT_DUE != 0 {
            self.cost_resync = true;
            return;
        }
        if !full && self.cost.is_none() {
            self.cost_resync = true;
            return;
        }
        if full {
            self.cost_resync = false;
        }
        self.apply_cost(h, cells);
    }

    /// A `vctp/cost/snapshot` response. Returns false for "no field yet".
    pub fn on_cost_snapshot(&mut self, h: &CostUpdateHeader, cells: &[CellCost]) -> bool {
        if h.map_seq == 0 && cells.is_empty() {
            return false;
        }
        if let Err(e) = check_cost_update(h, cells.len()) {
            self.invalid("cost snapshot", e);
            return false;
        }
        if h.flags & cost_flags::FULL == 0 {
            self.invalid("cost snapshot", "it is not a FULL field");
            return false;
        }
        let mut reset = *h;
        reset.flags |= cost_flags::RESET;
        self.apply_cost(&reset, cells);
        self.cost_tracker.resync_to(h.seq);
        self.cost_resync = false;
        self.counters.cost_resyncs += 1;
        true
    }

    /// A route message.
    pub fn on_route(&mut self, h: &RouteHeader, samples: &[RouteSample]) {
        if let Err(e) = check_route(h, samples.len()) {
            return self.invalid("route message", e);
        }
        self.counters.routes += 1;
        let Some(event) = RouteEvent::from_code(h.event) else {
            return self.invalid("route message", format!("unknown event {}", h.event));
        };
        let next = match event {
            RouteEvent::Planned | RouteEvent::Retained | RouteEvent::Repaired => {
                let unchanged = self.route.as_ref().is_some_and(|r| {
                    !r.withdrawn && r.goal_id == h.goal_id && r.samples == samples
                });
                if event == RouteEvent::Retained && unchanged {
                    return;
                }
                // Non-finite samples cannot be drawn (and would not be valid JSON).
                let finite = samples
                    .iter()
                    .filter(|s| s.x_m.is_finite() && s.y_m.is_finite() && s.psi_rad.is_finite())
                    .copied()
                    .collect();
                Some(RouteView {
                    event,
                    outcome: h.outcome,
                    goal_id: h.goal_id,
                    length_m: if h.length_m.is_finite() {
                        h.length_m
                    } else {
                        0.0
                    },
                    samples: finite,
                    withdrawn: false,
                })
            }
            // Keep drawing the route that was withdrawn, in red, until a repair.
            RouteEvent::Withdrawn | RouteEvent::NoContinuation => {
                self.route.take().map(|r| RouteView {
                    event,
                    outcome: h.outcome,
                    withdrawn: true,
                    ..r
                })
            }
            // The vehicle reached the goal: the route it drove stays on screen.
            RouteEvent::Arrived => self.route.take().map(|r| RouteView {
                event,
                outcome: h.outcome,
                ..r
            }),
            RouteEvent::Failed if h.outcome == RouteOutcome::Cancelled.code() => None,
            RouteEvent::Failed => self.route.take().filter(|r| r.goal_id == h.goal_id),
        };
        self.route = next;
        self.dirty.route = true;
        self.dirty.vehicle |= self.pose.is_none();
    }

    /// A vehicle pose.
    pub fn on_pose(&mut self, view: VehicleView) {
        self.counters.poses += 1;
        self.pose = Some(view);
        self.dirty.vehicle = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::{cell_flags, HeadingCost};

    const G: (u32, u32) = (4, 3);

    fn inc(
        seq: u64,
        flags: u32,
        patch: (u32, u32, u32, u32),
        obstruction: bool,
    ) -> (MapIncrementHeader, Vec<MapCell>) {
        let h = MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags,
            seq,
            map_id: 5,
            resolution_m: 0.5,
            width: G.0,
            height: G.1,
            patch_i0: patch.0,
            patch_j0: patch.1,
            patch_w: patch.2,
            patch_h: patch.3,
            ..MapIncrementHeader::default()
        };
        let mut cell = MapCell {
            z_support_m: 0.0,
            z_upper_m: 0.0,
            confidence: 1.0,
            surface: 3,
            flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
            reserved: 0,
        };
        if obstruction {
            cell.flags |= cell_flags::OBSTRUCTION;
        }
        (h, vec![cell; (patch.2 * patch.3) as usize])
    }

    fn cost(
        seq: u64,
        flags: u32,
        rect: (u32, u32, u32, u32),
        k: f32,
    ) -> (CostUpdateHeader, Vec<CellCost>) {
        let h = CostUpdateHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags,
            seq,
            map_id: 5,
            resolution_m: 0.5,
            width: G.0,
            height: G.1,
            rect_i0: rect.0,
            rect_j0: rect.1,
            rect_w: rect.2,
            rect_h: rect.3,
            map_seq: seq,
            ..CostUpdateHeader::default()
        };
        let c = CellCost {
            headings: [HeadingCost {
                k,
                ..HeadingCost::default()
            }; 8],
        };
        (h, vec![c; (rect.2 * rect.3) as usize])
    }

    #[test]
    fn increments_apply_in_order_and_a_gap_asks_for_a_snapshot() {
        let mut s = ViewState::new(Heading::new(0));
        let (h, c) = inc(1, increment_flags::NEW_MAP, (0, 0, 4, 3), false);
        s.on_increment(1, &h, &c);
        assert!(s.map().is_some() && s.dirty.map && s.dirty.obstruction);
        s.dirty = Dirty::default();
        let (h, c) = inc(2, 0, (1, 1, 1, 1), true);
        s.on_increment(1, &h, &c);
        assert!(s.dirty.obstruction, "a revealed obstruction");
        let idx = 4 + 1;
        assert!(s.map().is_some_and(|m| m.obstruction()[idx]));
        assert!(
            !s.initial_obstruction()[idx],
            "revealed after the first map"
        );
        let (h, c) = inc(4, 0, (0, 0, 1, 1), false);
        s.on_increment(1, &h, &c);
        assert!(s.needs_map_resync());
        // The snapshot of the same map keeps what counted as initial.
        let (mut h, c) = inc(4, 0, (0, 0, 4, 3), false);
        h.flags = 0;
        let mut c = c;
        c[idx].flags |= cell_flags::OBSTRUCTION;
        assert!(s.on_map_snapshot(&h, &c));
        assert!(!s.needs_map_resync());
        assert!(!s.initial_obstruction()[idx]);
        let (h, c) = inc(5, 0, (0, 0, 1, 1), false);
        s.on_increment(1, &h, &c);
        assert!(!s.needs_map_resync());
        assert_eq!(s.counters.increments, 4);
        // "No map yet" is not applied.
        let none = MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            ..MapIncrementHeader::default()
        };
        assert!(!s.on_map_snapshot(&none, &[]));
    }

    #[test]
    fn cost_updates_fill_the_heading_and_a_late_join_waits_for_a_full_field() {
        let mut s = ViewState::new(Heading::new(3));
        let (h, c) = cost(5, 0, (0, 0, 1, 1), 2.0);
        s.on_cost(1, &h, &c);
        assert!(
            s.cost().is_none() && s.needs_cost_resync(),
            "late join without a field"
        );
        let (h, c) = cost(6, cost_flags::FULL | cost_flags::RESET, (0, 0, 4, 3), 1.0);
        s.on_cost(1, &h, &c);
        assert!(!s.needs_cost_resync());
        let (h, c) = cost(7, 0, (2, 1, 1, 1), 4.0);
        s.on_cost(1, &h, &c);
        let layer = s.cost().map(|l| l.k.clone()).unwrap_or_default();
        assert_eq!(layer[4 + 2], 4.0);
        assert_eq!(layer[0], 1.0);
        let (h, c) = cost(9, 0, (0, 0, 1, 1), 3.0);
        s.on_cost(1, &h, &c);
        assert!(s.needs_cost_resync(), "gap");
        let (mut h, c) = cost(
            9,
            cost_flags::FULL | cost_flags::SNAPSHOT,
            (0, 0, 4, 3),
            8.0,
        );
        h.map_seq = 9;
        assert!(s.on_cost_snapshot(&h, &c));
        let (h, c) = cost(10, 0, (0, 0, 1, 1), 5.0);
        s.on_cost(1, &h, &c);
        assert_eq!(s.cost().map(|l| l.k[0]), Some(5.0));
        assert_eq!(s.counters.cost_resyncs, 1);
    }

    #[test]
    fn a_snapshot_due_update_asks_for_the_snapshot() {
        let mut s = ViewState::new(Heading::new(0));
        let (h, c) = cost(1, cost_flags::FULL | cost_flags::RESET, (0, 0, 4, 3), 1.0);
        s.on_cost(1, &h, &c);
        assert!(!s.needs_cost_resync());
        let (h, c) = cost(
            2,
            cost_flags::RESYNC | cost_flags::SNAPSHOT_DUE,
            (0, 0, 0, 0),
            0.0,
        );
        s.on_cost(1, &h, &c);
        assert!(s.needs_cost_resync());
    }

    fn route(
        event: RouteEvent,
        outcome: RouteOutcome,
        xs: &[f64],
    ) -> (RouteHeader, Vec<RouteSample>) {
        let samples: Vec<RouteSample> = xs
            .iter()
            .map(|&x| RouteSample {
                x_m: x,
                y_m: 1.0,
                dir: 1,
                ..RouteSample::default()
            })
            .collect();
        let h = RouteHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            event: event.code(),
            outcome: outcome.code(),
            goal_id: 1,
            resolution_m: 0.5,
            width: G.0,
            height: G.1,
            sample_count: samples.len() as u32,
            ..RouteHeader::default()
        };
        (h, samples)
    }

    #[test]
    fn withdrawn_routes_stay_red_until_repaired_and_the_vehicle_starts_at_the_route() {
        let mut s = ViewState::new(Heading::new(0));
        assert!(s.vehicle().is_none());
        let (h, r) = route(RouteEvent::Planned, RouteOutcome::Reached, &[0.5, 1.0, 1.5]);
        s.on_route(&h, &r);
        assert!(s.dirty.route && s.dirty.vehicle);
        assert_eq!(s.vehicle().map(|v| v.source), Some("route start"));
        s.dirty = Dirty::default();
        let (h, r2) = route(
            RouteEvent::Retained,
            RouteOutcome::Reached,
            &[0.5, 1.0, 1.5],
        );
        s.on_route(&h, &r2);
        assert!(!s.dirty.route, "an unchanged retained route is not resent");
        let (h, _) = route(RouteEvent::Withdrawn, RouteOutcome::NoRoute, &[]);
        s.on_route(&h, &[]);
        assert!(s
            .route()
            .is_some_and(|r| r.withdrawn && r.samples.len() == 3));
        let (h, r3) = route(RouteEvent::Repaired, RouteOutcome::Reached, &[0.5, 0.8]);
        s.on_route(&h, &r3);
        assert!(s
            .route()
            .is_some_and(|r| !r.withdrawn && r.event == RouteEvent::Repaired));
        s.on_pose(VehicleView {
            pose: PlanarPose {
                x_m: 0.7,
                y_m: 1.0,
                psi_rad: 0.0,
            },
            speed_mps: 1.0,
            source: "pose",
        });
        assert_eq!(s.vehicle().map(|v| v.source), Some("pose"));
        let (h, _) = route(RouteEvent::Failed, RouteOutcome::Cancelled, &[]);
        s.on_route(&h, &[]);
        assert!(s.route().is_none());
        assert_eq!(s.counters.routes, 5);
    }
}
