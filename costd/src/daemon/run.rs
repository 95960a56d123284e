//! The event loop of the costd daemon.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use iceoryx2::prelude::*;
use ipc_types::transport::{
    attach_error, create_node, create_waitset, settings, wait_once, CostPublisher,
    CostSnapshotServer, CountersPublisher, IncrementSubscriber, MapSnapshotClient, Wake,
};
use ipc_types::{check, cost_flags, increment_flags, SeqEvent, SeqTracker};
use tracing::{debug, debug_span, error, info, warn};

use super::config::CostdConfig;
use super::error::DaemonError;
use super::state::{rect_cell, Applied, CostState};
use crate::CellRect;

/// Counters of one daemon run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CostdSummary {
    /// Increments applied in order.
    pub increments: u64,
    /// Cost updates published (incremental and full).
    pub updates: u64,
    /// Resyncs from a map snapshot that succeeded.
    pub resyncs: u64,
    /// Resync attempts that failed (no answer, invalid snapshot).
    pub failed_resyncs: u64,
    /// Sequence gaps seen.
    pub gaps: u64,
    /// First samples with `seq != 1`.
    pub late_joins: u64,
    /// Publisher restarts seen.
    pub restarts: u64,
    /// Samples skipped as already reflected.
    pub stale: u64,
    /// Samples refused (invalid header or payload, unrelated map).
    pub invalid: u64,
    /// In-order samples skipped because a resync was pending (not yet answered).
    pub unsynced: u64,
    /// Cost snapshot requests answered.
    pub snapshots_served: u64,
    /// Dead increments publishers cleaned up.
    pub publisher_deaths: u64,
    /// Field checks against a full rebuild (`verify_every`).
    pub verified: u64,
    /// Checks that found a difference (must stay 0).
    pub verify_mismatches: u64,
    /// Cell-heading pairs recomputed in total.
    pub recomputed_pairs: u64,
    /// Time spent in `TerrainMap::apply`, ns, total.
    pub apply_ns: u64,
    /// Time spent updating the field, ns, total.
    pub update_ns: u64,
    /// Time spent publishing, ns, total.
    pub publish_ns: u64,
}

impl CostdSummary {
    /// One-line JSON of the counters (printed by the `costd` binary on exit).
    pub fn to_json(&self) -> String {
        format!(
            "{{\"increments\":{},\"updates\":{},\"resyncs\":{},\"failed_resyncs\":{},\
             \"gaps\":{},\"late_joins\":{},\"restarts\":{},\"stale\":{},\"invalid\":{},\"unsynced\":{},\
             \"snapshots_served\":{},\"publisher_deaths\":{},\"verified\":{},\
             \"verify_mismatches\":{},\"recomputed_pairs\":{},\"apply_ns\":{},\
             \"update_ns\":{},\"publish_ns\":{}}}",
            self.increments,
            self.updates,
            self.resyncs,
            self.failed_resyncs,
            self.gaps,
            self.late_joins,
            self.restarts,
            self.stale,
            self.invalid,
            self.unsynced,
            self.snapshots_served,
            self.publisher_deaths,
            self.verified,
            self.verify_mismatches,
            self.recomputed_pairs,
            self.apply_ns,
            self.update_ns,
            self.publish_ns
        )
    }
}

ipc_types::counter_source!(CostdSummary {
    increments,
    updates,
    resyncs,
    failed_resyncs,
    gaps,
    late_joins,
    restarts,
    stale,
    invalid,
    unsynced,
    snapshots_served,
    publisher_deaths,
    verified,
    verify_mismatches,
    recomputed_pairs,
    apply_ns,
    update_ns,
    publish_ns,
});

/// Minimum time between two resync attempts.
const RESYNC_MIN_INTERVAL: std::time::Duration = std::time::Duration::from_millis(250);

