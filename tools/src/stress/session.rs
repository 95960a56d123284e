//! One stress run (a "step"): start costd and plannerd, publish the base map, wait
//! for the first route, publish random bumps at a fixed rate for a fixed time,
//! let the pipeline settle, optionally compare the final state with an offline run,
//! stop the daemons and collect what was seen, their memory and their counters.
//! `vctp stress` runs one step; `vctp stress --sweep` runs many.

use super::counters::DaemonCounters;
use super::final_check::{self, FinalCheck};
use super::memory::{self, Sampler, Series, Watched};
use super::slow::SlowConsumer;
use super::source::{Recorded, SourceKind};
use anyhow::{bail, Context, Result};
use indicatif::ProgressBar;
use ipc_types::transport::settings::{COST_SNAPSHOT, MAP_SNAPSHOT};
use ipc_types::transport::MapSnapshotServer;
use ipc_types::transport::{create_node, goal_request, CostSnapshotClient, MapSnapshotClient};
use ipc_types::transport::{CostSeen, GoalPublisher, Observer};
use ipc_types::{monotonic_ns, RouteHeader, RouteSample};
use launcher::bumps::{BumpParams, BumpSource};
use launcher::locate::{start_specs_and_send_goal, Stages};
use launcher::supervisor::Supervisor;
use replayer::MapSource;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use terrain::{ScenarioInfo, TerrainMap};

/// How long the base map may take to be compiled and planned on.
const WARM_UP_TIMEOUT: Duration = Duration::from_secs(300);

/// How long the pipeline may take to catch up after the last increment (a slow
/// consumer works through its backlog and resyncs in this time).
const SETTLE_TIMEOUT: Duration = Duration::from_secs(30);

/// The map the bumps are laid on, with the route's start and goal.
#[derive(Debug, Clone)]
pub(super) struct Base {
    /// Name for reports (`builtin`, the recording's file name).
    pub label: String,
    /// The fully observed base map.
    pub map: TerrainMap,
    /// Start and goal.
    pub info: ScenarioInfo,
}

impl Base {
    /// Cells of the base map.
    pub(super) fn cells(&self) -> usize {
        self.map.geometry().len()
    }
}

/// What one step does.
#[derive(Debug, Clone)]
pub(super) struct Step {
    /// Increments per second.
    pub rate_hz: f64,
    /// Bump patch edge, m.
    pub patch_m: f64,
    /// Measured duration, s.
    pub duration_s: f64,
    /// Largest bump height, m.
    pub amplitude_m: f64,
    /// Policy name or file.
    pub policy: String,
    /// costd's method.
    pub method: costd::Method,
    /// A slow costd or plannerd.
    pub slow: Option<SlowConsumer>,
    /// Compare the final field and a fresh plan with an offline run.
    pub check_final: bool,
    /// A simulated vehicle drives the route; blocks are dropped ahead of it
    /// (`super::vehicle`).
    pub vehicle: Option<super::vehicle::StressVehicle>,
    /// Kill random stages while the increments stream (`super::chaos`).
    pub chaos: Option<super::chaos::ChaosParams>,
    /// Where the increments come from (`super::source`).
    pub source: SourceKind,
}

/// A route message as kept by the stress run: its header (the samples only of
/// the fresh plan that the final check waits for; a long run keeps no others).
pub(super) type RouteKept = RouteHeader;

/// What one step saw.
#[derive(Debug, Clone)]
pub(super) struct Observed {
    /// Cost updates after the warm-up.
    pub costs: Vec<CostSeen>,
    /// Route messages after the warm-up.
    pub routes: Vec<RouteKept>,
    /// `seq` of each bump published.
    pub bump_seqs: Vec<u64>,
    /// Time from the first to the last bump published, s.
    pub publish_span_s: f64,
    /// Map snapshots served to the daemons (map resyncs).
    pub map_snapshots_served: u64,
    /// Patch edge, cells.
    pub patch_cells: u32,
    /// Whether every increment was reflected by a route status within the settle time.
    pub settled: bool,
    /// Memory series of costd and plannerd.
    pub memory: Vec<Series>,
    /// When (sampler clock) the measured phase began, s.
    pub measured_from_s: f64,
    /// The daemons' exit counters.
    pub counters: DaemonCounters,
    /// The final-state comparison (if asked for).
    pub final_check: Option<FinalCheck>,
    /// Stage exits during the run.
    pub stage_exits: Vec<String>,
    /// Blocks dropped ahead of the vehicle (`--vehicle-sim`).
    pub vehicle_blocks: u64,
    /// Kills, recoveries and memory of `--chaos`.
    pub chaos: Option<super::chaos::Chaos>,
    /// With a replayer as the source: whether its final map snapshot is bit-equal
    /// to the recording's final map (`None`: the stress process was the source).
    pub source_final_equal: Option<bool>,
}

