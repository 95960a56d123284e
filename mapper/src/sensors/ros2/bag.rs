//! Reading ROS 2 bags (the only I/O of the module besides [`super::storage`],
//! [`super::db3`] and [`super::stream`]): a bag directory (`metadata.yaml` + its
//! `.mcap` or `.db3` files) or one storage file. MCAP files go through the hardened
//! record loop of [`terrain::recording`], streamed record by record (regular files
//! only, size budgets, CRCs, no panic on hostile bytes); sqlite3 files through
//! [`super::db3`]. Both feed one [`Visitor`]: the first pass is a [`BagBuilder`]
//! (topics checked for CDR and their type names, every tf message added to a
//! [`TfBuffer`], every point cloud checked to decode, CDR and layout, and only its
//! stamp, frame and size kept); the scans stream the clouds again
//! ([`super::stream`]), so memory does not grow with the bag (docs/reliability.md §5).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use mcap::records::op;

use super::cdr::{self, PointCloud2, TfMessage};
use super::cloud::decode_points;
use super::storage::{locate, Storage};
use super::stream::{CloudSource, McapInput};
use super::tf::TfBuffer;
use super::{Bag, BagError, BagOptions, CloudMessage};
use terrain::recording::{for_each_record_in, open_regular, records, ReadLimits, RecordingError};

/// Type name of point clouds.
pub const POINT_CLOUD2: &str = "sensor_msgs/msg/PointCloud2";
/// Type name of tf messages.
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";
/// Dynamic transforms topic.
pub const TF_TOPIC: &str = "/tf";
/// Static transforms topic.
pub const TF_STATIC_TOPIC: &str = "/tf_static";

/// What a topic is to the reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The point clouds.
    Points,
    /// Transforms (`is_static`: `/tf_static`).
    Tf {
        /// From `/tf_static`.
        is_static: bool,
    },
    /// Not read.
    Other,
}

/// A hint for a message type that is not a point cloud but holds range data.
fn type_hint(type_name: &str) -> &'static str {
    match type_name {
        "velodyne_msgs/msg/VelodyneScan" => " (raw driver packets)",
        "ouster_sensor_msgs/msg/PacketMsg" | "ouster_msgs/msg/PacketMsg" => " (raw driver packets)",
        "pandar_msgs/msg/PandarScan" | "nebula_msgs/msg/NebulaPackets" => " (raw driver packets)",
        "sensor_msgs/msg/LaserScan" => " (a 2D scan)",
        "sensor_msgs/msg/PointCloud" => " (the old PointCloud, not PointCloud2)",
        _ => "",
    }
}

/// The error for the points topic carrying `type_name`.
pub fn wrong_type(topic: &str, type_name: &str) -> BagError {
    let hint = type_hint(type_name);
    let advice = if hint == " (raw driver packets)" {
        "convert it with the driver first (its packet decoder publishes PointCloud2)"
    } else {
        "give --topic a sensor_msgs/msg/PointCloud2 topic"
    };
    BagError::WrongType {
        topic: topic.to_string(),
        found: format!("{type_name}{hint}"),
        advice: advice.to_string(),
    }
}

/// What a storage reader ([`visit_mcap`], [`super::db3::read_db3`]) hands its
/// topics and messages to.
pub trait Visitor {
    /// The size budgets of the bag.
    fn limits(&self) -> &ReadLimits;
    /// A topic: its role, or an error when the points topic or a tf topic has the
    /// wrong encoding or type.
    fn topic(&mut self, topic: &Topic<'_>) -> Result<Role, BagError>;
    /// Whether messages of `role` are wanted (the sqlite3 reader does not query the
    /// others).
    fn wants(&self, role: Role) -> bool {
        role != Role::Other
    }
    /// Checks the budget for `count` more point-cloud messages of `bytes` bytes
    /// before they are read (the sqlite3 reader knows them up front).
    fn reserve_clouds(&self, count: u64, bytes: u64) -> Result<(), BagError> {
        let _ = (count, bytes);
        Ok(())
    }
    /// One message of a topic with `role`; whether to go on reading.
    fn message(&mut self, role: Role, data: &[u8]) -> Result<bool, BagError>;
}

/// A topic as a storage file declares it (an MCAP channel, a sqlite3 `topics` row).
#[derive(Debug, Clone, Copy)]
pub struct Topic<'a> {
    /// The MCAP channel ID or sqlite3 topic ID.
    pub channel: i64,
    /// The topic name.
    pub name: &'a str,
    /// The message type name.
    pub type_name: &'a str,
    /// The serialization (`cdr`).
    pub encoding: &'a str,
}