fn ns_since(t: Instant) -> u64 {
    u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

/// Runs the daemon until `shutdown` is set or SIGINT/SIGTERM arrives.
pub fn run(config: CostdConfig, shutdown: &AtomicBool) -> Result<CostdSummary, DaemonError> {
    if config.tick.is_zero() || config.silence_warning.is_zero() {
        return Err(DaemonError::Config(
            "tick and silence_warning must be > 0".into(),
        ));
    }
    config
        .vehicle
        .validate()
        .map_err(|e| DaemonError::Config(e.to_string()))?;
    config
        .policy
        .validate("costd")
        .map_err(|e| DaemonError::Config(e.to_string()))?;
    // Build one compiler up front so impossible parameters fail at start.
    crate::Compiler::new(
        &config.vehicle,
        &config.policy,
        config.method,
        &config.catalogue,
        0.2,
    )?;
    let node = create_node(&config.node_name, config.prefix.as_deref())?;
    let increments = IncrementSubscriber::create(&node, &settings::MAP_INCREMENTS)?;
    let map_client = MapSnapshotClient::create(&node, &settings::MAP_SNAPSHOT)?;
    let publisher = CostPublisher::create(&node, &settings::COST_UPDATES)?;
    let server = CostSnapshotServer::create(&node, &settings::COST_SNAPSHOT)?;
    let mut counters = CountersPublisher::create(&node, &config.node_name)?;
    let waitset = create_waitset()?;
    // Increment events wake the loop; the deadline also wakes it when the publisher
    // stays silent (then `liveness` logs it once).
    let _inc_guard = waitset
        .attach_deadline(increments.listener(), config.silence_warning)
        .map_err(attach_error)?;
    let _req_guard = waitset
        .attach_notification(server.listener())
        .map_err(attach_error)?;
    let _tick_guard = waitset.attach_interval(config.tick).map_err(attach_error)?;
    info!(
        method = %config.method,
        policy = %config.policy.name,
        prefix = config.prefix.as_deref().unwrap_or(ipc_types::transport::DEFAULT_PREFIX),
        "costd running"
    );
    let state = CostState::new(
        config.vehicle.clone(),
        config.policy.clone(),
        config.method,
        config.catalogue.clone(),
    );
    let mut daemon = Daemon {
        config: &config,
        increments: &increments,
        map_client,
        publisher,
        server: &server,
        state,
        tracker: SeqTracker::new(),
        needs_resync: false,
        last_resync_attempt: None,
        last_liveness: Instant::now(),
        last_sample: Instant::now(),
        silence_logged: false,
        summary: CostdSummary::default(),
    };
    loop {
        if shutdown.load(Ordering::Relaxed) {
            break;
        }
        match wait_once(&waitset, config.tick)? {
            Wake::Terminate => {
                info!("termination signal received");
                break;
            }
            Wake::Events => {}
        }
        if let Err(e) = daemon.on_wake() {
            warn!(error = %e, "costd: error while handling events (continuing)");
        }
        counters.publish_due(&daemon.summary);
    }
    counters.publish_final(&daemon.summary);
    info!(summary = %daemon.summary.to_json(), "costd stopped");
    Ok(daemon.summary)
}

struct Daemon<'a> {
    config: &'a CostdConfig,
    increments: &'a IncrementSubscriber,
    map_client: MapSnapshotClient,
    publisher: CostPublisher,
    server: &'a CostSnapshotServer,
    state: CostState,
    tracker: SeqTracker,
    needs_resync: bool,
    last_resync_attempt: Option<Instant>,
    last_liveness: Instant,
    last_sample: Instant,
    silence_logged: bool,
    summary: CostdSummary,
}

