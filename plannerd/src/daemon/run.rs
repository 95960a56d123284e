//! The daemon's event loop.

use super::engine::{Emission, Engine};
use super::error::DaemonError;
use super::field_mirror::{FieldChange, FieldMirror};
use super::goals::GoalSubscriber;
use super::map_mirror::MapMirror;
use super::publish::{route_header, route_samples, StreamPosition, WireMetrics};
use super::DaemonConfig;
use crate::check::Obstacles;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use ipc_types::transport::settings::{
    COST_SNAPSHOT, COST_UPDATES, LIVENESS_INTERVAL, MAP_INCREMENTS, MAP_SNAPSHOT, PLAN_ROUTES,
};
use ipc_types::transport::{
    create_node, CostSnapshotClient, CostSubscriber, IncrementSubscriber, MapSnapshotClient,
    RoutePublisher,
};
use ipc_types::{cost_flags, RouteEvent, SeqEvent};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Counters reported when the daemon stops.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DaemonStats {
    /// Cost updates applied.
    pub cost_updates: u64,
    /// Route messages published.
    pub routes_published: u64,
    /// Cost field resyncs from snapshots.
    pub cost_resyncs: u64,
    /// Map resyncs from snapshots.
    pub map_resyncs: u64,
    /// Messages rejected as invalid.
    pub rejected: u64,
    /// Dead peers noticed.
    pub dead_peers: u64,
}

struct Daemon<'c> {
    config: &'c DaemonConfig,
    field: FieldMirror,
    map: MapMirror,
    engine: Engine,
    obstacles: Option<(u64, Obstacles)>,
    want_cost_resync: bool,
    routes: RoutePublisher,
    increments: &'c IncrementSubscriber,
    cost_snap: CostSnapshotClient,
    map_snap: MapSnapshotClient,
    stats: DaemonStats,
    /// `source_sent_ns` of the cost update being processed.
    source_sent_ns: u64,
    /// Metrics of the held route, assessed when it was planned or repaired
    /// (retained messages repeat them: re-assessing on every update would cost
    /// the fine check each time).
    metrics: Option<WireMetrics>,
    /// When each snapshot was last requested (requests are rate-limited, so a
    /// missing server costs at most one timeout per liveness interval).
    last_map_request: Option<Instant>,
    last_cost_request: Option<Instant>,
}

/// Whether a request last made at `last` may be repeated now.
fn may_request(last: &mut Option<Instant>) -> bool {
    if last.is_some_and(|t| t.elapsed() < LIVENESS_INTERVAL) {
        return false;
    }
    *last = Some(Instant::now());
    true
}

