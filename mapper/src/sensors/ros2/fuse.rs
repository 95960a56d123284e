//! A read [`Bag`] fused into map increments (docs/design.md §13): one fusion
//! batch, hence at most one increment, per scan in time order, on the grid that
//! covers every kept point (after the hygiene filters and the label table). Each
//! pass streams the bag's scans from its storage ([`Bag::for_each_scan`]).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use super::{Bag, BagError, CloudPoint, ScanDropCause, ScanOutcome};
use crate::fusion::{Fusion, FusionError, FusionParams, Point, PointLabel};
use crate::sensors::hygiene::{DropCounts, Filters, Hygiene, HygieneError};
use crate::survey::{ClassTable, ClassUse};
use terrain::Increment;

/// How a bag is fused.
#[derive(Debug, Clone, PartialEq)]
pub struct BagFuseParams {
    /// Grid resolution, m (default 0.2, the paper's cells).
    pub resolution_m: f32,
    /// Map ID of the produced map.
    pub map_id: u64,
    /// Fusion parameters (with `start_fill` for `--start-fill`).
    pub fusion: FusionParams,
    /// Which returns are kept (`--min-range`, `--max-range`, `--self-box`, `--crop`).
    pub hygiene: Hygiene,
}

impl Default for BagFuseParams {
    fn default() -> Self {
        Self {
            resolution_m: 0.2,
            map_id: 0x5643_5450_4241_4700, // "VCTPBAG\0"
            fusion: FusionParams::default(),
            hygiene: Hygiene::default(),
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
    /// Scans placed by holding a transform's end sample (`--tf-tolerance`).
    pub scans_held: usize,
    /// The largest hold, s (0 when none).
    pub max_held_s: f64,
    /// Dropped scans per cause kind ([`ScanDropCause::kind`]).
    pub scan_drop_causes: BTreeMap<String, usize>,
    /// Points in all messages.
    pub points_read: u64,
    /// Points fused into a cell.
    pub points_used: u64,
    /// Points dropped, all causes: in dropped scans, hygiene, labels, outside the
    /// grid / elevation range.
    pub points_dropped: u64,
    /// Points of the dropped scans.
    pub points_in_dropped_scans: u64,
    /// Points dropped by the hygiene filters, per cause.
    pub point_drops: DropCounts,
    /// Points dropped by the label table.
    pub points_dropped_label: u64,
    /// Points fusion refused (outside the grid, |z| beyond the elevation range).
    pub points_dropped_fusion: u64,
    /// Returns above the body band (overhead wires, canopy; support-surface model
    /// only): kept in the map's counts, never obstructing.
    pub overhead_returns: u64,
    /// Increments produced.
    pub increments: usize,
    /// Observed cells of the final map (inferred start-patch cells included).
    pub cells_observed: usize,
    /// Of those, cells filled by the start patch (inferred).
    pub cells_inferred: usize,
    /// Cells of the final map carrying an obstruction (stamped or source flag).
    pub cells_obstructed: usize,
    /// The grid: origin x, y (m), width, height (cells), resolution (m).
    pub grid: (f64, f64, u32, u32, f32),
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
    /// The hygiene flags are unusable.
    #[error(transparent)]
    Hygiene(#[from] HygieneError),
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
        "every scan on {topic} was dropped ({dropped} of {scans}), none has a transform into map \
         frame {frame}: {causes}{hints}"
    )]
    NoScan {
        /// Topic.
        topic: String,
        /// Map frame.
        frame: String,
        /// Scans dropped.
        dropped: usize,
        /// Scans read.
        scans: usize,
        /// The causes (the first scan's in full, then counts per kind).
        causes: String,
        /// What would place the scans, each after "; ": a map frame that places
        /// every scan, the `--tf-tolerance` that would by holding the nearest
        /// transform (with how far that transform moves over the span).
        hints: String,
    },
    /// Scans were placed but every point was dropped.
    #[error(
        "every point on {topic} was dropped ({points} points in {scans} placed scans): {causes}"
    )]
    NoPoint {
        /// Topic.
        topic: String,
        /// Points of the placed scans.
        points: u64,
        /// Placed scans.
        scans: usize,
        /// Counts per cause.
        causes: String,
    },
    /// The points do not fit a grid.
    #[error("grid: {0} (or keep fewer points: --max-range M, --crop X0,Y0,W,H)")]
    Grid(String),
    /// Fusion refused.
    #[error(transparent)]
    Fusion(#[from] FusionError),
    /// The increments could not be written.
    #[error("cannot write the increments")]
    Write(#[source] terrain::recording::RecordingError),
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

fn label_error(bag: &Bag, index: usize, label: u32) -> BagFuseError {
    BagFuseError::Label {
        topic: bag.topic().to_string(),
        index,
        label,
    }
}

/// The per-kind counts as `kind N` items.
fn describe_causes(causes: &BTreeMap<String, usize>) -> String {
    causes
        .iter()
        .map(|(k, n)| format!("{k}: {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The hints of [`BagFuseError::NoScan`]: a map frame that places every scan, and
/// the `--tf-tolerance` that would place them when the widest time gap (`widest`:
/// parent, child, before the first sample, s) is known.
fn no_scan_hints(bag: &mut Bag, widest: Option<(String, String, bool, f64)>) -> String {
    let mut hints = String::new();
    if let Some(f) = bag.suggest_frame() {
        hints.push_str(&format!("; --frame {f} places every scan"));
    }
    if let Some((parent, child, before, gap_s)) = widest {
        // Rounded up to 0.1 s so the printed value places the scan.
        let tolerance_s = (gap_s * 10.0).ceil() / 10.0;
        let span_ns = (tolerance_s * 1e9) as u64;
        hints.push_str(&format!(
            "; --tf-tolerance {tolerance_s:.1} places them by holding transform {} (only right \
             if the frames did not move in that time)",
            hold_span(bag, &parent, &child, before, span_ns)
        ));
    }
    hints
}

/// `parent -> child`'s end sample held for `gap_ns`, in words, with how far that
/// transform moves over the same span of its samples (the evidence that holding it
/// is right: a robot standing still before it starts logging poses).
fn hold_span(bag: &Bag, parent: &str, child: &str, before_first: bool, gap_ns: u64) -> String {
    let gap_s = gap_ns as f64 * 1e-9;
    let (end, side) = if before_first {
        ("first", "before")
    } else {
        ("last", "after")
    };
    let moves =
        bag.tf()
            .drift(child, before_first, gap_ns)
            .map_or(String::new(), |(d_m, a_rad)| {
                format!(
                    "; over its {end} {gap_s:.1} s it moves {d_m:.2} m and {:.1}°",
                    a_rad.to_degrees()
                )
            });
    format!("{parent} -> {child} {gap_s:.3} s {side} its {end} sample{moves}")
}

/// Fuses every scan of `bag` (see the module docs) into increments held in
/// memory; [`fuse_bag_into`] hands them over one at a time instead.
pub fn fuse_bag(
    bag: &mut Bag,
    classes: Option<&ClassTable>,
    params: &BagFuseParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<Increment>, BagSummary, Fusion), BagFuseError> {
    let mut increments = Vec::new();
    let (summary, fusion) = fuse_bag_into(bag, classes, params, progress, &mut |inc| {
        increments.push(inc);
        Ok(())
    })?;
    Ok((increments, summary, fusion))
}

/// Fuses every scan of `bag` (see the module docs), each increment to `sink` as
/// it is made (its error ends the fusion). `classes` maps label values (when the
/// bag was read with a label field); `progress` gets (scans done, scans) after
/// each scan of the second pass.
pub fn fuse_bag_into(
    bag: &mut Bag,
    classes: Option<&ClassTable>,
    params: &BagFuseParams,
    progress: &mut dyn FnMut(usize, usize),
    sink: &mut dyn FnMut(Increment) -> Result<(), BagFuseError>,
) -> Result<(BagSummary, Fusion), BagFuseError> {
    let _span = tracing::info_span!("fuse_bag", topic = bag.topic(), scans = bag.len()).entered();
    let started = Instant::now();
    let filters: Filters = params.hygiene.resolve()?;
    let n = bag.len();
    let mut summary = BagSummary {
        scans_read: n,
        frame: bag.frame().to_string(),
        ..BagSummary::default()
    };
    // Pass 1: the extent of every kept point (x, y, z min; x, y, z max), and the
    // dropped scans with their causes.
    let mut bounds = [
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut first_cause: Option<ScanDropCause> = None;
    // The widest time gap of a dropped scan: (parent, child, before first, s).
    let mut widest: Option<(String, String, bool, f64)> = None;
    let (mut placed, mut placed_points) = (0usize, 0u64);
    let mut pass1_drops = DropCounts::default();
    let mut pass1_label = 0u64;
    bag.for_each_scan(&filters, &mut |bag, _, outcome| {
        match outcome {
            ScanOutcome::Scan(s) => {
                placed += 1;
                placed_points += s.total as u64;
                if let Some(h) = &s.held {
                    summary.scans_held += 1;
                    summary.max_held_s = summary.max_held_s.max(h.gap_ns as f64 * 1e-9);
                    let line = format!(
                        "{} message {} placed with --tf-tolerance, holding transform {}",
                        bag.topic(),
                        s.index,
                        hold_span(bag, &h.parent, &h.child, h.before_first, h.gap_ns)
                    );
                    tracing::warn!("{line}");
                    summary.warnings.push(line);
                }
                pass1_drops.add(&s.drops);
                for p in &s.points {
                    match fusion_point(p, classes) {
                        Ok(Some(_)) => {}
                        Ok(None) => {
                            pass1_label += 1;
                            continue;
                        }
                        Err(label) => return Err(label_error(bag, s.index, label)),
                    }
                    for (axis, v) in [p.x_m, p.y_m, p.z_m].into_iter().enumerate() {
                        bounds[axis] = bounds[axis].min(v);
                        bounds[axis + 3] = bounds[axis + 3].max(v);
                    }
                }
            }
            ScanOutcome::Dropped {
                index,
                stamp_ns,
                frame_id,
                points,
                cause,
            } => {
                summary.scans_dropped += 1;
                *summary
                    .scan_drop_causes
                    .entry(cause.kind().to_string())
                    .or_insert(0) += 1;
                let line = format!(
                    "{} message {index} (frame {frame_id}, stamp {stamp_ns} ns, {points} points) \
                     dropped: {cause}",
                    bag.topic()
                );
                tracing::warn!("{line}");
                summary.warnings.push(line);
                if let ScanDropCause::BeforeFirst {
                    parent,
                    child,
                    gap_s,
                }
                | ScanDropCause::AfterLast {
                    parent,
                    child,
                    gap_s,
                } = &cause
                {
                    if widest.as_ref().is_none_or(|w| *gap_s > w.3) {
                        let before = matches!(cause, ScanDropCause::BeforeFirst { .. });
                        widest = Some((parent.clone(), child.clone(), before, *gap_s));
                    }
                }
                first_cause.get_or_insert(cause);
            }
        }
        Ok::<(), BagFuseError>(())
    })?;
    if placed == 0 {
        let first = first_cause.map_or_else(String::new, |c| c.to_string());
        let causes = if summary.scans_dropped > 1 {
            format!(
                "{first} (per cause: {})",
                describe_causes(&summary.scan_drop_causes)
            )
        } else {
            first
        };
        return Err(BagFuseError::NoScan {
            topic: bag.topic().to_string(),
            frame: bag.frame().to_string(),
            dropped: summary.scans_dropped,
            scans: n,
            causes,
            hints: no_scan_hints(bag, widest),
        });
    }
    if !bounds.iter().all(|b| b.is_finite()) {
        let mut causes = pass1_drops.describe();
        if pass1_label > 0 {
            causes.push_str(&format!(", label table {pass1_label}"));
        }
        return Err(BagFuseError::NoPoint {
            topic: bag.topic().to_string(),
            points: placed_points,
            scans: placed,
            causes,
        });
    }
    let geometry = crate::survey::read::grid_for_bounds(&bounds, params.resolution_m)
        .map_err(BagFuseError::Grid)?;
    summary.grid = (
        geometry.origin_x_m,
        geometry.origin_y_m,
        geometry.width,
        geometry.height,
        geometry.resolution_m,
    );
    let mut fusion = Fusion::new(geometry, params.map_id, params.fusion)?;
    // Pass 2: one batch per scan.
    let mut increments = 0usize;
    let mut batch: Vec<Point> = Vec::new();
    bag.for_each_scan(&filters, &mut |bag, k, outcome| {
        match outcome {
            ScanOutcome::Dropped { points, .. } => {
                summary.points_read += points as u64;
                summary.points_in_dropped_scans += points as u64;
            }
            ScanOutcome::Scan(s) => {
                summary.points_read += s.total as u64;
                summary.point_drops.add(&s.drops);
                batch.clear();
                for p in &s.points {
                    match fusion_point(p, classes) {
                        Ok(Some(q)) => batch.push(q),
                        Ok(None) => summary.points_dropped_label += 1,
                        Err(label) => return Err(label_error(bag, s.index, label)),
                    }
                }
                let out = fusion.add_batch(&batch, s.stamp_ns)?;
                summary.points_used += out.stats.used as u64;
                summary.points_dropped_fusion += (out.stats.outside + out.stats.invalid) as u64;
                summary.cells_inferred = out.stats.cells_inferred;
                summary.overhead_returns += out.stats.overhead as u64;
                if let Some(inc) = out.increment {
                    increments += 1;
                    sink(inc)?;
                }
            }
        }
        progress(k + 1, n);
        Ok(())
    })?;
    summary.points_dropped = summary.points_in_dropped_scans
        + summary.point_drops.total()
        + summary.points_dropped_label
        + summary.points_dropped_fusion;
    let map = fusion.map();
    summary.increments = increments;
    summary.cells_observed = (0..map.geometry().len())
        .filter(|&k| map.geometry_observed(k))
        .count();
    summary.cells_obstructed = map.obstruction().iter().filter(|&&o| o).count();
    summary.elapsed = started.elapsed();
    Ok((summary, fusion))
}
