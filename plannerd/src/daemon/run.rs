//! The daemon's event loop. Planning runs (a fresh plan, a repair) execute on a
//! worker thread while the loop keeps waiting on its WaitSet: a new goal or a
//! termination signal raises the run's cancel flag (the lattice search looks at it
//! every 256 expansions), so neither waits for a plan of up to the time budget.
//! The worker wakes the loop when it ends (a process-private socket pair on the
//! same WaitSet: no polling, no iceoryx2 service others could see). Cost updates
//! that arrive during a run are moved on each wake into a queue of the loop's own
//! (`cost_queue`: up to 32 updates beyond the subscriber's 16) and increments stay
//! queued in their subscriber; both are applied in order after the run, as if the
//! loop had blocked, so the route stream does not depend on timing. A longer
//! backlog ends in a gap and a resync from the cost snapshot (docs/ipc.md §8, the
//! plannerd paragraph).

use super::cost_queue::CostQueue;
use super::engine::{goal_problem, supersedes, Emission, Engine, Job};
use super::error::DaemonError;
use super::field_mirror::{FieldChange, FieldMirror};
use super::map_mirror::MapMirror;
use super::publish::{route_header, route_samples, write_metrics, StreamPosition};
use super::DaemonConfig;
use crate::check::Obstacles;
use crate::field::{AttitudeLimits, CompactField, CostView};
use crate::planner::Pose;
use crate::pose_watch::{PoseTransition, PoseWatch, DEFAULT_MAX_POSE_AGE_NS};
use iceoryx2::prelude::*;
use ipc_types::transport::settings::{
    COST_SNAPSHOT, COST_UPDATES, LIVENESS_INTERVAL, MAP_INCREMENTS, MAP_SNAPSHOT, PLAN_ROUTES,
};
use ipc_types::transport::{
    attach_error, create_node, create_waitset, wait_once, wakeup_pair, CostSnapshotClient,
    CostSubscriber, IncrementSubscriber, MapSnapshotClient, RoutePublisher, Wake, WakeupListener,
    WakeupNotifier,
};
use ipc_types::transport::{CountersPublisher, GoalSubscriber, PoseSubscriber};
use ipc_types::{cost_flags, GoalRequest, RouteEvent, SeqEvent};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Longest wait of the event loop while a planning run is in flight. The worker
/// wakes the loop itself when it finishes (`worker_done`, a process-private
/// wake-up socket attached to the WaitSet), and goals and signals wake it too, so
/// this is only a backstop should that notification fail; it is not a poll.
const WORKER_WAIT_BACKSTOP: Duration = LIVENESS_INTERVAL;

/// Cost updates between two returns of free pages to the kernel (and periodic memory marks, debug log).
const MEMORY_MARK_EVERY: u64 = 1000;

/// Goals kept while a planning run is in flight (older ones are dropped: only
/// the newest goal matters, and memory stays bounded).
const MAX_PENDING_GOALS: usize = 64;

/// Counters reported when the daemon stops (one JSON line, [`DaemonStats::to_json`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct DaemonStats {
    /// Goal requests accepted (new goals, re-sent goals and cancels).
    pub goals: u64,
    /// Cost updates applied.
    pub cost_updates: u64,
    /// Route messages published.
    pub routes_published: u64,
    /// Planning runs (fresh plans and repairs) executed on the worker.
    pub planning_runs: u64,
    /// Planning runs cancelled by a new goal, a cancel or a termination signal.
    pub runs_cancelled: u64,
    /// Wall time spent in planning runs, ns, total.
    pub planning_ns: u64,
    /// Cost field resyncs from snapshots.
    pub cost_resyncs: u64,
    /// Map resyncs from snapshots.
    pub map_resyncs: u64,
    /// Messages rejected as invalid (goals, cost updates, snapshots).
    pub rejected: u64,
    /// Goals refused because they name a map other than the current one (also
    /// counted in `rejected`).
    pub goals_other_map: u64,
    /// Dead peers noticed.
    pub dead_peers: u64,
    /// Vehicle poses accepted (docs/ipc.md §4.9).
    pub poses: u64,
    /// Vehicle poses refused by their checks.
    pub pose_rejected: u64,
    /// Times the current pose was lost (aged or invalid): fell back to the goal's start.
    pub pose_stale: u64,
    /// Replans because a fresh pose was off the held route.
    pub pose_replans: u64,
    /// Cost updates that blocked only the route behind the vehicle (retained).
    pub behind_blocks: u64,
    /// `Arrived` events published.
    pub arrived: u64,
    /// Retained-route judgements by the bounded check (changed stretch only).
    pub recheck_bounded: u64,
    /// Retained-route judgements by the full check.
    pub recheck_full: u64,
    /// Route segments re-checked by the bounded checks, total.
    pub recheck_segments_checked: u64,
    /// Route segments the bounded checks skipped, total.
    pub recheck_segments_skipped: u64,
}

