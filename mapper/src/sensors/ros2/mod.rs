//! ROS 2 bags as sensor input (docs/design.md §13): `sensor_msgs/msg/PointCloud2`
//! scans on one topic, transformed into the map frame with the bag's `/tf` and
//! `/tf_static` (`tf2_msgs/msg/TFMessage`), in time order, one [`Scan`] each. Modules:
//! [`storage`] (a bag directory or one storage file, by magic bytes); [`bag`] (MCAP
//! through [`terrain::recording`]'s hardened record loop, sqlite3 through [`db3`]; an
//! index of the clouds, read again by [`stream`]); [`cdr`] (the two messages);
//! [`cloud`] (points by the message's own `fields`); [`tf`] (interpolated at each
//! scan's stamp, never extrapolated); [`labels`]; [`fuse`] (one batch per scan).
//!
//! The map frame is the tf root unless [`BagOptions::frame`] names another. A
//! malformed message (CDR, a field layout that does not fit its bytes, a non-finite
//! transform, a frame with two parents) is an error naming topic, message index and
//! field; a scan without a transform at its stamp is dropped ([`ScanOutcome::Dropped`],
//! [`ScanDropCause`]) and counted; returns are judged by [`crate::sensors::hygiene`]
//! and the dropped ones counted per cause ([`Scan::drops`]).

pub mod bag;
pub mod cdr;
pub mod cloud;
pub mod db3;
mod error;
pub mod fuse;
pub mod labels;
pub mod storage;
pub mod stream;
pub mod tf;

pub use bag::{decode_bag, read_bag};
pub use cloud::CloudPoint;
pub use error::BagError;
pub use fuse::{fuse_bag, fuse_bag_into, BagFuseError, BagFuseParams, BagSummary};
pub use labels::{BagConfig, DEFAULT_BAG_TOML};
pub use tf::{Held, TfBuffer, TfError};

use crate::sensors::hygiene::{BoxFrame, DropCounts, Filters, PointFilter, Verdict};
use nalgebra::{Isometry3, Point3};
use terrain::recording::ReadLimits;

/// What to read from a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagOptions {
    /// Topic of the `sensor_msgs/msg/PointCloud2` scans, e.g. `/points`.
    pub topic: String,
    /// The map frame (default: the root of the bag's tf tree).
    pub frame: Option<String>,
    /// Name of the integer per-point label field, if the clouds carry one.
    pub label_field: Option<String>,
    /// Size budgets of the file.
    pub limits: ReadLimits,
    /// How far outside a dynamic transform's samples a scan's stamp may be and
    /// still be placed, holding the nearest sample (`--tf-tolerance`), ns. 0 (the
    /// default): never; tf2 never extrapolates either.
    pub tf_tolerance_ns: u64,
}

impl Default for BagOptions {
    fn default() -> Self {
        Self {
            topic: "/points".to_string(),
            frame: None,
            label_field: None,
            limits: ReadLimits::default(),
            tf_tolerance_ns: 0,
        }
    }
}

/// One point-cloud message of the index (checked to decode when the bag was read;
/// its bytes are read again from the storage when scanned).
#[derive(Debug, Clone, PartialEq)]
struct CloudMessage {
    /// Index on the topic, file order.
    index: usize,
    /// Header stamp, ns.
    stamp_ns: u64,
    /// Header frame.
    frame_id: String,
    /// Size of the CDR message, bytes.
    bytes: u64,
}

/// A read bag: the index of its scans (time order), its transforms, and where the
/// scans are read from.
#[derive(Debug, Clone)]
pub struct Bag {
    topic: String,
    frame: String,
    options: BagOptions,
    clouds: Vec<CloudMessage>,
    source: stream::CloudSource,
    tf: TfBuffer,
    tf_messages: usize,
}