/// The stress process's side of the pipeline: publisher, observer, goals.
struct Io {
    _node: iceoryx2::node::Node<iceoryx2::service::ipc::Service>,
    /// The map source and its snapshot server (`None`: a replayer stage is it).
    source: Option<(MapSource, MapSnapshotServer)>,
    observer: Observer,
    goals: GoalPublisher,
    snapshots: CostSnapshotClient,
    published: usize,
    costs: Vec<CostSeen>,
    routes: Vec<RouteKept>,
    /// The newest route message with samples: its goal id, header and samples.
    last_samples: Option<(u64, RouteHeader, Vec<RouteSample>)>,
}

impl Io {
    fn publish(
        &mut self,
        h: ipc_types::MapIncrementHeader,
        cells: &[ipc_types::MapCell],
    ) -> Result<u64> {
        let (source, _) = self.source.as_mut().context("no map source of its own")?;
        let seq = source.publish(self.published, &h, cells)?;
        self.published += 1;
        Ok(seq)
    }

    /// Waits up to `wait` for output, records it, serves snapshot requests.
    /// Whether a termination signal arrived.
    fn pump(&mut self, wait: Duration) -> Result<bool> {
        let obs = self.observer.wait(wait)?;
        self.costs.extend(obs.costs);
        for r in obs.routes {
            if !r.samples.is_empty() {
                self.last_samples = Some((r.header.goal_id, r.header, r.samples));
            }
            self.routes.push(r.header);
        }
        if let Some((source, server)) = self.source.as_mut() {
            source.serve(server)?;
        }
        // A restarted plannerd gets the goal from the service's history only when
        // the publisher updates its connections (as the launcher does).
        if let Err(e) = self.goals.update_connections() {
            tracing::debug!("{e}");
        }
        Ok(obs.terminate)
    }

    /// Whether costd's field (its snapshot) reflects map seq `last`.
    fn field_at(&mut self, last: u64) -> Result<bool> {
        let seq = self
            .snapshots
            .request_with(Duration::from_secs(5), |h, _| h.map_seq);
        Ok(seq.is_ok_and(|s| s == last))
    }

    /// Whether the pipeline has answered increment `last`: a cost update
    /// reflecting it, and a route status answering that update.
    fn answered(&self, last: u64) -> bool {
        let cost = self
            .costs
            .iter()
            .filter(|c| c.header.map_seq >= last)
            .map(|c| c.header.seq)
            .min();
        cost.is_some_and(|cs| self.routes.iter().any(|r| r.cost_seq >= cs))
    }
}

/// A directory for the daemons' counter files, removed when dropped.
struct CounterDir(PathBuf);

impl CounterDir {
    fn new(prefix: &str) -> Result<Self> {
        let dir = std::env::temp_dir().join(format!("{prefix}stress"));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Self(dir))
    }
}