/// The role of `topic` for `options`, or the error for a points or tf topic with
/// the wrong type or encoding.
pub fn classify(options: &BagOptions, topic: &Topic<'_>) -> Result<Role, BagError> {
    let Topic {
        channel,
        name,
        type_name,
        encoding,
    } = *topic;
    let (role, want) = if name == options.topic {
        (Role::Points, POINT_CLOUD2)
    } else if name == TF_TOPIC {
        (Role::Tf { is_static: false }, TF_MESSAGE)
    } else if name == TF_STATIC_TOPIC {
        (Role::Tf { is_static: true }, TF_MESSAGE)
    } else {
        return Ok(Role::Other);
    };
    if type_name != want {
        if role == Role::Points {
            return Err(wrong_type(name, type_name));
        }
        return Err(BagError::Channel {
            channel_id: channel,
            topic: name.to_string(),
            problem: format!("type is {type_name:?}, expected {want:?}"),
        });
    }
    if encoding != "cdr" {
        return Err(BagError::Channel {
            channel_id: channel,
            topic: name.to_string(),
            problem: format!("serialization is {encoding:?}, expected \"cdr\""),
        });
    }
    Ok(role)
}

/// The first pass over a bag's storage files: topics, tf, and an index of the
/// clouds (each checked to decode, its bytes dropped).
#[derive(Debug)]
pub struct BagBuilder<'o> {
    options: &'o BagOptions,
    /// (topic, type) of every topic seen, in order.
    topics: Vec<(String, String)>,
    has_points: bool,
    tf: TfBuffer,
    clouds: Vec<CloudMessage>,
    counts: BTreeMap<&'static str, usize>,
    cloud_bytes: u64,
    tf_messages: usize,
}

impl<'o> BagBuilder<'o> {
    /// An empty bag read with `options`.
    pub fn new(options: &'o BagOptions) -> Self {
        Self {
            options,
            topics: Vec::new(),
            has_points: false,
            tf: TfBuffer::new(),
            clouds: Vec::new(),
            counts: BTreeMap::new(),
            cloud_bytes: 0,
            tf_messages: 0,
        }
    }

    /// Checks the budget for `count` more point-cloud messages of `bytes` bytes.
    fn check_clouds(&self, count: u64, bytes: u64) -> Result<(), BagError> {
        let limits = &self.options.limits;
        let n = self.clouds.len() as u64 + count;
        if n > limits.max_messages as u64 {
            return Err(self.too_large(
                "the point-cloud message count",
                n,
                limits.max_messages as u64,
            ));
        }
        let b = self.cloud_bytes.saturating_add(bytes);
        if b > limits.max_total_message_bytes {
            return Err(self.too_large(
                "the total point-cloud message size",
                b,
                limits.max_total_message_bytes,
            ));
        }
        Ok(())
    }

    fn too_large(&self, what: &'static str, size: u64, limit: u64) -> BagError {
        BagError::TooLarge {
            what,
            topic: self.options.topic.clone(),
            size,
            limit,
        }
    }

    /// Adds one tf message.
    fn tf_message(&mut self, is_static: bool, data: &[u8]) -> Result<(), BagError> {
        let name = if is_static { TF_STATIC_TOPIC } else { TF_TOPIC };
        let counter = self.counts.entry(name).or_insert(0);
        let index = *counter;
        *counter += 1;
        self.tf_messages += 1;
        if self.tf_messages > self.options.limits.max_messages {
            return Err(BagError::TooLarge {
                what: "the tf message count",
                topic: name.to_string(),
                size: self.tf_messages as u64,
                limit: self.options.limits.max_messages as u64,
            });
        }
        let msg: TfMessage = cdr::decode(data).map_err(|cause| BagError::Cdr {
            topic: name.to_string(),
            index,
            cause,
        })?;
        for (k, t) in msg.transforms.iter().enumerate() {
            self.tf.add(t, is_static).map_err(|cause| BagError::Tf {
                topic: name.to_string(),
                index,
                transform: k,
                cause,
            })?;
        }
        Ok(())
    }

    /// Adds the messages of one MCAP input (untrusted), streamed.
    pub fn mcap(&mut self, input: &McapInput) -> Result<(), BagError> {
        visit_mcap(input, self)
    }

