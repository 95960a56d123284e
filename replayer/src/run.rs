//! The replay loop: validate, then publish on schedule while serving snapshots.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use ipc_types::transport::{
    attach_error, create_node, create_waitset, wait_once, MapSnapshotServer, PoseSubscriber, Wake,
};
use mapper::recording::{read_recording, validate, Recording};
use mapper::Increment;
use tracing::{debug, info, warn};

use crate::config::ReplayerConfig;
use crate::error::ReplayerError;
use crate::gate::Gate;
use crate::schedule::due_offset;
use crate::source::MapSource;

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReplaySummary {
    /// Increments published.
    pub published: u64,
    /// Increments in the recording.
    pub total: u64,
    /// The last `seq` published (0 if none).
    pub last_seq: u64,
    /// Snapshot requests answered.
    pub snapshots_served: u64,
    /// Whether shutdown was requested before every increment was published.
    pub stopped_early: bool,
}

/// Reads the recording in `path` and validates it completely (every increment
/// applied to a scratch map); every error names the file and the increment.
pub fn load(path: &Path) -> Result<Recording, ReplayerError> {
    let recording = read_recording(path)?;
    validate(&recording).map_err(|e| e.in_file(path))?;
    Ok(recording)
}

/// Plays `config.map_path` (see the crate docs). Returns when every increment is
/// published and `exit_after_done` has passed, or when `shutdown` is set or a
/// SIGINT/SIGTERM arrives. Nothing is published if the recording is invalid.
pub fn run(config: ReplayerConfig, shutdown: &AtomicBool) -> Result<ReplaySummary, ReplayerError> {
    if !(config.rate.is_finite() && config.rate >= 0.0) {
        return Err(ReplayerError::Config(format!(
            "rate {} must be finite and >= 0 (0 = as fast as possible)",
            config.rate
        )));
    }
    if config.tick.is_zero() {
        return Err(ReplayerError::Config("tick must be > 0".into()));
    }
    let recording = load(&config.map_path)?;
    info!(
        path = %config.map_path.display(),
        increments = recording.increments.len(),
        "recording validated"
    );
    let node = create_node(&config.node_name, config.prefix.as_deref())?;
    let (mut source, server) = MapSource::create(&node)?;
    let waitset = create_waitset()?;
    let _request_guard = waitset
        .attach_notification(server.listener())
        .map_err(attach_error)?;
    let _tick_guard = waitset.attach_interval(config.tick).map_err(attach_error)?;
    let poses = match config.sensor_range_m {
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
        config: &config,
        shutdown,
        waitset: &waitset,
        source: &mut source,
        server: &server,
        poses: poses.as_ref(),
        vehicle_xy_m: None,
    };
    let summary = player.play(&recording.increments)?;
    info!(?summary, "replayer done");
    Ok(summary)
}

struct Player<'a> {
    config: &'a ReplayerConfig,
    shutdown: &'a AtomicBool,
    waitset: &'a WaitSet<ipc::Service>,
    source: &'a mut MapSource,
    server: &'a MapSnapshotServer,
    /// The vehicle's pose stream, when increments are gated by sensor range.
    poses: Option<&'a PoseSubscriber>,
    /// The vehicle's newest position, m.
    vehicle_xy_m: Option<(f64, f64)>,
}

impl Player<'_> {
    fn play(&mut self, increments: &[Increment]) -> Result<ReplaySummary, ReplayerError> {
        let mut summary = ReplaySummary {
            total: increments.len() as u64,
            ..ReplaySummary::default()
        };
        if !self.wait_for_subscribers()?
            || !self.idle_until(Some(Instant::now() + self.config.start_delay))?
        {
            summary.stopped_early = true;
            summary.snapshots_served = self.source.served();
            return Ok(summary);
        }
        let t0 = Instant::now();
        let first_ns = increments.first().map_or(0, |i| i.header.stamp_ns);
        if let Some(range_m) = self.config.sensor_range_m {
            self.play_gated(increments, range_m, t0, first_ns, &mut summary)?;
        } else {
            self.play_timed(increments, t0, first_ns, &mut summary)?;
        }
        if !summary.stopped_early {
            info!(
                published = summary.published,
                "all increments published; serving snapshots"
            );
            let until = self.config.exit_after_done.map(|d| Instant::now() + d);
            self.idle_until(until)?;
        }
        summary.snapshots_served = self.source.served();
        Ok(summary)
    }

    /// Publishes every increment at its recorded time (scaled by the rate); sets
    /// `summary.stopped_early` on shutdown.
    fn play_timed(
        &mut self,
        increments: &[Increment],
        t0: Instant,
        first_ns: u64,
        summary: &mut ReplaySummary,
    ) -> Result<(), ReplayerError> {
        for (index, inc) in increments.iter().enumerate() {
            let due = t0 + due_offset(first_ns, inc.header.stamp_ns, self.config.rate);
            if !self.idle_until(Some(due))? {
                summary.stopped_early = true;
                break;
            }
            let seq = self.source.publish(index, &inc.header, &inc.cells)?;
            summary.published += 1;
            summary.last_seq = seq;
            debug!(index, seq, cells = inc.cells.len(), "increment published");
        }
        Ok(())
    }

    /// Publishes the increments as the gate lets them (sensor range, docs in
    /// `crate::gate`); sets `summary.stopped_early` on shutdown.
    fn play_gated(
        &mut self,
        increments: &[Increment],
        range_m: f64,
        t0: Instant,
        first_ns: u64,
        summary: &mut ReplaySummary,
    ) -> Result<(), ReplayerError> {
        let mut gate = Gate::new(increments.iter().map(|i| &i.header), range_m);
        let rate = self.config.rate;
        let due_at = |k: usize| {
            t0 + increments.get(k).map_or(Duration::ZERO, |i| {
                due_offset(first_ns, i.header.stamp_ns, rate)
            })
        };
        let mut held_logged = vec![false; increments.len()];
        info!(range_m, "increments gated by the vehicle's sensor range");
        while !gate.done() {
            let now = Instant::now();
            let ready = self
                .vehicle_xy_m
                .and_then(|xy| gate.next_ready(xy, |k| due_at(k) <= now));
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
                if !self.idle_until(Some(Instant::now() + self.config.tick))? {
                    summary.stopped_early = true;
                    return Ok(());
                }
                continue;
            };
            let inc = &increments[k];
            let seq = self.source.publish(k, &inc.header, &inc.cells)?;
            gate.mark_published(k);
            summary.published += 1;
            summary.last_seq = seq;
            info!(index = k, seq, "increment published (vehicle in range)");
        }
        Ok(())
    }

    fn wait_for_subscribers(&mut self) -> Result<bool, ReplayerError> {
        let wanted = self.config.wait_subscribers;
        if wanted == 0 {
            return Ok(true);
        }
        let give_up = Instant::now() + self.config.wait_timeout;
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
    fn idle_until(&mut self, deadline: Option<Instant>) -> Result<bool, ReplayerError> {
        loop {
            if self.shutdown.load(Ordering::Relaxed) {
                return Ok(false);
            }
            self.source.serve(self.server)?;
            let now = Instant::now();
            let timeout = match deadline {
                Some(d) if d <= now => return Ok(true),
                Some(d) => (d - now).min(self.config.tick),
                None => self.config.tick,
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