impl Drop for CounterDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs one step under `prefix`. `bar` (hidden when not wanted) advances once
/// per bump published.
pub(super) fn run_step(
    base: &Base,
    step: &Step,
    prefix: &str,
    bar: &ProgressBar,
) -> Result<Observed> {
    let mut bumps = BumpSource::on_map(
        base.map.clone(),
        BumpParams {
            patch_m: step.patch_m,
            amplitude_m: step.amplitude_m,
            ..BumpParams::default()
        },
    )?;
    // The map the daemons should end on (only kept for the final check).
    let mut final_map = step.check_final.then(|| base.map.clone());
    let node = create_node("vctp-stress", Some(prefix))?;
    let replayed = step.source == SourceKind::Replayer;
    let source = if replayed {
        None
    } else {
        Some(MapSource::create(&node)?)
    };
    let mut map_client = if replayed {
        Some(MapSnapshotClient::create(&node, &MAP_SNAPSHOT)?)
    } else {
        None
    };
    // Blocks ahead of the vehicle depend on the live route: only from stress itself.
    let mut blocker = match step.vehicle {
        Some(_) if !replayed => Some(super::vehicle::Blocker::create(&node)?),
        _ => None,
    };
    let mut io = Io {
        observer: Observer::create(&node)?,
        goals: GoalPublisher::create(&node)?,
        snapshots: CostSnapshotClient::create(&node, &COST_SNAPSHOT)?,
        _node: node,
        source,
        published: 0,
        costs: Vec::new(),
        routes: Vec::new(),
        last_samples: None,
    };
    let dir = CounterDir::new(prefix)?;
    let stages = Stages::new(prefix)?;
    let period = ipc_types::bounds::duration("--rate", 1.0 / step.rate_hz)?;
    let total = (step.duration_s * step.rate_hz).round().max(1.0) as u64;
    let recorded = match (replayed, final_map.as_mut()) {
        (true, Some(m)) => Some(Recorded::write(&dir.0, &mut bumps, total, period, m)?),
        (true, None) => bail!("a replayer source needs the final check"),
        (false, _) => None,
    };
    let slow = |stage: &str| -> Vec<std::ffi::OsString> {
        step.slow
            .filter(|s| s.stage.name() == stage)
            .map(|s| vec!["--slow-ms".into(), s.ms.to_string().into()])
            .unwrap_or_default()
    };
    let specs = (
        stages
            .costd(&step.policy, step.method)
            .with_args(slow("costd"))
            .with_stdout(dir.0.join("costd.json")),
        stages
            .plannerd(&step.policy)
            .with_args(slow("plannerd"))
            .with_stdout(dir.0.join("plannerd.json")),
    );
    let info = &base.info;
    let start = (
        info.start_x_m,
        info.start_y_m,
        info.start_psi_deg.to_radians(),
    );
    let goal_xy = (info.goal_x_m, info.goal_y_m);
    // Under --chaos every kill is restarted.
    let mut sup = Supervisor::new(if step.chaos.is_some() { u32::MAX } else { 0 });
    let (costd_pid, plannerd_pid) = {
        let source = io.source.as_ref().map(|(s, _)| s);
        start_specs_and_send_goal(
            &mut sup,
            specs,
            &mut io.goals,
            goal_request(1, start, goal_xy),
            // A replayer stage waits for its two subscribers itself.
            || source.is_none_or(|s| s.subscriber_count() >= 2),
        )?
    };
    if let Some(rec) = &recorded {
        let resume: [std::ffi::OsString; 2] = ["--resume".into(), rec.progress.clone().into()];
        sup.start(stages.replayer(&rec.recording, 1.0, None).with_args(resume))?;
        sup.start(stages.viewer(&launcher::viewer::ViewerOptions {
            listen: "127.0.0.1:0".parse().ok(),
            record: None,
            heading: terrain::Heading::new(0),
        }))?;
    }
    if let Some(v) = step.vehicle {
        let start_deg = (info.start_x_m, info.start_y_m, info.start_psi_deg);
        sup.start(stages.sim_vehicle(start_deg, v.time_scale))?;
    }
    let sampler = Sampler::start(
        vec![
            Watched {
                name: "costd".into(),
                pid: costd_pid,
            },
            Watched {
                name: "plannerd".into(),
                pid: plannerd_pid,
            },
        ],
        memory::interval_for(step.duration_s),
    )?;
    let base_seq = match &recorded {
        Some(_) => 1,
        None => {
            let (h, cells) = bumps.base_increment();
            io.publish(h, &cells)?
        }
    };
    // Warm-up: the base map is compiled and the first route planned.
    let deadline = Instant::now() + WARM_UP_TIMEOUT;
    while !io.routes.iter().any(|r| r.map_seq >= base_seq) {
        if Instant::now() > deadline {
            bail!(
                "no route for the base map within {} s",
                WARM_UP_TIMEOUT.as_secs()
            );
        }
        if io.pump(Duration::from_millis(50))? {
            bail!("interrupted");
        }
        if let Some(e) = sup.poll().into_iter().next() {
            bail!("a stage died during warm-up: {e}");
        }
    }
    io.costs.clear();
    io.routes.clear();
    let mut chaos = step.chaos.map(super::chaos::Chaos::new);
    if let Some(c) = chaos.as_mut() {
        c.sample_memory(&sup);
    }
    let measured_from_s = sampler.now_s();
    let mut bump_seqs = Vec::with_capacity(total as usize);
    let t_start = Instant::now();
    let mut t_last = t_start;
    if let (Some(rec), Some(c)) = (&recorded, chaos.as_mut()) {
        // The replayer plays (and resumes) on its own; kill while it does.
        let deadline = t_start + Duration::from_secs_f64(step.duration_s * 3.0) + SETTLE_TIMEOUT;
        while !rec.done() {
            if Instant::now() > deadline {
                bail!("the replayer did not publish every increment in time");
            }
            if io.pump(Duration::from_millis(20))? {
                bail!("interrupted");
            }
            bar.set_position(rec.published().saturating_sub(1) as u64);
            c.tick(&mut sup)?;
        }
        t_last = Instant::now();
        bump_seqs.extend(2..=rec.count as u64);
    }
    for k in 0..if recorded.is_some() { 0 } else { total } {
        let due = t_start + period.mul_f64(k as f64);
        loop {
            let now = Instant::now();
            if now >= due {
                break;
            }
            if io.pump(due - now)? {
                bail!("interrupted");
            }
        }
        let route = io.last_samples.as_ref().map(|(_, _, s)| s.as_slice());
        let (h, cells) = match blocker.as_mut().and_then(|b| b.due_block(&base.map, route)) {
            Some((mut h, cells)) => {
                h.stamp_ns = monotonic_ns();
                (h, cells)
            }
            None => bumps.next_bump(monotonic_ns()),
        };
        if let Some(m) = final_map.as_mut() {
            m.apply(&h, &cells)?;
        }
        t_last = Instant::now();
        bump_seqs.push(io.publish(h, &cells)?);
        bar.inc(1);
        match chaos.as_mut() {
            Some(c) => c.tick(&mut sup)?,
            // A crashed stage ends the run early (the report says so).
            None if k % 64 == 0 && !sup.poll().is_empty() => {
                bail!("a stage exited during the stress run")
            }
            None => {}
        }
    }
    let publish_span_s = (t_last - t_start).as_secs_f64();
    // Under --chaos the last victim comes back and resyncs before the pipeline
    // counts as settled (a restarted costd's cost seqs start again at 1).
    if let Some(c) = chaos.as_mut() {
        let quiet_end = Instant::now() + super::chaos::QUIET;
        while Instant::now() < quiet_end {
            if io.pump(Duration::from_millis(50))? {
                bail!("interrupted");
            }
            c.poll(&mut sup)?;
        }
    }
    let mut last = bump_seqs.last().copied().unwrap_or(base_seq);
    let settle_end = Instant::now() + SETTLE_TIMEOUT;
    let mut source_final_equal = None;
    if let (Some(client), Some(m)) = (map_client.as_mut(), final_map.as_ref()) {
        // The replayer's last incarnation numbers its own seqs: the final seq is
        // its snapshot's, and costd has settled when its field reflects it.
        let (seq, equal) = super::source::source_final(client, m, SETTLE_TIMEOUT)?;
        last = seq;
        source_final_equal = Some(equal);
    }
    let mut settled = match map_client {
        Some(_) => io.field_at(last)?,
        None => io.answered(last),
    };
    while !settled && Instant::now() < settle_end {
        if io.pump(Duration::from_millis(50))? {
            bail!("interrupted");
        }
        if let Some(c) = chaos.as_mut() {
            c.poll(&mut sup)?;
        }
        settled = match map_client {
            Some(_) => io.field_at(last)?,
            None => io.answered(last),
        };
    }
    let mut early_exits = Vec::new();
    let final_check = match final_map {
        Some(map) if settled => {
            if step.vehicle.is_some() {
                // A vehicle standing at the goal would answer the check goal with
                // `arrived`: stop it, and plan from the goal's start once plannerd
                // has no fresh pose (500 ms).
                early_exits = stop_vehicle(&mut io, &mut sup, chaos.as_mut())?;
            }
            let live = io.live_final(last, start, goal_xy)?;
            Some(final_check::compare(&live, &map, step, info)?)
        }
        _ => None,
    };
    if let Some(c) = chaos.as_mut() {
        c.poll(&mut sup)?;
        c.sample_memory(&sup);
    }
    let memory = sampler.finish();
    let stage_exits: Vec<String> = early_exits
        .into_iter()
        .chain(sup.poll())
        .map(|e| e.to_string())
        .collect();
    sup.shutdown(Duration::from_secs(5));
    let counters = DaemonCounters::read(&dir.0.join("costd.json"), &dir.0.join("plannerd.json"));
    Ok(Observed {
        costs: std::mem::take(&mut io.costs),
        routes: std::mem::take(&mut io.routes),
        bump_seqs,
        publish_span_s,
        map_snapshots_served: io.source.as_ref().map_or(0, |(s, _)| s.served()),
        patch_cells: bumps.patch_cells(),
        settled,
        memory,
        measured_from_s,
        counters,
        final_check,
        stage_exits,
        vehicle_blocks: blocker.map_or(0, |b| b.blocks),
        chaos,
        source_final_equal,
    })
}