    /// The bag read so far, its clouds in time order (stable: equal stamps keep
    /// file order), scanned by streaming `source` (the same storage files) again.
    pub fn finish(self, source: CloudSource) -> Result<Bag, BagError> {
        let options = self.options;
        let topic = options.topic.as_str();
        if !self.has_points {
            return Err(no_topic(topic, &self.topics));
        }
        let mut clouds = self.clouds;
        clouds.sort_by_key(|c| c.stamp_ns);
        let frame = map_frame(&self.tf, &clouds, options.frame.as_deref())?;
        Ok(Bag {
            topic: topic.to_string(),
            frame,
            options: options.clone(),
            clouds,
            source,
            tf: self.tf,
            tf_messages: self.tf_messages,
        })
    }
}

impl Visitor for BagBuilder<'_> {
    fn limits(&self) -> &ReadLimits {
        &self.options.limits
    }

    fn topic(&mut self, topic: &Topic<'_>) -> Result<Role, BagError> {
        let (name, type_name) = (topic.name, topic.type_name);
        if !self.topics.iter().any(|(t, _)| t == name) && self.topics.len() < 10_000 {
            self.topics.push((name.to_string(), type_name.to_string()));
        }
        let role = classify(self.options, topic)?;
        if role == Role::Points {
            self.has_points = true;
        }
        Ok(role)
    }

    fn reserve_clouds(&self, count: u64, bytes: u64) -> Result<(), BagError> {
        self.check_clouds(count, bytes)
    }

    fn message(&mut self, role: Role, data: &[u8]) -> Result<bool, BagError> {
        match role {
            Role::Other => {}
            Role::Points => {
                self.check_clouds(1, data.len() as u64)?;
                self.cloud_bytes += data.len() as u64;
                let index = self.clouds.len();
                let (stamp_ns, frame_id) = check_cloud(self.options, index, data)?;
                self.clouds.push(CloudMessage {
                    index,
                    stamp_ns,
                    frame_id,
                    bytes: data.len() as u64,
                });
            }
            Role::Tf { is_static } => self.tf_message(is_static, data)?,
        }
        Ok(true)
    }
}

/// Checks that cloud message `index` on the points topic decodes (CDR and layout):
/// its stamp (ns) and frame (without a leading `/`).
pub(super) fn check_cloud(
    options: &BagOptions,
    index: usize,
    data: &[u8],
) -> Result<(u64, String), BagError> {
    let topic = options.topic.as_str();
    let cdr_err = |cause| BagError::Cdr {
        topic: topic.to_string(),
        index,
        cause,
    };
    let cloud: PointCloud2<'_> = cdr::decode(data).map_err(cdr_err)?;
    let stamp_ns = cloud.header.stamp.ns().map_err(cdr_err)?;
    let frame_id = cloud.header.frame_id.trim_start_matches('/').to_string();
    decode_points(&cloud, options.label_field.as_deref()).map_err(|cause| BagError::Cloud {
        topic: topic.to_string(),
        index,
        cause,
    })?;
    Ok((stamp_ns, frame_id))
}

/// Streams the records of one MCAP input (untrusted) into `visitor`: schemas and
/// channels give each channel's role, messages go to [`Visitor::message`] until it
/// says stop.
pub fn visit_mcap(input: &McapInput, visitor: &mut dyn Visitor) -> Result<(), BagError> {
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, Role> = BTreeMap::new();
    let limits = *visitor.limits();
    let on_record = |record: usize, opcode: u8, body: &[u8]| -> Result<bool, BagError> {
        let bad = |kind| RecordingError::bad_record(record, kind);
        match opcode {
            op::SCHEMA => {
                let s = records::schema(body).map_err(bad("schema"))?;
                schemas.insert(s.id, s.name);
            }
            op::CHANNEL => {
                let c = records::channel(body).map_err(bad("channel"))?;
                let type_name = schemas
                    .get(&c.schema_id)
                    .map_or("(no schema)", String::as_str)
                    .to_string();
                let role = visitor.topic(&Topic {
                    channel: i64::from(c.id),
                    name: &c.topic,
                    type_name: &type_name,
                    encoding: &c.message_encoding,
                })?;
                channels.insert(c.id, role);
            }
            op::MESSAGE => {
                let m = records::message(body).map_err(bad("message"))?;
                let role = channels.get(&m.channel_id).copied().ok_or_else(|| {
                    bad("message")(format!("unknown channel ID {}", m.channel_id))
                })?;
                if visitor.wants(role) {
                    return visitor.message(role, m.data);
                }
            }
            _ => {}
        }
        Ok(true)
    };
    match input {
        McapInput::Bytes(bytes) => {
            for_each_record_in(&bytes[..], bytes.len() as u64, &limits, on_record)
        }
        McapInput::File(path) => {
            let (file, len) = open_regular(path, &limits)?;
            let file = std::io::BufReader::with_capacity(1 << 16, file);
            for_each_record_in(file, len, &limits, on_record)
        }
    }
}