/// One scan in the map frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// Message index on the topic (file order).
    pub index: usize,
    /// Header stamp, ns.
    pub stamp_ns: u64,
    /// The sensor frame.
    pub frame_id: String,
    /// The kept points in the map frame, m.
    pub points: Vec<CloudPoint>,
    /// Points in the message.
    pub total: usize,
    /// Points dropped, per cause.
    pub drops: DropCounts,
    /// The transform edge held for this scan's stamp (within `--tf-tolerance`),
    /// if any.
    pub held: Option<Held>,
}

/// Why a scan has no transform into the map frame.
#[derive(Debug, Clone, PartialEq)]
pub enum ScanDropCause {
    /// The stamp is before the first sample of a dynamic edge of the chain.
    BeforeFirst {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// How far before, s.
        gap_s: f64,
    },
    /// The stamp is after the last sample of a dynamic edge of the chain.
    AfterLast {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// How far after, s.
        gap_s: f64,
    },
    /// A frame of the lookup is named by no transform.
    FrameAbsent {
        /// The frame.
        frame: String,
    },
    /// The two frames are in different tf trees.
    NoChain {
        /// The map frame.
        target: String,
        /// The sensor frame.
        from: String,
    },
    /// Anything else the tf buffer refused (a cycle).
    Other(String),
}

impl ScanDropCause {
    /// Classifies a failed lookup.
    pub fn of(e: &TfError) -> Self {
        match e {
            TfError::Extrapolation {
                parent,
                child,
                stamp_ns,
                first_ns,
                last_ns,
            } => {
                let s = |ns: u64| ns as f64 * 1e-9;
                if stamp_ns < first_ns {
                    Self::BeforeFirst {
                        parent: parent.clone(),
                        child: child.clone(),
                        gap_s: s(first_ns - stamp_ns),
                    }
                } else {
                    Self::AfterLast {
                        parent: parent.clone(),
                        child: child.clone(),
                        gap_s: s(stamp_ns.saturating_sub(*last_ns)),
                    }
                }
            }
            TfError::UnknownFrame(frame, _) => Self::FrameAbsent {
                frame: frame.clone(),
            },
            TfError::NotConnected { target, from } => Self::NoChain {
                target: target.clone(),
                from: from.clone(),
            },
            other => Self::Other(other.to_string()),
        }
    }

    /// The cause's kind, for counting: `time before the first transform`, `time
    /// after the last transform`, `frame absent from tf`, `no chain between
    /// frames`, `other`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::BeforeFirst { .. } => "time before the first transform",
            Self::AfterLast { .. } => "time after the last transform",
            Self::FrameAbsent { .. } => "frame absent from tf",
            Self::NoChain { .. } => "no chain between frames",
            Self::Other(_) => "other",
        }
    }
}

impl std::fmt::Display for ScanDropCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BeforeFirst {
                parent,
                child,
                gap_s,
            } => write!(
                f,
                "time outside the transform range: {gap_s:.3} s before the first transform {parent} -> {child}"
            ),
            Self::AfterLast {
                parent,
                child,
                gap_s,
            } => write!(
                f,
                "time outside the transform range: {gap_s:.3} s after the last transform {parent} -> {child}"
            ),
            Self::FrameAbsent { frame } => write!(f, "frame {frame} is absent from tf"),
            Self::NoChain { target, from } => {
                write!(f, "no chain of transforms between frames {from} and {target}")
            }
            Self::Other(s) => write!(f, "{s}"),
        }
    }
}

/// A scan, or why it was dropped.
#[derive(Debug, Clone, PartialEq)]
pub enum ScanOutcome {
    /// The scan in the map frame.
    Scan(Scan),
    /// No transform from the sensor frame to the map frame at the scan's stamp.
    Dropped {
        /// Message index on the topic.
        index: usize,
        /// Header stamp, ns.
        stamp_ns: u64,
        /// The sensor frame.
        frame_id: String,
        /// Points in the message.
        points: usize,
        /// Why the transform is missing.
        cause: ScanDropCause,
    },
}