impl Daemon<'_> {
    fn obstacles(&mut self) -> Option<&Obstacles> {
        let map = self.map.map()?;
        let version = self.map.obstruction_version();
        let stale = !matches!(&self.obstacles, Some((v, o)) if *v == version && o.geometry() == map.geometry());
        if stale {
            self.obstacles = Some((version, Obstacles::from_map(map)));
        }
        self.obstacles.as_ref().map(|(_, o)| o)
    }

    fn resync_map(&mut self) {
        if !may_request(&mut self.last_map_request) {
            return;
        }
        match self.map_snap.request(self.config.snapshot_timeout) {
            Ok((h, cells)) => match self.map.apply_snapshot(&h, &cells) {
                Ok(true) => {
                    self.stats.map_resyncs += 1;
                    tracing::info!("map resynced from snapshot at map_seq {}", h.seq);
                }
                Ok(false) => tracing::debug!("map snapshot: no map yet"),
                Err(e) => {
                    self.stats.rejected += 1;
                    tracing::warn!("map snapshot rejected: {e}");
                }
            },
            Err(e) => tracing::debug!("map snapshot unavailable: {e}"),
        }
    }

    /// Brings the map mirror to the field's `map_seq` (queued increments first, a
    /// snapshot if they do not suffice).
    fn align_map(&mut self) {
        let upto = self.field.map_seq();
        if !self.map.needs_resync() && !self.map.advance_to(upto) {
            // The increment may have arrived while cost updates were being handled.
            self.handle_increments();
        }
        if self.map.needs_resync() || !self.map.advance_to(upto) {
            tracing::debug!(
                "map at seq {} cannot reach the field's map_seq {upto} (resync needed: {}): snapshot",
                self.map.map_seq(),
                self.map.needs_resync()
            );
            self.resync_map();
            self.map.advance_to(upto);
        }
    }

    fn resync_cost(&mut self) {
        if !may_request(&mut self.last_cost_request) {
            return;
        }
        match self.cost_snap.request(self.config.snapshot_timeout) {
            Ok((h, cells)) => match self.field.apply_snapshot(&h, &cells) {
                Ok(Some(change)) => {
                    self.want_cost_resync = false;
                    self.stats.cost_resyncs += 1;
                    tracing::info!(
                        "cost field resynced from snapshot at cost_seq {} map_seq {}",
                        h.seq,
                        h.map_seq
                    );
                    self.source_sent_ns = 0;
                    self.after_change(change);
                }
                Ok(None) => {
                    // costd has no field yet; its first update will be a FULL one.
                    self.want_cost_resync = false;
                    self.field.forget_position();
                }
                Err(e) => {
                    self.stats.rejected += 1;
                    tracing::warn!("cost snapshot rejected: {e}");
                }
            },
            Err(e) => tracing::debug!("cost snapshot unavailable: {e}"),
        }
    }

    fn after_change(&mut self, change: FieldChange) {
        self.align_map();
        let changed = match change {
            FieldChange::Reset => {
                self.engine.reset();
                Vec::new()
            }
            FieldChange::Cells(c) => c,
        };
        self.plan_step(&changed);
    }

    fn plan_step(&mut self, changed: &[u32]) {
        if self.field.field().is_none() {
            return;
        }
        if self.obstacles().is_none() {
            tracing::debug!("no map yet: planning waits");
            return;
        }
        let (Some(field), Some((_, obstacles))) = (self.field.field(), self.obstacles.as_ref())
        else {
            return;
        };
        if field.geometry() != obstacles.geometry() {
            tracing::debug!("map and field geometries differ: planning waits for the map");
            return;
        }
        let emissions = match self.engine.step(field, obstacles, changed) {
            Ok(e) => e,
            Err(e) => {
                tracing::warn!("planning step failed: {e}");
                return;
            }
        };
        let goal_id = self.engine.goal_id();
        for e in emissions {
            self.publish(&e, goal_id);
        }
        // The withdrawal is out before the repair starts (SPEC §6).
        let (Some(field), Some((_, obstacles))) = (self.field.field(), self.obstacles.as_ref())
        else {
            return;
        };
        match self.engine.repair_due(field, obstacles) {
            Ok(Some(e)) => self.publish(&e, goal_id),
            Ok(None) => {}
            Err(e) => tracing::warn!("repair failed: {e}"),
        }
    }

    fn publish(&mut self, e: &Emission, goal_id: u64) {
        let Some(field) = self.field.field() else {
            return;
        };
        let pos = StreamPosition {
            map_id: self.field.map_id(),
            map_seq: self.field.map_seq(),
            cost_seq: self.field.cost_seq(),
            stamp_ns: self.field.stamp_ns(),
            source_sent_ns: self.source_sent_ns,
        };
        let mut header = route_header(e, field, &pos, goal_id);
        let fresh = e.event == RouteEvent::Planned || e.event == RouteEvent::Repaired;
        if let (true, Some(route), Some(map), Some((_, obstacles))) =
            (fresh, &e.route, self.map.map(), self.obstacles.as_ref())
        {
            self.metrics = self
                .engine
                .assess(route, field, map, obstacles, &self.config.catalogue)
                .map(|a| WireMetrics::from_assessment(&a));
        }
        if e.route.is_none() {
            self.metrics = None;
        } else if let Some(m) = &self.metrics {
            m.write(&mut header);
        }
        let samples = route_samples(e);
        match self.routes.publish_slice(header, &samples) {
            Ok(_) => self.stats.routes_published += 1,
            Err(err) => tracing::warn!("publishing a route failed: {err}"),
        }
    }

    fn handle_goals(&mut self, goals: &GoalSubscriber) {
        let list = match goals.take_all() {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!("{e}");
                return;
            }
        };
        let mut any = false;
        for g in list {
            if g.schema_version != ipc_types::PROTOCOL_VERSION {
                self.stats.rejected += 1;
                tracing::warn!(
                    "goal with schema_version {} rejected (expected {})",
                    g.schema_version,
                    ipc_types::PROTOCOL_VERSION
                );
                continue;
            }
            if g.flags & !ipc_types::goal_flags::ALL != 0 {
                self.stats.rejected += 1;
                tracing::warn!("goal with unknown flags {:#x} rejected", g.flags);
                continue;
            }
            if let Some((id, cancelled)) = self.engine.set_goal(&g) {
                self.source_sent_ns = 0;
                self.publish(&cancelled, id);
            }
            any = true;
        }
        if any {
            self.source_sent_ns = 0;
            self.plan_step(&[]);
        }
    }

    fn handle_increments(&mut self) {
        loop {
            match self.increments.receive() {
                Ok(Some(s)) => {
                    let origin = s.origin().value();
                    self.map.receive(origin, s.user_header(), s.payload());
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("{e}");
                    break;
                }
            }
        }
    }

    fn handle_costs(&mut self, costs: &CostSubscriber) {
        loop {
            let sample = match costs.receive() {
                Ok(Some(s)) => s,
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("{e}");
                    break;
                }
            };
            let h = *sample.user_header();
            let event = self.field.observe(sample.origin().value(), h.seq);
            let full_reset = h.flags & cost_flags::FULL != 0 && h.flags & cost_flags::RESET != 0;
            let full = h.flags & cost_flags::FULL != 0;
            let apply = match event {
                SeqEvent::Stale { .. } => false,
                // After a loss only a whole field may be applied until the resync.
                SeqEvent::InOrder if self.want_cost_resync => full,
                SeqEvent::InOrder => true,
                // A FULL|RESET update carries the whole field: no snapshot needed.
                _ if full_reset => true,
                _ => {
                    tracing::info!("cost stream {event:?}: resync from snapshot");
                    self.want_cost_resync = true;
                    false
                }
            };
            if !apply {
                continue;
            }
            match self.field.apply_update(&h, sample.payload()) {
                Ok(change) => {
                    drop(sample);
                    if full {
                        // A whole field: nothing of the past is missing any more.
                        self.want_cost_resync = false;
                    }
                    self.stats.cost_updates += 1;
                    self.source_sent_ns = h.source_sent_ns;
                    self.after_change(change);
                }
                Err(e) => {
                    self.stats.rejected += 1;
                    self.want_cost_resync = true;
                    tracing::warn!("cost update seq {} rejected: {e}", h.seq);
                }
            }
        }
        if self.want_cost_resync && costs.publisher_count() > 0 {
            self.resync_cost();
        }
    }
}

