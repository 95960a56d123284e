//! The playback loop of a map source: publish a sequence of increments at their
//! stamps (scaled by a rate, or as fast as possible) while answering snapshot
//! requests, then keep serving until shutdown. The replayer plays a recording
//! with it, the mapper process the increments it fused from a bag; to costd and
//! plannerd both are the same map source.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use ipc_types::transport::{
    attach_error, create_node, create_waitset, wait_once, CountersPublisher, MapSnapshotServer,
    PoseSubscriber, Wake,
};
use tracing::{debug, info, warn};

use super::error::SourceError;
use super::gate::Gate;
use super::schedule::due_offset;
use super::source::MapSource;
use terrain::Increment;

/// How a sequence of increments is played.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayParams {
    /// iceoryx2 prefix (`None` = [`ipc_types::transport::DEFAULT_PREFIX`]).
    pub prefix: Option<String>,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Playback speed: 1.0 = recorded speed, 2.0 = twice as fast, 0 = as fast as
    /// possible. Must be finite and ≥ 0.
    pub rate: f64,
    /// Wait before the first increment (after the services are up).
    pub start_delay: Duration,
    /// Before playing, wait until at least this many subscribers are connected to
    /// `vctp/map/increments` (0 = do not wait), for at most `wait_timeout`.
    pub wait_subscribers: usize,
    /// Bound of the subscriber wait.
    pub wait_timeout: Duration,
    /// After the last increment, keep serving snapshots this long and then return;
    /// `None` = until shutdown.
    pub exit_after_done: Option<Duration>,
    /// Period of the WaitSet interval (shutdown-flag check).
    pub tick: Duration,
    /// With a vehicle on `vctp/vehicle/pose`: publish each increment only once the
    /// vehicle is within this range of its patch, m ([`super::gate`]); `None` =
    /// recorded times only.
    pub sensor_range_m: Option<f64>,
    /// Progress file: resume after the increment an earlier incarnation published
    /// last ([`super::resume`]); `None` = always play from the first.
    pub resume: Option<std::path::PathBuf>,
}

impl Default for PlayParams {
    fn default() -> Self {
        Self {
            prefix: None,
            node_name: "map-source".to_string(),
            rate: 1.0,
            start_delay: Duration::ZERO,
            wait_subscribers: 0,
            wait_timeout: Duration::from_secs(10),
            exit_after_done: None,
            tick: Duration::from_millis(100),
            sensor_range_m: None,
            resume: None,
        }
    }
}

/// What a playback did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlaySummary {
    /// Increments published.
    pub published: u64,
    /// Increments to play.
    pub total: u64,
    /// The last `seq` published (0 if none).
    pub last_seq: u64,
    /// Snapshot requests answered.
    pub snapshots_served: u64,
    /// Whether shutdown was requested before every increment was published.
    pub stopped_early: bool,
}

ipc_types::counter_source!(PlaySummary {
    published,
    total,
    last_seq,
    snapshots_served,
    stopped_early,
});

/// Checks the parameters [`play`] needs.
pub fn check_params(params: &PlayParams) -> Result<(), SourceError> {
    if !(params.rate.is_finite() && params.rate >= 0.0) {
        return Err(SourceError::Params(format!(
            "rate {} must be finite and >= 0 (0 = as fast as possible)",
            params.rate
        )));
    }
    if params.tick.is_zero() {
        return Err(SourceError::Params("tick must be > 0".into()));
    }
    if params.resume.is_some() && params.sensor_range_m.is_some() {
        return Err(SourceError::Params(
            "resume is for timed playback, not with a sensor range".into(),
        ));
    }
    if let Some(r) = params.sensor_range_m {
        if !(r.is_finite() && r > 0.0) {
            return Err(SourceError::Params(format!(
                "sensor range {r} m must be finite and > 0"
            )));
        }
    }
    Ok(())
}

