//! The mapper's live mode (`mapper --points`, docs/ipc.md §9): subscribes to
//! `vctp/sensor/points`, fuses the valid samples queued at each wake-up as one
//! batch onto a grid given up front (publish deadband: docs/design.md §12) and
//! publishes the increment on `vctp/map/increments` while serving
//! `vctp/map/snapshot` — the same [`MapSource`] as the bag mode and the replayer.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ipc_types::transport::{
    attach_error, create_node, create_waitset, settings, wait_once, CountersPublisher,
    PointsSubscriber, Wake,
};
use tracing::{debug, info, warn};

use super::error::SourceError;
use super::source::MapSource;
use crate::fusion::{Fusion, FusionError, FusionParams, Point};
use crate::sensors::hygiene::{DropCounts, Filters, HygieneError};
use crate::sensors::live::{live_box_pose, to_map_points};
use terrain::grid::GridGeometry;

/// What the live mapper fuses onto and how it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveConfig {
    /// The map grid (a live sensor has no bounds known in advance).
    pub geometry: GridGeometry,
    /// Map ID of the produced map.
    pub map_id: u64,
    /// Fusion parameters.
    pub fusion: FusionParams,
    /// Which returns are kept (range limits, self box, crop; zero and non-finite
    /// returns are always dropped).
    pub filters: Filters,
    /// iceoryx2 prefix (`None` = the default).
    pub prefix: Option<String>,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Period of the WaitSet interval (shutdown-flag check).
    pub tick: Duration,
}

/// What a live run did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveSummary {
    /// Samples received.
    pub samples: u64,
    /// Samples refused (`PointsHeader::check` failed).
    pub bad_samples: u64,
    /// Points fused (in the grid, finite).
    pub points_used: u64,
    /// Points outside the grid, dropped.
    pub points_outside: u64,
    /// Points fusion refused (|z| beyond the elevation range), dropped.
    pub points_invalid: u64,
    /// Points dropped by the sensor hygiene, per cause (non-finite, zero, self
    /// box, range, crop).
    pub drops: DropCounts,
    /// Points with an undefined label (used unlabelled).
    pub bad_labels: u64,
    /// Increments published.
    pub published: u64,
    /// Snapshot requests answered.
    pub snapshots_served: u64,
}

/// Live counters (`vctp/stage/counters`); the drops per cause as `drop_…`.
impl ipc_types::CounterSource for LiveSummary {
    fn write_counters(
        &self,
        out: &mut ipc_types::StageCounters,
    ) -> Result<(), ipc_types::counters::CountersError> {
        let d = &self.drops;
        for (name, value) in [
            ("samples", self.samples),
            ("bad_samples", self.bad_samples),
            ("points_used", self.points_used),
            ("points_outside", self.points_outside),
            ("points_invalid", self.points_invalid),
            ("drop_non_finite", d.non_finite),
            ("drop_zero", d.zero),
            ("drop_self_box", d.self_box),
            ("drop_min_range", d.min_range),
            ("drop_max_range", d.max_range),
            ("drop_crop", d.crop),
            ("bad_labels", self.bad_labels),
            ("published", self.published),
            ("snapshots_served", self.snapshots_served),
        ] {
            out.push(name, value)?;
        }
        Ok(())
    }
}