ipc_types::counter_source!(DaemonStats {
    goals,
    cost_updates,
    routes_published,
    planning_runs,
    runs_cancelled,
    planning_ns,
    cost_resyncs,
    map_resyncs,
    rejected,
    goals_other_map,
    dead_peers,
    poses,
    pose_rejected,
    pose_stale,
    pose_replans,
    behind_blocks,
    arrived,
    recheck_bounded,
    recheck_full,
    recheck_segments_checked,
    recheck_segments_skipped,
});

impl DaemonStats {
    /// The counters as one line of JSON (printed by `plannerd` on exit).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_string())
    }
}

/// What the event loop listens to (shared by the idle wait and the wait during a
/// planning run).
struct Inbox<'c> {
    waitset: &'c WaitSet<ipc::Service>,
    goals: &'c GoalSubscriber,
    costs: &'c CostSubscriber,
    increments: &'c IncrementSubscriber,
    poses: &'c PoseSubscriber,
    /// Woken by the worker thread when a planning run ends (attached to `waitset`).
    worker_done: &'c WakeupListener,
    /// The worker's end of `worker_done`.
    worker_notifier: &'c WakeupNotifier,
    shutdown: &'c AtomicBool,
    /// Goals received while a planning run was in flight, oldest first.
    pending_goals: Vec<GoalRequest>,
    /// Cost updates taken from `costs` as they arrive (also during a planning
    /// run), answered in order by `handle_costs`.
    cost_queue: CostQueue,
    /// A termination signal arrived or `shutdown` was set.
    terminate: bool,
}

impl Inbox<'_> {
    /// Waits up to `timeout` for any event; notes termination. Drains the stream
    /// listeners' events (counting dead peers) but leaves their samples queued.
    fn wait(&mut self, timeout: Duration, stats: &mut DaemonStats) {
        match wait_once(self.waitset, timeout) {
            Ok(Wake::Terminate) => self.terminate = true,
            Ok(Wake::Events) => {}
            Err(e) => {
                tracing::error!("{e}");
                self.terminate = true;
            }
        }
        if self.shutdown.load(Ordering::Relaxed) {
            self.terminate = true;
        }
        // Whether a run finished is told by `RunEnd`'s flag; the bytes only wake.
        self.worker_done.drain();
        // Out of the 16-update buffer before it can overflow (docs/ipc.md §8).
        self.cost_queue.top_up(self.costs);
        // Pose samples stay queued (the loop takes the newest); their events are
        // drained here so the WaitSet does not wake for them again.
        match ipc_types::transport::drain_listener(
            self.poses.listener(),
            ipc_types::services::VEHICLE_POSE,
        ) {
            Ok(s) if s.dead > 0 => tracing::warn!("vehicle pose: publisher died"),
            Ok(s) if s.created > 0 => tracing::info!("vehicle pose: publisher (re)started"),
            Ok(_) => {}
            Err(e) => tracing::warn!("{e}"),
        }
        for (name, summary) in [
            ("increments", self.increments.drain_events()),
            ("cost updates", self.costs.drain_events()),
        ] {
            match summary {
                Ok(s) if s.dead > 0 => {
                    stats.dead_peers += s.dead;
                    tracing::warn!("{name}: publisher died; waiting for it to return");
                }
                Ok(s) if s.created > 0 => tracing::info!("{name}: publisher (re)started"),
                Ok(_) => {}
                Err(e) => tracing::warn!("{e}"),
            }
        }
    }

    /// Moves newly received goals to `pending_goals` (refused ones are counted and
    /// logged); whether one of them supersedes the goal `active`.
    /// `map_id` is the current field's (0: none yet): a goal naming another map is
    /// refused (docs/ipc.md §4.7), so a client of a different map cannot supersede
    /// the active goal.
    fn collect_goals(&mut self, active: Option<u64>, map_id: u64, stats: &mut DaemonStats) -> bool {
        let list = match self.goals.take_all() {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!("{e}");
                return false;
            }
        };
        let mut superseded = false;
        for g in list {
            if let Some(problem) = goal_problem(&g) {
                stats.rejected += 1;
                tracing::warn!("{problem}");
                continue;
            }
            if g.map_id != 0 && map_id != 0 && g.map_id != map_id {
                stats.rejected += 1;
                stats.goals_other_map += 1;
                tracing::debug!(
                    "goal {} for map {:#x} refused (the current map is {map_id:#x})",
                    g.goal_id,
                    g.map_id
                );
                continue;
            }
            superseded |= supersedes(active, &g);
            if self.pending_goals.len() >= MAX_PENDING_GOALS {
                self.pending_goals.remove(0);
            }
            self.pending_goals.push(g);
        }
        superseded
    }
}

