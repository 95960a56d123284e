//! Reading ROS 2 MCAP bags (the only I/O of the module): the hardened record
//! loop of [`terrain::recording`] (regular files only, size budgets, CRCs, no panic
//! on hostile bytes), the channels of the points topic, `/tf` and `/tf_static`
//! checked for CDR and their schema names, every tf message added to a
//! [`TfBuffer`] and every point cloud checked to decode (CDR and layout) before a
//! [`Bag`] is returned.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::op;

use super::cdr::{self, PointCloud2, TfMessage};
use super::cloud::decode_points;
use super::tf::TfBuffer;
use super::{Bag, BagError, BagOptions, CloudMessage};
use terrain::recording::{for_each_record, read_file, records, RecordingError};

/// Schema name of point clouds.
pub const POINT_CLOUD2: &str = "sensor_msgs/msg/PointCloud2";
/// Schema name of tf messages.
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";
/// Dynamic transforms topic.
pub const TF_TOPIC: &str = "/tf";
/// Static transforms topic.
pub const TF_STATIC_TOPIC: &str = "/tf_static";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Points,
    Tf { is_static: bool },
    Other,
}

/// Reads the bag in `path` (see the module docs); every error names the file.
pub fn read_bag(path: &Path, options: &BagOptions) -> Result<Bag, BagError> {
    let bytes = read_file(path, &options.limits).map_err(|e| BagError::from(e).in_file(path))?;
    decode_bag(&bytes, options).map_err(|e| e.in_file(path))
}

/// Decodes a bag from untrusted MCAP bytes (see the module docs).
pub fn decode_bag(bytes: &[u8], options: &BagOptions) -> Result<Bag, BagError> {
    let topic = options.topic.as_str();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, Role> = BTreeMap::new();
    let mut topics: Vec<String> = Vec::new();
    let mut tf = TfBuffer::new();
    let mut clouds: Vec<CloudMessage> = Vec::new();
    let mut counts: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut cloud_bytes = 0u64;
    let mut tf_messages = 0usize;
    for_each_record(bytes, &options.limits, |record, opcode, body| {
        let bad = |kind: &'static str| {
            move |problem: String| {
                BagError::Container(RecordingError::Record {
                    record,
                    kind,
                    problem,
                })
            }
        };
        match opcode {
            op::SCHEMA => {
                let s = records::schema(body).map_err(bad("schema"))?;
                schemas.insert(s.id, s.name);
            }
            op::CHANNEL => {
                let c = records::channel(body).map_err(bad("channel"))?;
                if !topics.contains(&c.topic) {
                    topics.push(c.topic.clone());
                }
                let (role, want) = if c.topic == topic {
                    (Role::Points, POINT_CLOUD2)
                } else if c.topic == TF_TOPIC {
                    (Role::Tf { is_static: false }, TF_MESSAGE)
                } else if c.topic == TF_STATIC_TOPIC {
                    (Role::Tf { is_static: true }, TF_MESSAGE)
                } else {
                    channels.insert(c.id, Role::Other);
                    return Ok(());
                };
                let problem = |problem: String| BagError::Channel {
                    channel_id: c.id,
                    topic: c.topic.clone(),
                    problem,
                };
                if c.message_encoding != "cdr" {
                    return Err(problem(format!(
                        "message_encoding is {:?}, expected \"cdr\"",
                        c.message_encoding
                    )));
                }
                match schemas.get(&c.schema_id) {
                    Some(name) if name == want => {}
                    found => {
                        return Err(problem(format!("schema is {found:?}, expected {want:?}")))
                    }
                }
                channels.insert(c.id, role);
            }
            op::MESSAGE => {
                let m = records::message(body).map_err(bad("message"))?;
                let role = channels.get(&m.channel_id).copied().ok_or_else(|| {
                    bad("message")(format!("unknown channel ID {}", m.channel_id))
                })?;
                match role {
                    Role::Other => {}
                    Role::Points => {
                        let index = clouds.len();
                        cloud_bytes += m.data.len() as u64;
                        let too_large = |what, size, limit| BagError::TooLarge {
                            what,
                            topic: topic.to_string(),
                            size,
                            limit,
                        };
                        if index >= options.limits.max_messages {
                            return Err(too_large(
                                "the point-cloud message count",
                                index as u64 + 1,
                                options.limits.max_messages as u64,
                            ));
                        }
                        if cloud_bytes > options.limits.max_total_message_bytes {
                            return Err(too_large(
                                "the total point-cloud message size",
                                cloud_bytes,
                                options.limits.max_total_message_bytes,
                            ));
                        }
                        clouds.push(CloudMessage {
                            index,
                            stamp_ns: 0,
                            frame_id: String::new(),
                            bytes: m.data.to_vec(),
                        });
                    }
                    Role::Tf { is_static } => {
                        let name = if is_static { TF_STATIC_TOPIC } else { TF_TOPIC };
                        let counter = counts.entry(name).or_insert(0);
                        let index = *counter;
                        *counter += 1;
                        tf_messages += 1;
                        let msg: TfMessage =
                            cdr::decode(m.data).map_err(|cause| BagError::Cdr {
                                topic: name.to_string(),
                                index,
                                cause,
                            })?;
                        for (k, t) in msg.transforms.iter().enumerate() {
                            tf.add(t, is_static).map_err(|cause| BagError::Tf {
                                topic: name.to_string(),
                                index,
                                transform: k,
                                cause,
                            })?;
                        }
                    }
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    if !channels.values().any(|r| *r == Role::Points) {
        return Err(BagError::NoTopic {
            topic: topic.to_string(),
            topics,
        });
    }
    // Every cloud must decode (CDR and layout) before anything is produced.
    for c in &mut clouds {
        let cloud: PointCloud2<'_> = cdr::decode(&c.bytes).map_err(|cause| BagError::Cdr {
            topic: topic.to_string(),
            index: c.index,
            cause,
        })?;
        let cdr_err = |cause| BagError::Cdr {
            topic: topic.to_string(),
            index: c.index,
            cause,
        };
        c.stamp_ns = cloud.header.stamp.ns().map_err(cdr_err)?;
        c.frame_id = cloud.header.frame_id.trim_start_matches('/').to_string();
        decode_points(&cloud, options.label_field.as_deref()).map_err(|cause| BagError::Cloud {
            topic: topic.to_string(),
            index: c.index,
            cause,
        })?;
    }
    // Time order (stable: equal stamps keep file order).
    clouds.sort_by_key(|c| c.stamp_ns);
    let frame = map_frame(&tf, &clouds, options.frame.as_deref())?;
    Ok(Bag {
        topic: topic.to_string(),
        frame,
        label_field: options.label_field.clone(),
        clouds,
        tf,
        tf_messages,
    })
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