/// Stops the simulated vehicle (SIGTERM: not restarted) and waits 1.5 s, so that
/// plannerd's newest pose is stale; the other stages' exit events meanwhile (none
/// are consumed by `chaos`, which sees them itself).
fn stop_vehicle(
    io: &mut Io,
    sup: &mut Supervisor,
    mut chaos: Option<&mut super::chaos::Chaos>,
) -> Result<Vec<launcher::supervisor::StageEvent>> {
    for (name, pid) in sup.running() {
        if name == "sim-vehicle" {
            launcher::supervisor::terminate(pid);
        }
    }
    let mut others = Vec::new();
    let end = Instant::now() + Duration::from_millis(1500);
    while Instant::now() < end {
        if io.pump(Duration::from_millis(50))? {
            bail!("interrupted");
        }
        match chaos.as_deref_mut() {
            Some(c) => c.poll(sup)?,
            None => others.extend(sup.poll().into_iter().filter(|e| {
                !matches!(e, launcher::supervisor::StageEvent::Crashed { name, .. } if name == "sim-vehicle")
            })),
        }
    }
    Ok(others)
}

/// How long the fresh plan of the final check may take.
const FRESH_PLAN_TIMEOUT: Duration = Duration::from_secs(300);

impl Io {
    /// The live half of the final check: costd's field now (`vctp/cost/snapshot`)
    /// and a fresh plan for the same start and goal under a new goal id, planned by
    /// plannerd on its mirrors of the field and the map.
    fn live_final(
        &mut self,
        last: u64,
        start: (f64, f64, f64),
        goal_xy: (f64, f64),
    ) -> Result<Live> {
        let (h, cells) = self.snapshots.request(Duration::from_secs(30))?;
        let field = costd::QueryField::from_cells(terrain::GridGeometry::of_header(&h), cells)
            .context("costd's snapshot does not match its own geometry")?;
        const CHECK_GOAL: u64 = 2;
        self.goals.send(goal_request(CHECK_GOAL, start, goal_xy))?;
        let deadline = Instant::now() + FRESH_PLAN_TIMEOUT;
        let answer = loop {
            let fresh = self.routes.iter().rev().find(|r| {
                r.goal_id == CHECK_GOAL
                    && r.event != ipc_types::RouteEvent::Retained.code()
                    && r.event != ipc_types::RouteEvent::Withdrawn.code()
            });
            if let Some(r) = fresh {
                break *r;
            }
            if Instant::now() > deadline {
                bail!(
                    "no fresh plan for the check goal within {} s",
                    FRESH_PLAN_TIMEOUT.as_secs()
                );
            }
            if self.pump(Duration::from_millis(50))? {
                bail!("interrupted");
            }
        };
        let samples = match &self.last_samples {
            Some((id, h, s)) if *id == CHECK_GOAL && h.seq == answer.seq => Some(s.clone()),
            _ => None,
        };
        Ok(Live {
            snapshot_map_seq: h.map_seq,
            expected_map_seq: last,
            field,
            route_map_seq: answer.map_seq,
            route_event: answer.event,
            samples,
        })
    }
}

/// What the live pipeline ended with.
#[derive(Debug, Clone)]
pub(super) struct Live {
    /// `map_seq` of costd's snapshot.
    pub snapshot_map_seq: u64,
    /// `seq` of the last increment published.
    pub expected_map_seq: u64,
    /// costd's field.
    pub field: costd::QueryField,
    /// `map_seq` the fresh plan reflects.
    pub route_map_seq: u64,
    /// Its event code.
    pub route_event: u32,
    /// Its samples (`None`: no route).
    pub samples: Option<Vec<RouteSample>>,
}