/// Creates the node and the map source's services and plays `increments` (see the
/// module docs). Returns when every increment is published and `exit_after_done`
/// has passed, or when `shutdown` is set or a SIGINT/SIGTERM arrives.
pub fn play(
    params: &PlayParams,
    increments: &[Increment],
    shutdown: &AtomicBool,
) -> Result<PlaySummary, SourceError> {
    check_params(params)?;
    let node = create_node(&params.node_name, params.prefix.as_deref())?;
    let (mut source, server) = MapSource::create(&node)?;
    let waitset = create_waitset()?;
    let _request_guard = waitset
        .attach_notification(server.listener())
        .map_err(attach_error)?;
    let _tick_guard = waitset.attach_interval(params.tick).map_err(attach_error)?;
    let poses = match params.sensor_range_m {
        Some(_) => Some(PoseSubscriber::create(&node)?),
        None => None,
    };
    let _pose_guard = match &poses {
        Some(p) => Some(
            waitset
                .attach_notification(p.listener())
                .map_err(attach_error)?,
        ),
        None => None,
    };
    let mut player = Player {
        params,
        shutdown,
        waitset: &waitset,
        source: &mut source,
        server: &server,
        poses: poses.as_ref(),
        vehicle_xy_m: None,
        summary: PlaySummary {
            total: increments.len() as u64,
            ..PlaySummary::default()
        },
        counters: CountersPublisher::create(&node, &params.node_name)?,
    };
    let summary = player.play(increments)?;
    player.counters.publish_final(&summary);
    info!(?summary, "playback done");
    Ok(summary)
}

struct Player<'a> {
    params: &'a PlayParams,
    shutdown: &'a AtomicBool,
    waitset: &'a WaitSet<ipc::Service>,
    source: &'a mut MapSource,
    server: &'a MapSnapshotServer,
    /// The vehicle's pose stream, when increments are gated by sensor range.
    poses: Option<&'a PoseSubscriber>,
    /// The vehicle's newest position, m.
    vehicle_xy_m: Option<(f64, f64)>,
    /// What was played so far (published live on `vctp/stage/counters`).
    summary: PlaySummary,
    counters: CountersPublisher,
}