impl Daemon<'_> {
    fn on_wake(&mut self) -> Result<(), DaemonError> {
        let events = self.increments.drain_events()?;
        if events.dead > 0 {
            self.summary.publisher_deaths += events.dead;
            warn!("increments publisher died; keeping the field and serving snapshots");
        }
        if events.created > 0 {
            info!("an increments publisher appeared");
        }
        if events.dropped > 0 {
            info!("the increments publisher shut down");
        }
        self.drain_increments()?;
        if self.needs_resync {
            self.retry_resync()?;
        }
        self.serve_snapshots()?;
        if self.last_liveness.elapsed() >= settings::LIVENESS_INTERVAL {
            self.liveness()?;
        }
        Ok(())
    }

    fn drain_increments(&mut self) -> Result<(), DaemonError> {
        loop {
            // Snapshot requests are answered between increments too: a backlog
            // (a slow costd, a burst) must not starve the receivers that resync
            // from `vctp/cost/snapshot` after a `SNAPSHOT_DUE` update. The field
            // here is the one of the last published update.
            self.serve_snapshots()?;
            // A backlog of field updates must not delay a shutdown request.
            if ipc_types::transport::parent::stop_requested() {
                break;
            }
            let Some(sample) = self.increments.receive()? else {
                break;
            };
            self.last_sample = Instant::now();
            self.silence_logged = false;
            let header = *sample.user_header();
            let cells = sample.payload();
            if let Err(e) = check::check_increment(&header, cells.len()) {
                self.summary.invalid += 1;
                warn!(error = %e, seq = header.seq, "invalid increment; resyncing");
                drop(sample);
                self.request_resync("invalid increment")?;
                continue;
            }
            let event = self.tracker.observe(sample.origin().value(), header.seq);
            let new_map = header.flags & increment_flags::NEW_MAP != 0;
            match event {
                SeqEvent::Stale { .. } => {
                    self.summary.stale += 1;
                    continue;
                }
                SeqEvent::Gap { expected, got } => {
                    self.summary.gaps += 1;
                    warn!(expected, got, "increment gap");
                }
                SeqEvent::LateJoin { got } => {
                    self.summary.late_joins += 1;
                    info!(seq = got, "joined an increment stream late");
                }
                SeqEvent::Restart { got } => {
                    self.summary.restarts += 1;
                    info!(seq = got, "increment publisher restarted");
                }
                SeqEvent::InOrder => {}
            }
            // A NEW_MAP increment replaces everything, so it can be applied even
            // after lost samples; anything else out of order needs a snapshot.
            if event.needs_resync() && !new_map {
                drop(sample);
                self.request_resync("sequence")?;
                continue;
            }
            // Until a pending resync succeeds, the map may lack lost increments:
            // applying later ones would silently diverge from the producer's map.
            if self.needs_resync && !new_map {
                self.summary.unsynced += 1;
                continue;
            }
            let source_sent_ns = header.sent_ns;
            let result = {
                let _span = debug_span!("apply_update", seq = header.seq).entered();
                self.state.apply_increment(&header, cells)
            };
            drop(sample);
            match result {
                Ok(applied) => {
                    self.needs_resync = false;
                    self.summary.increments += 1;
                    self.publish(&applied, 0, source_sent_ns)?;
                    self.maybe_verify();
                    if !self.config.slow.is_zero() {
                        std::thread::sleep(self.config.slow);
                    }
                }
                Err(e) => {
                    self.summary.invalid += 1;
                    warn!(error = %e, seq = header.seq, "increment refused; resyncing");
                    self.request_resync("refused increment")?;
                }
            }
        }
        Ok(())
    }

    fn publish(
        &mut self,
        applied: &Applied,
        extra_flags: u32,
        source_sent_ns: u64,
    ) -> Result<(), DaemonError> {
        let rect = applied.rect();
        let flags = applied.flags() | extra_flags;
        let compute_ns = applied.apply_ns.saturating_add(applied.update_ns);
        let Some(header) = self.state.update_header(
            flags,
            rect,
            applied.stats.recomputed_pairs,
            source_sent_ns,
            compute_ns,
        ) else {
            return Ok(());
        };
        let Some(field) = self.state.field() else {
            return Ok(());
        };
        let t = Instant::now();
        let seq = {
            let _span = debug_span!("publish", cells = rect.len()).entered();
            self.publisher
                .publish_with(header, rect.len(), |k| rect_cell(field, &rect, k))?
        };
        let publish_ns = ns_since(t);
        self.summary.updates += 1;
        self.summary.recomputed_pairs += applied.stats.recomputed_pairs;
        self.summary.apply_ns += applied.apply_ns;
        self.summary.update_ns += applied.update_ns;
        self.summary.publish_ns += publish_ns;
        debug!(
            cost_seq = seq,
            map_seq = self.state.map_seq(),
            flags,
            rect_w = rect.w,
            rect_h = rect.h,
            pairs = applied.stats.recomputed_pairs,
            fraction = applied.stats.fraction(),
            apply_us = applied.apply_ns / 1000,
            update_us = applied.update_ns / 1000,
            publish_us = publish_ns / 1000,
            "cost update published"
        );
        Ok(())
    }

    /// Publishes the header-only `RESYNC | SNAPSHOT_DUE` update after a resync.
    fn publish_snapshot_due(&mut self, applied: &Applied) -> Result<(), DaemonError> {
        let empty = CellRect {
            i0: 0,
            j0: 0,
            w: 0,
            h: 0,
        };
        let compute_ns = applied.apply_ns.saturating_add(applied.update_ns);
        let Some(header) = self.state.update_header(
            cost_flags::RESYNC | cost_flags::SNAPSHOT_DUE,
            empty,
            applied.stats.recomputed_pairs,
            0,
            compute_ns,
        ) else {
            return Ok(());
        };
        let seq = self
            .publisher
            .publish_with(header, 0, |_| ipc_types::CellCost::default())?;
        self.summary.updates += 1;
        self.summary.recomputed_pairs += applied.stats.recomputed_pairs;
        self.summary.apply_ns += applied.apply_ns;
        self.summary.update_ns += applied.update_ns;
        debug!(
            cost_seq = seq,
            map_seq = self.state.map_seq(),
            "snapshot-due update published"
        );
        Ok(())
    }

    fn maybe_verify(&mut self) {
        let every = self.config.verify_every;
        if every == 0 || self.summary.increments % every != 0 {
            return;
        }
        match self.state.verify() {
            Some(true) => self.summary.verified += 1,
            Some(false) => {
                self.summary.verified += 1;
                self.summary.verify_mismatches += 1;
                error!(
                    map_seq = self.state.map_seq(),
                    "selective update differs from a full rebuild"
                );
            }
            None => {}
        }
    }

    /// Replaces the map from `vctp/map/snapshot`, rebuilds the field and publishes
    /// a header-only `RESYNC | SNAPSHOT_DUE` update: receivers fetch the field from
    /// `vctp/cost/snapshot` (docs/ipc.md §5.2), so whole fields never pile up in the
    /// stream's sample pool.
    fn resync(&mut self, why: &'static str) -> Result<(), DaemonError> {
        self.needs_resync = true;
        self.last_resync_attempt = Some(Instant::now());
        let _span = debug_span!("resync", why).entered();
        let (header, cells) = match self.map_client.request(self.config.snapshot_timeout) {
            Ok(r) => r,
            Err(e) => {
                self.summary.failed_resyncs += 1;
                warn!(error = %e, why, "map snapshot failed; will retry");
                return Ok(());
            }
        };
        if ipc_types::snapshot::is_no_map_yet(&header, cells.len()) {
            info!(why, "upstream has no map yet");
            self.tracker.resync_to(0);
            self.needs_resync = false;
            return Ok(());
        }
        match self.state.load_snapshot(&header, &cells) {
            Ok(applied) => {
                self.tracker.resync_to(header.seq);
                self.needs_resync = false;
                self.summary.resyncs += 1;
                info!(why, map_seq = header.seq, "resynced from the map snapshot");
                self.publish_snapshot_due(&applied)?;
            }
            Err(e) => {
                self.summary.failed_resyncs += 1;
                warn!(error = %e, why, "map snapshot refused; will retry");
            }
        }
        Ok(())
    }

    /// Whether the last resync attempt is long enough ago for another one.
    fn resync_due(&self) -> bool {
        self.last_resync_attempt
            .is_none_or(|t| t.elapsed() >= RESYNC_MIN_INTERVAL)
    }

    /// Marks a resync as needed and does it now unless one was just attempted
    /// (then the interval retries it): bounded work under a flood of bad input.
    fn request_resync(&mut self, why: &'static str) -> Result<(), DaemonError> {
        self.needs_resync = true;
        if self.resync_due() {
            self.resync(why)?;
        }
        Ok(())
    }

    fn retry_resync(&mut self) -> Result<(), DaemonError> {
        if self.resync_due() && self.increments.publisher_count() > 0 {
            self.resync("retry")?;
        }
        Ok(())
    }

    fn serve_snapshots(&mut self) -> Result<(), DaemonError> {
        self.server.drain_events()?;
        if !self.server.has_requests()? {
            return Ok(());
        }
        let (header, len) = match (self.state.field(), self.state.map()) {
            (Some(field), Some(map)) => {
                let g = map.geometry();
                let rect = CellRect {
                    i0: 0,
                    j0: 0,
                    w: g.width,
                    h: g.height,
                };
                let h = self.state.update_header(
                    cost_flags::FULL | cost_flags::SNAPSHOT,
                    rect,
                    0,
                    0,
                    0,
                );
                (
                    h.map(|mut h| {
                        h.seq = self.publisher.last_seq();
                        h
                    }),
                    field.cells().len(),
                )
            }
            _ => (None, 0),
        };
        let answered = match (header, self.state.field()) {
            (Some(h), Some(field)) => self.server.serve_with(&h, len, |k| {
                field.cells().get(k).copied().unwrap_or_default()
            })?,
            _ => {
                let empty = ipc_types::CostUpdateHeader {
                    schema_version: ipc_types::PROTOCOL_VERSION,
                    flags: cost_flags::SNAPSHOT,
                    seq: self.publisher.last_seq(),
                    ..Default::default()
                };
                self.server
                    .serve_with(&empty, 0, |_| ipc_types::CellCost::default())?
            }
        };
        self.summary.snapshots_served += answered as u64;
        Ok(())
    }

    fn liveness(&mut self) -> Result<(), DaemonError> {
        self.last_liveness = Instant::now();
        self.publisher.update_connections()?;
        let cleaned = self.increments.try_cleanup_dead_nodes()
            + self.publisher.service().try_cleanup_dead_nodes().cleanups
            + self.server.try_cleanup_dead_nodes();
        if cleaned > 0 {
            info!(cleaned, "cleaned up dead nodes");
        }
        if !self.silence_logged
            && self.state.map().is_some()
            && self.last_sample.elapsed() >= self.config.silence_warning
        {
            self.silence_logged = true;
            info!(
                silent_s = self.last_sample.elapsed().as_secs(),
                publishers = self.increments.publisher_count(),
                "no increments for a while"
            );
        }
        Ok(())
    }
}