/// Why the live mapper stopped.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// Fusion refused its parameters or grid.
    #[error("live mapper: {0}")]
    Fusion(#[from] FusionError),
    /// The hygiene filters are unusable for live points.
    #[error("live mapper: {0}")]
    Hygiene(#[from] HygieneError),
    /// Publishing, serving or subscribing failed.
    #[error(transparent)]
    Source(#[from] SourceError),
}

impl From<ipc_types::TransportError> for LiveError {
    fn from(e: ipc_types::TransportError) -> Self {
        Self::Source(SourceError::Transport(e))
    }
}

/// Most samples fused as one catch-up batch: the subscriber's buffer depth, so a
/// batch is what was queued, never what a faster publisher adds while it drains.
const BATCH_MAX_SAMPLES: u32 = 8;
/// Most points in one catch-up batch (one maximum-size sample; a batch stops after
/// the sample that reaches it): memory stays bounded whatever the publisher sends
/// (`tests/tests/hostile_publishers.rs`).
const BATCH_MAX_POINTS: usize = ipc_types::points::MAX_POINTS_PER_SAMPLE;

/// Runs the live mapper until `shutdown` is set or SIGINT/SIGTERM arrives.
pub fn run_live(config: &LiveConfig, shutdown: &AtomicBool) -> Result<LiveSummary, LiveError> {
    let box_pose = live_box_pose(&config.filters)?;
    let mut fusion = Fusion::new(config.geometry, config.map_id, config.fusion)?;
    let node = create_node(&config.node_name, config.prefix.as_deref())?;
    let (mut source, server) = MapSource::create(&node)?;
    let points = PointsSubscriber::create(&node, &settings::SENSOR_POINTS)?;
    let mut counters = CountersPublisher::create(&node, &config.node_name)?;
    let waitset = create_waitset()?;
    let _request_guard = waitset
        .attach_notification(server.listener())
        .map_err(attach_error)?;
    let _points_guard = waitset
        .attach_notification(points.listener())
        .map_err(attach_error)?;
    let _tick_guard = waitset.attach_interval(config.tick).map_err(attach_error)?;
    info!(geometry = ?config.geometry, "live mapper up; waiting for vctp/sensor/points");
    let mut summary = LiveSummary::default();
    let (mut batch, mut scan): (Vec<Point>, Vec<Point>) = (Vec::new(), Vec::new());
    while !shutdown.load(Ordering::Relaxed) {
        source.serve(&server)?;
        summary.snapshots_served = source.served();
        counters.publish_due(&summary);
        points.drain_events()?;
        // Every sample queued now is fused as one batch (the accumulators do not
        // depend on how returns are cut into batches): a mapper that fell behind
        // catches up with one surface rebuild and one increment, stamped with the
        // newest sample's time, instead of publishing stale increments one by one.
        let mut newest_stamp_ns = None;
        let mut merged = 0u32;
        batch.clear();
        // A full batch (good or bad samples alike count) leaves the rest queued and
        // skips the wait below.
        let mut taken = 0u32;
        while taken < BATCH_MAX_SAMPLES && batch.len() < BATCH_MAX_POINTS {
            let Some(sample) = points.receive()? else {
                break;
            };
            taken += 1;
            summary.samples += 1;
            let header = *sample.user_header();
            let counts = match to_map_points(
                &header,
                sample.payload(),
                &config.filters,
                box_pose,
                &mut scan,
            ) {
                Ok(c) => c,
                Err(e) => {
                    summary.bad_samples += 1;
                    warn!(
                        seq = header.seq,
                        bad = summary.bad_samples,
                        "sample dropped: {e}"
                    );
                    continue;
                }
            };
            drop(sample);
            summary.bad_labels += counts.bad_labels as u64;
            summary.drops.add(&counts.drops);
            batch.extend_from_slice(&scan);
            newest_stamp_ns =
                Some(newest_stamp_ns.map_or(header.stamp_ns, |t: u64| t.max(header.stamp_ns)));
            merged += 1;
        }
        let full = taken >= BATCH_MAX_SAMPLES || batch.len() >= BATCH_MAX_POINTS;
        if let Some(stamp_ns) = newest_stamp_ns {
            let outcome = fusion.add_batch(&batch, stamp_ns)?;
            let s = outcome.stats;
            summary.points_used += s.used as u64;
            summary.points_outside += s.outside as u64;
            summary.points_invalid += s.invalid as u64;
            if s.outside + s.invalid > 0 {
                debug!(outside = s.outside, invalid = s.invalid, "points dropped");
            }
            if let Some(inc) = outcome.increment {
                let index = summary.published as usize;
                let seq = source.publish(index, &inc.header, &inc.cells)?;
                summary.published += 1;
                debug!(
                    seq,
                    samples = merged,
                    cells = s.cells_changed,
                    "increment published"
                );
            }
        }
        if full {
            continue;
        }
        if wait_once(&waitset, config.tick)? == Wake::Terminate {
            info!("termination signal received");
            break;
        }
    }
    summary.snapshots_served = source.served();
    counters.publish_final(&summary);
    info!(?summary, "live mapper done");
    Ok(summary)
}