impl Player<'_> {
    fn play(&mut self, increments: &[Increment]) -> Result<PlaySummary, SourceError> {
        if !self.wait_for_subscribers()?
            || !self.idle_until(Some(Instant::now() + self.params.start_delay))?
        {
            self.summary.stopped_early = true;
            self.summary.snapshots_served = self.source.served();
            return Ok(self.summary);
        }
        let t0 = Instant::now();
        let first_ns = increments.first().map_or(0, |i| i.header.stamp_ns);
        if let Some(range_m) = self.params.sensor_range_m {
            self.play_gated(increments, range_m, t0, first_ns)?;
        } else {
            self.play_timed(increments, t0, first_ns)?;
        }
        if !self.summary.stopped_early {
            info!(
                published = self.summary.published,
                "all increments published; serving snapshots"
            );
            let until = self.params.exit_after_done.map(|d| Instant::now() + d);
            self.idle_until(until)?;
        }
        self.summary.snapshots_served = self.source.served();
        Ok(self.summary)
    }

    /// Publishes every increment at its recorded time (scaled by the rate); sets
    /// `self.summary.stopped_early` on shutdown.
    fn play_timed(
        &mut self,
        increments: &[Increment],
        t0: Instant,
        first_ns: u64,
    ) -> Result<(), SourceError> {
        let resume = self.params.resume.as_deref();
        let done = resume.and_then(super::resume::read_progress);
        let (skip, first_ns) = match done.filter(|&k| k < increments.len()) {
            Some(last) => {
                // An earlier incarnation published up to `last`: the map as of then
                // in one NEW_MAP increment, the rest timed from it.
                let inc = super::resume::resume_increment(increments, last)?;
                let seq = self.source.publish(last, &inc.header, &inc.cells)?;
                self.summary.published += 1;
                self.summary.last_seq = seq;
                info!(last, seq, "resumed: the map as of that increment published");
                (last + 1, inc.header.stamp_ns)
            }
            None => (0, first_ns),
        };
        for (index, inc) in increments.iter().enumerate().skip(skip) {
            let due = t0 + due_offset(first_ns, inc.header.stamp_ns, self.params.rate);
            if !self.idle_until(Some(due))? {
                self.summary.stopped_early = true;
                break;
            }
            let seq = self.source.publish(index, &inc.header, &inc.cells)?;
            self.summary.published += 1;
            self.summary.last_seq = seq;
            if let Some(path) = resume {
                super::resume::write_progress(path, index)?;
            }
            debug!(index, seq, cells = inc.cells.len(), "increment published");
        }
        Ok(())
    }

    /// Publishes the increments as the gate lets them (sensor range, docs in
    /// `super::gate`); sets `self.summary.stopped_early` on shutdown.
    fn play_gated(
        &mut self,
        increments: &[Increment],
        range_m: f64,
        t0: Instant,
        first_ns: u64,
    ) -> Result<(), SourceError> {
        let mut gate = Gate::new(increments.iter().map(|i| &i.header), range_m);
        let rate = self.params.rate;
        let due_at = |k: usize| {
            t0 + increments.get(k).map_or(Duration::ZERO, |i| {
                due_offset(first_ns, i.header.stamp_ns, rate)
            })
        };
        let mut held_logged = vec![false; increments.len()];
        info!(range_m, "increments gated by the vehicle's sensor range");
        while !gate.done() {
            let now = Instant::now();
            let ready = gate.next_ready(self.vehicle_xy_m, |k| due_at(k) <= now);
            let Some(k) = ready else {
                // Note the first increment that waits for the vehicle, once.
                if let Some(xy) = self.vehicle_xy_m {
                    if let Some(k) = (0..increments.len()).find(|&k| {
                        !held_logged[k]
                            && !gate.is_published(k)
                            && due_at(k) <= now
                            && !gate.in_range(k, xy)
                    }) {
                        held_logged[k] = true;
                        info!(
                            index = k,
                            distance_m = gate.distance_m(k, xy).unwrap_or(f64::NAN),
                            "increment held until the vehicle is in sensor range"
                        );
                    }
                }
                if !self.idle_until(Some(Instant::now() + self.params.tick))? {
                    self.summary.stopped_early = true;
                    return Ok(());
                }
                continue;
            };
            let inc = &increments[k];
            let seq = self.source.publish(k, &inc.header, &inc.cells)?;
            gate.mark_published(k);
            self.summary.published += 1;
            self.summary.last_seq = seq;
            info!(index = k, seq, "increment published (vehicle in range)");
        }
        Ok(())
    }

    fn wait_for_subscribers(&mut self) -> Result<bool, SourceError> {
        let wanted = self.params.wait_subscribers;
        if wanted == 0 {
            return Ok(true);
        }
        let give_up = Instant::now() + self.params.wait_timeout;
        loop {
            let connected = self.source.subscriber_count();
            if connected >= wanted {
                info!(connected, "subscribers connected");
                return Ok(true);
            }
            if Instant::now() >= give_up {
                warn!(
                    connected,
                    wanted, "subscriber wait timed out; playing anyway"
                );
                return Ok(true);
            }
            let step = (Instant::now() + Duration::from_millis(20)).min(give_up);
            if !self.idle_until(Some(step))? {
                return Ok(false);
            }
        }
    }

    /// Serves requests and liveness until `deadline` (`None` = until shutdown).
    /// Returns `false` when shutdown was requested.
    fn idle_until(&mut self, deadline: Option<Instant>) -> Result<bool, SourceError> {
        loop {
            if self.shutdown.load(Ordering::Relaxed) {
                return Ok(false);
            }
            self.source.serve(self.server)?;
            self.summary.snapshots_served = self.source.served();
            self.counters.publish_due(&self.summary);
            let now = Instant::now();
            let timeout = match deadline {
                Some(d) if d <= now => return Ok(true),
                Some(d) => (d - now).min(self.params.tick),
                None => self.params.tick,
            };
            if wait_once(self.waitset, timeout)? == Wake::Terminate {
                info!("termination signal received");
                self.shutdown.store(true, Ordering::Relaxed);
                return Ok(false);
            }
            if let Some(poses) = self.poses {
                match poses.take_newest() {
                    Ok(b) => {
                        if let Some(p) = b.newest.filter(|p| p.is_usable()) {
                            self.vehicle_xy_m = Some((p.x_m, p.y_m));
                        }
                    }
                    Err(e) => warn!("{e}"),
                }
            }
        }
    }
}
