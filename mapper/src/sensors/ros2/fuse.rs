//! A read [`Bag`] fused into map increments (docs/design.md §13): one fusion
//! batch, hence at most one increment, per scan in time order, on the grid that
//! covers every kept scan's points. Pure (the bag is already in memory).

use std::time::{Duration, Instant};

use super::{Bag, BagError, CloudPoint, ScanOutcome};
use crate::fusion::{Fusion, FusionError, FusionParams, Point, PointLabel};
use crate::survey::{ClassTable, ClassUse};
use terrain::Increment;

/// How a bag is fused.
#[derive(Debug, Clone, PartialEq)]
pub struct BagFuseParams {
    /// Grid resolution, m (default 0.2, the paper's cells).
    pub resolution_m: f32,
    /// Map ID of the produced map.
    pub map_id: u64,
    /// Fusion parameters.
    pub fusion: FusionParams,
}

impl Default for BagFuseParams {
    fn default() -> Self {
        Self {
            resolution_m: 0.2,
            map_id: 0x5643_5450_4241_4700, // "VCTPBAG\0"
            fusion: FusionParams::default(),
        }
    }
}

/// What a fused bag gave.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BagSummary {
    /// Point-cloud messages on the topic.
    pub scans_read: usize,
    /// Scans dropped because their transform to the map frame is missing.
    pub scans_dropped: usize,
    /// Points in all messages.
    pub points_read: u64,
    /// Points dropped: non-finite, in dropped scans, with a dropped label, or
    /// outside the grid / elevation range (fusion's count).
    pub points_dropped: u64,
    /// Of those, non-finite points.
    pub points_non_finite: u64,
    /// Increments produced.
    pub increments: usize,
    /// Observed cells of the final map.
    pub cells_observed: usize,
    /// Cells of the final map carrying an obstruction (stamped or source flag).
    pub cells_obstructed: usize,
    /// The map frame.
    pub frame: String,
    /// Wall time of the fusion (both passes).
    pub elapsed: Duration,
    /// One line per dropped scan (topic, index, stamp and why).
    pub warnings: Vec<String>,
}

/// Why a bag could not be fused.
#[derive(Debug, thiserror::Error)]
pub enum BagFuseError {
    /// The bag itself is malformed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// A label value has no entry in the class table's range.
    #[error(
        "{topic} message {index}: label {label} is above 255 (the class table's codes are 0–255)"
    )]
    Label {
        /// Topic.
        topic: String,
        /// Message index on the topic.
        index: usize,
        /// The value.
        label: u32,
    },
    /// No scan could be placed in the map frame.
    #[error(
        "no scan on {topic} has points in map frame {frame} ({dropped} of {scans} scans dropped)"
    )]
    Empty {
        /// Topic.
        topic: String,
        /// Map frame.
        frame: String,
        /// Scans dropped.
        dropped: usize,
        /// Scans read.
        scans: usize,
    },
    /// The points do not fit a grid.
    #[error("grid: {0}")]
    Grid(String),
    /// Fusion refused.
    #[error(transparent)]
    Fusion(#[from] FusionError),
}

/// A cloud point with its label mapped through `classes` (`None`: dropped).
pub fn fusion_point(p: &CloudPoint, classes: Option<&ClassTable>) -> Result<Option<Point>, u32> {
    let label = match (p.label, classes) {
        (Some(v), Some(table)) => {
            let code = u8::try_from(v).map_err(|_| v)?;
            match table.use_of(code) {
                ClassUse::Drop => return Ok(None),
                ClassUse::Label(l) => l,
            }
        }
        _ => PointLabel::Unlabelled,
    };
    Ok(Some(Point::labelled(p.x_m, p.y_m, p.z_m, label)))
}

/// Fuses every scan of `bag` (see the module docs). `classes` maps label values
/// (when the bag was read with a label field); `progress` gets (scans done, scans)
/// after each scan of the second pass.
pub fn fuse_bag(
    bag: &mut Bag,
    classes: Option<&ClassTable>,
    params: &BagFuseParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<Increment>, BagSummary, Fusion), BagFuseError> {
    let _span = tracing::info_span!("fuse_bag", topic = bag.topic(), scans = bag.len()).entered();
    let started = Instant::now();
    let n = bag.len();
    let mut summary = BagSummary {
        scans_read: n,
        frame: bag.frame().to_string(),
        ..BagSummary::default()
    };
    // Pass 1: the extent of every kept point (x, y, z min; x, y, z max).
    let mut bounds = [
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for k in 0..n {
        match bag.scan(k)? {
            ScanOutcome::Scan(s) => {
                for p in &s.points {
                    for (axis, v) in [p.x_m, p.y_m, p.z_m].into_iter().enumerate() {
                        bounds[axis] = bounds[axis].min(v);
                        bounds[axis + 3] = bounds[axis + 3].max(v);
                    }
                }
            }
            ScanOutcome::Dropped { .. } => {}
        }
    }
    if !bounds.iter().all(|b| b.is_finite()) {
        let dropped = (0..n)
            .filter(|&k| matches!(bag.scan(k), Ok(ScanOutcome::Dropped { .. })))
            .count();
        return Err(BagFuseError::Empty {
            topic: bag.topic().to_string(),
            frame: bag.frame().to_string(),
            dropped,
            scans: n,
        });
    }
    let geometry = crate::survey::read::grid_for_bounds(&bounds, params.resolution_m)
        .map_err(BagFuseError::Grid)?;
    let mut fusion = Fusion::new(geometry, params.map_id, params.fusion)?;
    // Pass 2: one batch per scan.
    let mut increments = Vec::new();
    let mut batch: Vec<Point> = Vec::new();
    for k in 0..n {
        match bag.scan(k)? {
            ScanOutcome::Dropped {
                index,
                stamp_ns,
                points,
                cause,
            } => {
                summary.scans_dropped += 1;
                summary.points_read += points as u64;
                summary.points_dropped += points as u64;
                let line = format!(
                    "{} message {index} (stamp {stamp_ns} ns) dropped: {cause}",
                    bag.topic()
                );
                tracing::warn!("{line}");
                summary.warnings.push(line);
            }
            ScanOutcome::Scan(s) => {
                summary.points_read += s.total as u64;
                summary.points_non_finite += s.non_finite as u64;
                summary.points_dropped += s.non_finite as u64;
                batch.clear();
                for p in &s.points {
                    match fusion_point(p, classes) {
                        Ok(Some(q)) => batch.push(q),
                        Ok(None) => summary.points_dropped += 1,
                        Err(label) => {
                            return Err(BagFuseError::Label {
                                topic: bag.topic().to_string(),
                                index: s.index,
                                label,
                            })
                        }
                    }
                }
                let out = fusion.add_batch(&batch, s.stamp_ns)?;
                summary.points_dropped += (out.stats.outside + out.stats.invalid) as u64;
                if let Some(inc) = out.increment {
                    increments.push(inc);
                }
            }
        }
        progress(k + 1, n);
    }
    let map = fusion.map();
    summary.increments = increments.len();
    summary.cells_observed = (0..map.geometry().len())
        .filter(|&k| map.geometry_observed(k))
        .count();
    summary.cells_obstructed = map.obstruction().iter().filter(|&&o| o).count();
    summary.elapsed = started.elapsed();
    Ok((increments, summary, fusion))
}
