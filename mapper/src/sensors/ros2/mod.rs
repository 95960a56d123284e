//! ROS 2 bags as sensor input (docs/design.md §13): `sensor_msgs/msg/PointCloud2`
//! scans on one topic, transformed into the map frame with the bag's `/tf` and
//! `/tf_static` (`tf2_msgs/msg/TFMessage`), in time order, one [`Scan`] each.
//!
//! - [`cdr`]: CDR decoding of the two messages (the `cdr-encoding` crate, serde);
//! - [`cloud`]: point bytes decoded by the message's own `fields` (any order,
//!   offset, datatype, point step, row step and byte order);
//! - [`tf`]: the transform tree, interpolated at each scan's stamp (lerp of the
//!   translation, slerp of the rotation), never extrapolated;
//! - [`storage`]: a bag directory (`metadata.yaml`: storage plugin and files) or
//!   one storage file, told apart by magic bytes;
//! - [`bag`]: reading MCAP files with the hardened record loop of
//!   [`terrain::recording`] and, through [`db3`], sqlite3 files into one
//!   [`bag::BagBuilder`];
//! - [`labels`]: the bag config (label field, label → surface table);
//! - [`fuse`]: a bag fused into increments, one batch per scan.
//!
//! The map frame is the root of the tf tree unless [`BagOptions::frame`] names
//! another. A malformed message (CDR, a field layout that does not fit its bytes,
//! a non-finite transform, a frame with two parents) is an error naming the topic,
//! the message index and the field; a scan whose transform is missing at its stamp
//! is dropped ([`ScanOutcome::Dropped`]) and the caller counts it; non-finite
//! points are dropped and counted ([`Scan::non_finite`]).

pub mod bag;
pub mod cdr;
pub mod cloud;
pub mod db3;
mod error;
pub mod fuse;
pub mod labels;
pub mod storage;
pub mod tf;

pub use bag::{decode_bag, read_bag};
pub use cloud::CloudPoint;
pub use error::BagError;
pub use fuse::{fuse_bag, BagFuseError, BagFuseParams, BagSummary};
pub use labels::{BagConfig, DEFAULT_BAG_TOML};
pub use tf::{TfBuffer, TfError};

use nalgebra::Point3;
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
}

impl Default for BagOptions {
    fn default() -> Self {
        Self {
            topic: "/points".to_string(),
            frame: None,
            label_field: None,
            limits: ReadLimits::default(),
        }
    }
}

/// One point-cloud message as stored (checked to decode when the bag was read).
#[derive(Debug, Clone, PartialEq)]
struct CloudMessage {
    /// Index on the topic, file order.
    index: usize,
    /// Header stamp, ns.
    stamp_ns: u64,
    /// Header frame.
    frame_id: String,
    /// The CDR message.
    bytes: Vec<u8>,
}

/// A read bag: its scans (time order) and transforms.
#[derive(Debug, Clone)]
pub struct Bag {
    topic: String,
    frame: String,
    label_field: Option<String>,
    clouds: Vec<CloudMessage>,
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
    /// Finite points in the map frame, m.
    pub points: Vec<CloudPoint>,
    /// Points in the message.
    pub total: usize,
    /// Points dropped as non-finite.
    pub non_finite: usize,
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
        /// Points in the message.
        points: usize,
        /// Why the transform is missing.
        cause: TfError,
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

    /// Scan `k` in time order (`k < len()`), in the map frame.
    pub fn scan(&mut self, k: usize) -> Result<ScanOutcome, BagError> {
        let Some(c) = self.clouds.get(k) else {
            return Err(BagError::Frame(format!(
                "scan {k} does not exist (the bag has {})",
                self.clouds.len()
            )));
        };
        let topic = &self.topic;
        let cloud: cdr::PointCloud2<'_> = cdr::decode(&c.bytes).map_err(|cause| BagError::Cdr {
            topic: topic.clone(),
            index: c.index,
            cause,
        })?;
        let decoded =
            cloud::decode_points(&cloud, self.label_field.as_deref()).map_err(|cause| {
                BagError::Cloud {
                    topic: topic.clone(),
                    index: c.index,
                    cause,
                }
            })?;
        let pose = match self.tf.lookup(&self.frame, &c.frame_id, c.stamp_ns) {
            Ok(pose) => pose,
            Err(cause) => {
                return Ok(ScanOutcome::Dropped {
                    index: c.index,
                    stamp_ns: c.stamp_ns,
                    points: decoded.total,
                    cause,
                })
            }
        };
        let points = decoded
            .points
            .iter()
            .map(|p| {
                let m = pose * Point3::new(p.x_m, p.y_m, p.z_m);
                CloudPoint {
                    x_m: m.x,
                    y_m: m.y,
                    z_m: m.z,
                    label: p.label,
                }
            })
            .collect();
        Ok(ScanOutcome::Scan(Scan {
            index: c.index,
            stamp_ns: c.stamp_ns,
            frame_id: c.frame_id.clone(),
            points,
            total: decoded.total,
            non_finite: decoded.non_finite,
        }))
    }
}