/// Runs the daemon until SIGINT/SIGTERM or `shutdown` is set. Never panics on bad
/// input: invalid messages are logged, counted and followed by a resync.
pub fn run(config: &DaemonConfig, shutdown: &AtomicBool) -> Result<DaemonStats, DaemonError> {
    let node = create_node("plannerd", config.prefix.as_deref())?;
    let increments = IncrementSubscriber::create(&node, &MAP_INCREMENTS)?;
    let costs = CostSubscriber::create(&node, &COST_UPDATES)?;
    let goals = GoalSubscriber::create(&node)?;
    let mut d = Daemon {
        config,
        field: FieldMirror::new(),
        map: MapMirror::new(),
        engine: Engine::new(
            config.vehicle.clone(),
            config.policy.clone(),
            config.planner,
        ),
        obstacles: None,
        // A late joiner learns from the history sample (seq ≠ 1) that it must resync.
        want_cost_resync: false,
        routes: RoutePublisher::create(&node, &PLAN_ROUTES)?,
        increments: &increments,
        cost_snap: CostSnapshotClient::create(&node, &COST_SNAPSHOT)?,
        map_snap: MapSnapshotClient::create(&node, &MAP_SNAPSHOT)?,
        stats: DaemonStats::default(),
        source_sent_ns: 0,
        metrics: None,
        last_map_request: None,
        last_cost_request: None,
    };
    let ws = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| DaemonError::WaitSet(format!("{e:?}")))?;
    let wserr = |e| DaemonError::WaitSet(format!("{e:?}"));
    let _g_inc = ws
        .attach_notification(d.increments.listener())
        .map_err(wserr)?;
    let _g_cost = ws.attach_notification(costs.listener()).map_err(wserr)?;
    let _g_goal = ws.attach_notification(goals.listener()).map_err(wserr)?;
    let g_tick = ws.attach_interval(LIVENESS_INTERVAL).map_err(wserr)?;
    tracing::info!("plannerd running");
    while !shutdown.load(Ordering::Relaxed) {
        let mut tick = false;
        let result = ws.wait_and_process_once(|id| {
            if id.has_event_from(&g_tick) {
                tick = true;
            }
            CallbackProgression::Continue
        });
        match result {
            Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => break,
            Ok(_) => {}
            Err(e) => return Err(DaemonError::WaitSet(format!("{e:?}"))),
        }
        for (name, summary) in [
            ("increments", d.increments.drain_events()),
            ("cost updates", costs.drain_events()),
        ] {
            match summary {
                Ok(s) if s.dead > 0 => {
                    d.stats.dead_peers += s.dead;
                    tracing::warn!("{name}: publisher died; waiting for it to return");
                }
                Ok(s) if s.created > 0 => tracing::info!("{name}: publisher (re)started"),
                Ok(_) => {}
                Err(e) => tracing::warn!("{e}"),
            }
        }
        d.handle_goals(&goals);
        d.handle_increments();
        d.handle_costs(&costs);
        if tick {
            d.increments.try_cleanup_dead_nodes();
            costs.try_cleanup_dead_nodes();
            if let Err(e) = d.routes.update_connections() {
                tracing::debug!("{e}");
            }
            if d.want_cost_resync && costs.publisher_count() > 0 {
                d.resync_cost();
            }
        }
    }
    tracing::info!("plannerd stopping: {:?}", d.stats);
    Ok(d.stats)
}