/// The error for a points topic that is not in the bag: the topics with their
/// types, the PointCloud2 ones named first.
fn no_topic(topic: &str, topics: &[(String, String)]) -> BagError {
    let clouds: Vec<&str> = topics
        .iter()
        .filter(|(_, t)| t == POINT_CLOUD2)
        .map(|(n, _)| n.as_str())
        .collect();
    let hint = match clouds.as_slice() {
        [] => {
            let raw: Vec<String> = topics
                .iter()
                .filter(|(_, t)| type_hint(t) == " (raw driver packets)")
                .map(|(n, t)| {
                    format!("{n} is {t} (raw driver packets): convert it with the driver first")
                })
                .collect();
            if raw.is_empty() {
                "the bag has no sensor_msgs/msg/PointCloud2 topic".to_string()
            } else {
                format!(
                    "the bag has no sensor_msgs/msg/PointCloud2 topic; {}",
                    raw.join("; ")
                )
            }
        }
        [one] => format!("give --topic {one}"),
        many => format!("PointCloud2 topics: {}; give --topic", many.join(", ")),
    };
    BagError::NoTopic {
        topic: topic.to_string(),
        topics: topics.iter().map(|(n, t)| format!("{n} [{t}]")).collect(),
        hint,
    }
}

/// Reads the bag at `path` (a bag directory or one MCAP / sqlite3 file, see the
/// module docs); every error names the file. Only an index of its clouds is held:
/// scans read them from the files again.
pub fn read_bag(path: &Path, options: &BagOptions) -> Result<Bag, BagError> {
    let files = locate(path)?;
    let mut builder = BagBuilder::new(options);
    let mut inputs = Vec::with_capacity(files.files.len());
    for file in &files.files {
        match files.storage {
            Storage::Mcap => {
                let input = McapInput::File(file.clone());
                builder.mcap(&input).map_err(|e| e.in_file(file))?;
                inputs.push(input);
            }
            Storage::Sqlite3 => {
                super::db3::read_db3(file, &mut builder).map_err(|e| e.in_file(file))?;
            }
        }
    }
    let source = match files.storage {
        Storage::Mcap => CloudSource::Mcap(inputs),
        Storage::Sqlite3 => CloudSource::Db3(files.files.clone()),
    };
    builder.finish(source).map_err(|e| e.in_file(path))
}

/// Decodes a bag from untrusted MCAP bytes (see the module docs; the bytes are
/// copied once and held for the scans).
pub fn decode_bag(bytes: &[u8], options: &BagOptions) -> Result<Bag, BagError> {
    let mut builder = BagBuilder::new(options);
    let input = McapInput::Bytes(Arc::from(bytes));
    builder.mcap(&input)?;
    builder.finish(CloudSource::Mcap(vec![input]))
}

/// The map frame: `requested` if given (it must be in the tree or be the clouds'
/// own frame), else the root of the tf tree (the clouds' frame when there is no
/// tf at all).
fn map_frame(
    tf: &TfBuffer,
    clouds: &[CloudMessage],
    requested: Option<&str>,
) -> Result<String, BagError> {
    if let Some(f) = requested {
        let f = f.trim_start_matches('/');
        if tf.has_frame(f) || clouds.iter().all(|c| c.frame_id == f) {
            return Ok(f.to_string());
        }
        return Err(BagError::Frame(format!(
            "--frame {f} is not in the bag's tf tree (frames: {})",
            tf.frames().join(", ")
        )));
    }
    let roots = tf.roots();
    match roots.as_slice() {
        [root] => Ok(root.clone()),
        [] => match clouds.first() {
            Some(c) if clouds.iter().all(|o| o.frame_id == c.frame_id) => Ok(c.frame_id.clone()),
            _ => Err(BagError::Frame(
                "the bag has no tf and its clouds are in different frames; give --frame"
                    .to_string(),
            )),
        },
        many => Err(BagError::Frame(format!(
            "the tf tree has several roots ({}); give --frame",
            many.join(", ")
        ))),
    }
}