impl Bag {
    /// The points topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }
    /// The map frame.
    pub fn frame(&self) -> &str {
        &self.frame
    }
    /// Point-cloud messages in the bag.
    pub fn len(&self) -> usize {
        self.clouds.len()
    }
    /// Whether the bag has no point-cloud message.
    pub fn is_empty(&self) -> bool {
        self.clouds.is_empty()
    }
    /// tf messages read (`/tf` and `/tf_static`).
    pub fn tf_messages(&self) -> usize {
        self.tf_messages
    }
    /// The transforms.
    pub fn tf(&self) -> &TfBuffer {
        &self.tf
    }

    /// Scan `k` in time order (`k < len()`), in the map frame, with only
    /// non-finite and zero returns dropped.
    pub fn scan(&mut self, k: usize) -> Result<ScanOutcome, BagError> {
        self.scan_with(k, &Filters::default())
    }

    /// Scan `k` in time order (`k < len()`), in the map frame, its returns judged
    /// by `filters` (docs of [`crate::sensors::hygiene`]). Reads the storage up to
    /// that scan; for all scans use [`Self::for_each_scan`].
    pub fn scan_with(&mut self, k: usize, filters: &Filters) -> Result<ScanOutcome, BagError> {
        if k >= self.clouds.len() {
            return Err(BagError::Frame(format!(
                "scan {k} does not exist (the bag has {})",
                self.clouds.len()
            )));
        }
        let mut out = None;
        self.scans_in(k..k + 1, filters, &mut |_, _, o| {
            out = Some(o);
            Ok::<(), BagError>(())
        })?;
        out.ok_or_else(|| stream::changed("a point cloud of the first pass is missing"))
    }

    /// Every scan in time order to `f` (the bag, time-order position, outcome),
    /// streamed from the storage with bounded memory ([`stream`]).
    pub fn for_each_scan<E: From<BagError>>(
        &mut self,
        filters: &Filters,
        f: &mut dyn FnMut(&mut Bag, usize, ScanOutcome) -> Result<(), E>,
    ) -> Result<(), E> {
        self.scans_in(0..self.clouds.len(), filters, f)
    }

    fn scans_in<E: From<BagError>>(
        &mut self,
        wanted: std::ops::Range<usize>,
        filters: &Filters,
        f: &mut dyn FnMut(&mut Bag, usize, ScanOutcome) -> Result<(), E>,
    ) -> Result<(), E> {
        let source = std::mem::take(&mut self.source);
        let options = self.options.clone();
        let order = stream::Order::new(&self.clouds);
        let r = stream::stream(&source, &options, &order, wanted, |k, data| {
            let outcome = self.scan_bytes(k, data, filters)?;
            f(self, k, outcome)
        });
        self.source = source;
        r
    }