/// Marks a planning run as ended and wakes the event loop, when the worker's
/// closure returns or unwinds.
struct RunEnd<'a> {
    finished: &'a AtomicBool,
    notifier: &'a WakeupNotifier,
}

impl Drop for RunEnd<'_> {
    fn drop(&mut self) {
        self.finished.store(true, Ordering::Release);
        if let Err(e) = self.notifier.notify() {
            tracing::warn!(
                "{e} (the event loop notices the run's end within {WORKER_WAIT_BACKSTOP:?})"
            );
        }
    }
}

struct Daemon<'c> {
    config: &'c DaemonConfig,
    /// The planner's compact mirror of costd's field (7 B per pair, docs/design.md §6).
    field: FieldMirror<CompactField>,
    map: MapMirror,
    engine: Engine,
    obstacles: Option<(u64, Obstacles)>,
    want_cost_resync: bool,
    /// The pending cost resync was asked for by a `SNAPSHOT_DUE` update.
    snapshot_due: bool,
    routes: RoutePublisher,
    inbox: Inbox<'c>,
    cost_snap: CostSnapshotClient,
    map_snap: MapSnapshotClient,
    stats: DaemonStats,
    /// `source_sent_ns` of the cost update being processed.
    source_sent_ns: u64,
    /// Metrics of the held route, assessed when it was planned or repaired
    /// (retained messages repeat them: re-assessing on every update would cost
    /// the fine check each time).
    metrics: Option<crate::assess::Assessment>,
    /// When each snapshot was last requested (requests are rate-limited, so a
    /// missing server costs at most one timeout per liveness interval).
    last_map_request: Option<Instant>,
    last_cost_request: Option<Instant>,
    /// Which vehicle pose is current (docs/ipc.md §4.9).
    pose_watch: PoseWatch,
}

/// What a planning pass reacts to.
enum Trigger {
    /// The field (and map) changed in these cells (empty: a new goal).
    Field(Vec<u32>),
    /// The vehicle's current pose (`None`: lost).
    Pose(Option<Pose>),
}

