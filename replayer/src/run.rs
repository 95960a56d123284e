//! The replay loop: validate, then publish on schedule while serving snapshots.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use ipc_types::transport::{
    attach_error, create_node, create_waitset, wait_once, MapSnapshotServer, Wake,
};
use mapper::recording::{read_recording, validate, Recording};
use mapper::Increment;
use tracing::{debug, info, warn};

use crate::config::ReplayerConfig;
use crate::error::ReplayerError;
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
    let mut player = Player {
        config: &config,
        shutdown,
        waitset: &waitset,
        source: &mut source,
        server: &server,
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
        }
    }
}