    /// Scan `k` (time order) from its CDR bytes `data`.
    fn scan_bytes(
        &mut self,
        k: usize,
        data: &[u8],
        filters: &Filters,
    ) -> Result<ScanOutcome, BagError> {
        let Some(c) = self.clouds.get(k) else {
            return Err(stream::changed("more point clouds than at the first pass"));
        };
        let topic = &self.topic;
        let cloud: cdr::PointCloud2<'_> = cdr::decode(data).map_err(|cause| BagError::Cdr {
            topic: topic.clone(),
            index: c.index,
            cause,
        })?;
        let same = cloud.header.stamp.ns().ok() == Some(c.stamp_ns)
            && cloud.header.frame_id.trim_start_matches('/') == c.frame_id;
        if !same || data.len() as u64 != c.bytes {
            return Err(stream::changed(&format!(
                "{topic} message {} is not the one read first",
                c.index
            )));
        }
        let decoded =
            cloud::decode_points(&cloud, self.options.label_field.as_deref()).map_err(|cause| {
                BagError::Cloud {
                    topic: topic.clone(),
                    index: c.index,
                    cause,
                }
            })?;
        let pose = match self.tf.lookup_within(
            &self.frame,
            &c.frame_id,
            c.stamp_ns,
            self.options.tf_tolerance_ns,
        ) {
            Ok(pose) => pose,
            Err(cause) => {
                return Ok(ScanOutcome::Dropped {
                    index: c.index,
                    stamp_ns: c.stamp_ns,
                    frame_id: c.frame_id.clone(),
                    points: decoded.total,
                    cause: ScanDropCause::of(&cause),
                })
            }
        };
        let box_pose = match &filters.self_box {
            None => None,
            Some(b) => Some((b, sensor_to_box(&mut self.tf, c, b)?)),
        };
        let (pose, held) = pose;
        let filter = PointFilter::new(filters.ranges, box_pose);
        let mut drops = DropCounts {
            non_finite: decoded.non_finite as u64,
            ..DropCounts::default()
        };
        let mut points = Vec::with_capacity(decoded.points.len());
        for p in &decoded.points {
            let v = filter.judge(p.x_m, p.y_m, p.z_m);
            if v != Verdict::Keep {
                drops.count(v);
                continue;
            }
            let m = pose * Point3::new(p.x_m, p.y_m, p.z_m);
            if let Some(crop) = &filters.crop {
                if !crop.contains(m.x, m.y) {
                    drops.count(Verdict::Crop);
                    continue;
                }
            }
            points.push(CloudPoint {
                x_m: m.x,
                y_m: m.y,
                z_m: m.z,
                label: p.label,
            });
        }
        Ok(ScanOutcome::Scan(Scan {
            index: c.index,
            stamp_ns: c.stamp_ns,
            frame_id: c.frame_id.clone(),
            points,
            total: decoded.total,
            drops,
            held,
        }))
    }

    /// A map frame that places every scan (for the error when none is placed in
    /// the current one): the highest ancestor of the scans' frame in the tf tree
    /// that reaches the sensor frame at every scan's stamp, or the sensor frame
    /// itself when the scans share one. `None` if the scans' frames differ and no
    /// ancestor works.
    pub fn suggest_frame(&mut self) -> Option<String> {
        let first = self.clouds.first()?.frame_id.clone();
        let same = self.clouds.iter().all(|c| c.frame_id == first);
        let ancestors = self.tf.ancestors(&first);
        let stamps: Vec<(String, u64)> = self
            .clouds
            .iter()
            .map(|c| (c.frame_id.clone(), c.stamp_ns))
            .collect();
        // Highest first (nearest the root).
        for candidate in ancestors.iter().rev() {
            if *candidate == self.frame {
                continue;
            }
            if stamps
                .iter()
                .all(|(f, s)| self.tf.lookup(candidate, f, *s).is_ok())
            {
                return Some(candidate.clone());
            }
        }
        (same && first != self.frame).then_some(first)
    }
}

/// The sensor → self-box-frame transform at a scan's stamp: identity for a box in
/// the sensor frame, the bag's tf when it connects the two frames, else the box
/// file's `sensor_pose`.
fn sensor_to_box(
    tf: &mut TfBuffer,
    c: &CloudMessage,
    b: &crate::sensors::hygiene::SelfBox,
) -> Result<Isometry3<f64>, BagError> {
    let frame = match &b.frame {
        BoxFrame::Sensor => return Ok(Isometry3::identity()),
        BoxFrame::Named(f) if *f == c.frame_id => return Ok(Isometry3::identity()),
        BoxFrame::Named(f) => f,
    };
    match (tf.lookup(frame, &c.frame_id, c.stamp_ns), b.sensor_pose) {
        (Ok(pose), _) => Ok(pose),
        (Err(_), Some(pose)) => Ok(pose),
        (Err(cause), None) => Err(BagError::SelfBox(format!(
            "the self box is in frame {frame}, but the bag has no transform from the sensor \
             frame {} to it ({}); give [sensor_pose] in the self-box file or use frame = \"sensor\"",
            c.frame_id,
            ScanDropCause::of(&cause)
        ))),
    }
}