/// Cells (row-major, sorted) whose stamped obstruction differs between `old` and
/// `new` (same geometry).
fn obstruction_changes(old: &Obstacles, new: &Obstacles) -> Vec<u32> {
    let g = new.geometry();
    let mut out = Vec::new();
    for j in 0..i64::from(g.height) {
        for i in 0..i64::from(g.width) {
            if old.at(i, j) != new.at(i, j) {
                out.push((j * i64::from(g.width) + i) as u32);
            }
        }
    }
    out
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
    /// Copies the engine's own counts into the daemon's counters.
    fn sync_engine_counts(&mut self) {
        let counts = self.engine.counts();
        self.stats.pose_replans = counts.pose_replans;
        self.stats.behind_blocks = counts.behind_blocks;
        let rc = self.engine.recheck_counts();
        self.stats.recheck_bounded = rc.bounded;
        self.stats.recheck_full = rc.full;
        self.stats.recheck_segments_checked = rc.segments_checked;
        self.stats.recheck_segments_skipped = rc.segments_skipped;
    }

    fn obstacles(&mut self) -> Option<&Obstacles> {
        let map = self.map.map()?;
        let version = self.map.obstruction_version();
        let stale = !matches!(&self.obstacles, Some((v, o)) if *v == version && o.geometry() == map.geometry());
        if stale {
            let fresh = Obstacles::from_map(map);
            match &self.obstacles {
                Some((_, old)) if old.geometry() == fresh.geometry() => {
                    self.engine
                        .note_obstruction_changes(&obstruction_changes(old, &fresh));
                }
                // A first or re-shaped layer: the field was reset with it, but the
                // next judgement is a full check in any case.
                _ => self.engine.forget_checks(),
            }
            self.obstacles = Some((version, fresh));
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
        // The compact mirror is built from the response in shared memory: no
        // 72 MB copy of a 250k-cell field on the heap.
        let field = &mut self.field;
        let answer = self
            .cost_snap
            .request_with(self.config.snapshot_timeout, |h, cells| {
                (*h, field.apply_snapshot_slice(h, cells))
            });
        match answer {
            Ok((h, applied)) => match applied {
                Ok(Some(change)) => {
                    // After costd's own resync its field was rebuilt from a new map
                    // state: plan afresh, as for a FULL | RESET field.
                    let change = if std::mem::take(&mut self.snapshot_due) {
                        FieldChange::Reset
                    } else {
                        change
                    };
                    self.want_cost_resync = false;
                    self.stats.cost_resyncs += 1;
                    super::memory::release_free_pages();
                    super::memory::mark("cost snapshot applied");
                    tracing::info!(
                        "cost field resynced from snapshot at cost_seq {} map_seq {}",
                        h.seq,
                        h.map_seq
                    );
                    self.source_sent_ns = 0;
                    self.engine.forget_checks();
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
        let reset = change == FieldChange::Reset;
        if reset {
            super::memory::mark("field replaced (before the map)");
        }
        self.align_map();
        if reset {
            super::memory::release_free_pages();
            super::memory::mark("field and map replaced");
        }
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
        self.plan_pass(Trigger::Field(changed.to_vec()));
    }

    /// Takes new vehicle poses; on a new current pose, or its loss, applies the
    /// progress rules (arrival, off-route replan).
    fn handle_poses(&mut self) {
        let batch = match self.inbox.poses.take_newest() {
            Ok(b) => b,
            Err(e) => {
                tracing::warn!("{e}");
                return;
            }
        };
        self.stats.poses += batch.accepted;
        if batch.refused > 0 {
            self.stats.pose_rejected += batch.refused;
            tracing::warn!(
                "{} vehicle pose(s) refused (docs/ipc.md §4.9)",
                batch.refused
            );
        }
        if let Some(p) = batch.newest {
            self.pose_watch.observe(p);
        }
        let now = ipc_types::monotonic_ns();
        let (current, transition) = self.pose_watch.current(now);
        match transition {
            PoseTransition::Lost => {
                self.stats.pose_stale += 1;
                let age_ms = self
                    .pose_watch
                    .newest()
                    .map_or(0, |p| now.saturating_sub(p.sent_ns) / 1_000_000);
                tracing::warn!(
                    "vehicle pose lost (newest {age_ms} ms old, or invalid): checking the whole \
                     route and repairing from the goal's start pose"
                );
            }
            PoseTransition::Fresh => tracing::info!("vehicle pose available: using it"),
            PoseTransition::None => {}
        }
        if batch.newest.is_none() && transition == PoseTransition::None {
            return;
        }
        self.source_sent_ns = 0;
        if self.field.field().is_none() || self.obstacles().is_none() {
            self.engine.set_pose(current);
            return;
        }
        self.plan_pass(Trigger::Pose(current));
    }

    fn plan_pass(&mut self, trigger: Trigger) {
        let mut trigger = Some(trigger);
        // One pass per goal change: a run cancelled by a new goal is followed by
        // the plan for that goal.
        while !self.inbox.terminate {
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
            let goal_id = self.engine.goal_id();
            let emissions = match trigger.take() {
                Some(Trigger::Pose(p)) => Ok(self.engine.on_pose(p)),
                Some(Trigger::Field(changed)) => self.engine.step(field, obstacles, &changed),
                None => self.engine.step(field, obstacles, &[]),
            };
            let emissions = match emissions {
                Ok(e) => e,
                Err(e) => {
                    tracing::warn!("planning step failed: {e}");
                    return;
                }
            };
            for e in emissions {
                self.publish(&e, goal_id);
            }
            // A withdrawal is out before its repair starts (docs/design.md §6).
            let Some(job) = self.engine.take_job() else {
                return;
            };
            let ran = self.run_job(job);
            super::memory::release_free_pages();
            match ran {
                Some(e) => {
                    super::memory::mark_with(
                        "planning run done",
                        self.stats.cost_updates,
                        self.engine.planner_heap_bytes(),
                    );
                    self.publish(&e, goal_id);
                    super::memory::mark("route assessed and published");
                    return;
                }
                None if self.inbox.pending_goals.is_empty() => return,
                None => {
                    let pending = std::mem::take(&mut self.inbox.pending_goals);
                    self.apply_goals(pending);
                }
            }
        }
    }

    /// Executes `job` on a worker thread while listening for goals and signals;
    /// a goal that supersedes the active one, or termination, cancels it. The
    /// emission to publish, or `None` when cancelled or failed.
    fn run_job(&mut self, job: Job) -> Option<Emission> {
        let (Some(field), Some((_, obstacles))) = (self.field.field(), self.obstacles.as_ref())
        else {
            return None;
        };
        let cancel = AtomicBool::new(false);
        let finished = AtomicBool::new(false);
        let active = self.engine.active_goal();
        let map_id = self.field.map_id();
        let started = Instant::now();
        let engine = &mut self.engine;
        let inbox = &mut self.inbox;
        let stats = &mut self.stats;
        let notifier = inbox.worker_notifier;
        let outcome = std::thread::scope(|scope| {
            let worker = std::thread::Builder::new()
                .name("plannerd-plan".into())
                .spawn_scoped(scope, || {
                    let _end = RunEnd {
                        finished: &finished,
                        notifier,
                    };
                    engine.run_job(job, field, obstacles, &cancel)
                });
            let worker = match worker {
                Ok(w) => w,
                Err(e) => return Err(format!("the planning thread could not start: {e}")),
            };
            // Sleeps in the WaitSet until the worker's wake-up, a goal, a signal
            // (or the backstop); `finished` is set before the wake-up is sent, so
            // a run that ends before the wait starts is not missed.
            while !finished.load(Ordering::Acquire) {
                inbox.wait(WORKER_WAIT_BACKSTOP, stats);
                let superseded = inbox.collect_goals(active, map_id, stats);
                if (superseded || inbox.terminate) && !cancel.load(Ordering::Relaxed) {
                    tracing::info!(
                        "cancelling the planning run ({})",
                        if inbox.terminate {
                            "terminating"
                        } else {
                            "superseded by a new goal"
                        }
                    );
                    cancel.store(true, Ordering::Relaxed);
                }
            }
            worker
                .join()
                .map_err(|_| "the planning thread stopped unexpectedly".to_string())
        });
        self.stats.planning_runs += 1;
        self.stats.planning_ns += u64::try_from(started.elapsed().as_nanos()).unwrap_or(u64::MAX);
        if cancel.load(Ordering::Relaxed) {
            self.stats.runs_cancelled += 1;
        }
        match outcome {
            Ok(Ok(e)) => e,
            Ok(Err(e)) => {
                tracing::warn!("planning failed: {e}");
                None
            }
            Err(e) => {
                tracing::error!("{e}");
                None
            }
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
                .assess(route, field, map, obstacles, &self.config.catalogue);
        }
        if e.route.is_none() {
            self.metrics = None;
        } else if let Some(a) = &self.metrics {
            write_metrics(a, &mut header);
        }
        let samples = route_samples(e);
        match self.routes.publish_slice(header, &samples) {
            Ok(_) => {
                self.stats.routes_published += 1;
                if e.event == RouteEvent::Arrived {
                    self.stats.arrived += 1;
                    tracing::info!("goal {goal_id}: the vehicle arrived");
                }
            }
            Err(err) => tracing::warn!("publishing a route failed: {err}"),
        }
    }

    /// Takes the goals received (during a planning run and since), then plans.
    fn handle_goals(&mut self) {
        self.inbox.collect_goals(
            self.engine.active_goal(),
            self.field.map_id(),
            &mut self.stats,
        );
        let pending = std::mem::take(&mut self.inbox.pending_goals);
        if !pending.is_empty() {
            self.apply_goals(pending);
            self.plan_step(&[]);
        }
    }

    /// Hands accepted goals to the engine in order, publishing the cancellation
    /// of each goal they supersede.
    fn apply_goals(&mut self, goals: Vec<GoalRequest>) {
        for g in goals {
            self.stats.goals += 1;
            if let Some((id, cancelled)) = self.engine.set_goal(&g) {
                self.source_sent_ns = 0;
                self.publish(&cancelled, id);
            }
        }
        self.source_sent_ns = 0;
    }

    fn handle_increments(&mut self) {
        loop {
            match self.inbox.increments.receive() {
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

    fn handle_costs(&mut self) {
        let costs = self.inbox.costs;
        loop {
            if self.inbox.terminate {
                return;
            }
            self.inbox.cost_queue.top_up(costs);
            let Some(sample) = self.inbox.cost_queue.pop() else {
                break;
            };
            let h = sample.header;
            let event = self.field.observe(sample.origin, h.seq);
            let full_reset = h.flags & cost_flags::FULL != 0 && h.flags & cost_flags::RESET != 0;
            let full = h.flags & cost_flags::FULL != 0;
            if h.flags & cost_flags::SNAPSHOT_DUE != 0 && !matches!(event, SeqEvent::Stale { .. }) {
                // costd resynced: its field is fetched from the snapshot service
                // (now: the marker shows the server is alive, no rate limit).
                tracing::info!("cost update seq {}: snapshot due (costd resynced)", h.seq);
                self.want_cost_resync = true;
                self.snapshot_due = true;
                self.last_cost_request = None;
                self.inbox.cost_queue.recycle(sample.cells);
                continue;
            }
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
                self.inbox.cost_queue.recycle(sample.cells);
                continue;
            }
            let applied = self.field.apply_update(&h, &sample.cells);
            self.inbox.cost_queue.recycle(sample.cells);
            match applied {
                Ok(change) => {
                    if full {
                        // A whole field: nothing of the past is missing any more,
                        // and the held route gets the full check.
                        self.want_cost_resync = false;
                        self.engine.forget_checks();
                    }
                    self.stats.cost_updates += 1;
                    self.source_sent_ns = h.source_sent_ns;
                    self.after_change(change);
                    if !self.config.slow.is_zero() {
                        std::thread::sleep(self.config.slow);
                    }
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
    let poses = PoseSubscriber::create(&node)?;
    let waitset = create_waitset()?;
    // The guards keep the attachments for the daemon's lifetime.
    let mut guards = Vec::new();
    for listener in [
        increments.listener(),
        costs.listener(),
        goals.listener(),
        poses.listener(),
    ] {
        guards.push(
            waitset
                .attach_notification(listener)
                .map_err(attach_error)?,
        );
    }
    let (worker_notifier, worker_done) = wakeup_pair()?;
    let _g_worker = waitset
        .attach_notification(&worker_done)
        .map_err(attach_error)?;
    let mut d = Daemon {
        config,
        field: FieldMirror::with_config(AttitudeLimits::of(&config.policy)),
        map: MapMirror::new(),
        engine: Engine::new(
            config.vehicle.clone(),
            config.policy.clone(),
            config.planner,
        ),
        obstacles: None,
        // A late joiner learns from the history sample (seq ≠ 1) that it must resync.
        want_cost_resync: false,
        snapshot_due: false,
        routes: RoutePublisher::create(&node, &PLAN_ROUTES)?,
        inbox: Inbox {
            waitset: &waitset,
            goals: &goals,
            costs: &costs,
            increments: &increments,
            poses: &poses,
            worker_done: &worker_done,
            worker_notifier: &worker_notifier,
            shutdown,
            pending_goals: Vec::new(),
            cost_queue: CostQueue::default(),
            terminate: false,
        },
        cost_snap: CostSnapshotClient::create(&node, &COST_SNAPSHOT)?,
        map_snap: MapSnapshotClient::create(&node, &MAP_SNAPSHOT)?,
        stats: DaemonStats::default(),
        source_sent_ns: 0,
        metrics: None,
        last_map_request: None,
        last_cost_request: None,
        pose_watch: PoseWatch::new(DEFAULT_MAX_POSE_AGE_NS),
    };
    let mut counters = CountersPublisher::create(&node, "plannerd")?;
    tracing::info!("plannerd running");
    super::memory::mark("running");
    let mut next_tick = Instant::now() + LIVENESS_INTERVAL;
    let mut next_memory_mark = MEMORY_MARK_EVERY;
    loop {
        let timeout = next_tick.saturating_duration_since(Instant::now());
        d.inbox.wait(timeout, &mut d.stats);
        if d.inbox.terminate {
            break;
        }
        d.handle_goals();
        d.handle_poses();
        d.handle_increments();
        d.handle_costs();
        if d.inbox.terminate {
            break;
        }
        if Instant::now() >= next_tick {
            next_tick = Instant::now() + LIVENESS_INTERVAL;
            d.sync_engine_counts();
            counters.publish_due(&d.stats);
            increments.try_cleanup_dead_nodes();
            costs.try_cleanup_dead_nodes();
            if let Err(e) = d.routes.update_connections() {
                tracing::debug!("{e}");
            }
            if d.want_cost_resync && costs.publisher_count() > 0 {
                d.resync_cost();
            }
            if d.stats.cost_updates >= next_memory_mark {
                next_memory_mark = d.stats.cost_updates + MEMORY_MARK_EVERY;
                // Retained updates allocate and free on this thread (change lists,
                // a new obstruction layer per obstruction change): return the
                // pages that leaves free, between updates.
                super::memory::release_free_pages();
                super::memory::mark_with(
                    "periodic",
                    d.stats.cost_updates,
                    d.engine.planner_heap_bytes(),
                );
            }
        }
    }
    d.sync_engine_counts();
    counters.publish_final(&d.stats);
    super::memory::mark("stopping");
    tracing::info!(counters = %d.stats.to_json(), "plannerd stopped");
    Ok(d.stats)
}

#[cfg(test)]
mod tests {
    use super::DaemonStats;
    use ipc_types::{CounterSource, StageCounters};

    /// Every key of the exit JSON goes out on `vctp/stage/counters` too, in order.
    #[test]
    fn the_live_counters_are_the_exit_counters() {
        let mut out = StageCounters::new("plannerd", 1, 0);
        DaemonStats::default().write_counters(&mut out).unwrap();
        let live: Vec<String> = out.entries().map(|(n, _)| n).collect();
        let json: serde_json::Value =
            serde_json::from_str(&DaemonStats::default().to_json()).unwrap();
        let mut exit: Vec<String> = json.as_object().unwrap().keys().cloned().collect();
        let mut sorted = live.clone();
        sorted.sort();
        exit.sort();
        assert_eq!(sorted, exit);
    }
}
