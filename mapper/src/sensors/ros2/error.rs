//! Typed errors of ROS 2 bag input. Every variant names the input: the file, the
//! topic, the message index on it and the field.

use std::path::PathBuf;

use super::cdr::CdrError;
use super::cloud::CloudError;
use super::tf::TfError;
use terrain::recording::RecordingError;

/// Why a bag cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// An error in a named file (wraps the cause).
    #[error("bag {}: {cause}", path.display())]
    File {
        /// The bag file.
        path: PathBuf,
        /// What went wrong.
        cause: Box<BagError>,
    },
    /// The file or its MCAP container is unusable (not a regular file, too large,
    /// truncated, bad CRC, malformed record, …).
    #[error(transparent)]
    Container(#[from] RecordingError),
    /// The bag's storage (directory, metadata.yaml, file kind, sqlite3) is unusable.
    #[error("{0}")]
    Storage(String),
    /// The points topic is not in the bag.
    #[error("no channel on topic {topic} (topics in the bag: {}): {hint}", topics.join(", "))]
    NoTopic {
        /// The requested topic.
        topic: String,
        /// The bag's topics with their types.
        topics: Vec<String>,
        /// What to do (the PointCloud2 topics to give to --topic, …).
        hint: String,
    },
    /// The points topic carries another message type.
    #[error("{topic} is {found}, not sensor_msgs/msg/PointCloud2: {advice}")]
    WrongType {
        /// The topic.
        topic: String,
        /// Its type (with a note on what it is).
        found: String,
        /// What to do.
        advice: String,
    },
    /// A channel we read does not carry what it must.
    #[error("channel {channel_id} on {topic}: {problem}")]
    Channel {
        /// MCAP channel ID or sqlite3 topic ID.
        channel_id: i64,
        /// Its topic.
        topic: String,
        /// What is wrong.
        problem: String,
    },
    /// A message does not decode as CDR of its type.
    #[error("{topic} message {index}: {cause}")]
    Cdr {
        /// Topic.
        topic: String,
        /// Message index on the topic (0-based, file order).
        index: usize,
        /// Decoding error.
        cause: CdrError,
    },
    /// A PointCloud2's layout does not fit its bytes.
    #[error("{topic} message {index}: {cause}")]
    Cloud {
        /// Topic.
        topic: String,
        /// Message index on the topic (0-based, file order).
        index: usize,
        /// Layout error (names the field).
        cause: CloudError,
    },
    /// A tf message holds an unusable transform or breaks the tree.
    #[error("{topic} message {index} transform {transform}: {cause}")]
    Tf {
        /// `/tf` or `/tf_static`.
        topic: String,
        /// Message index on the topic.
        index: usize,
        /// Transform index within the message.
        transform: usize,
        /// What is wrong.
        cause: TfError,
    },
    /// The self box's frame cannot be reached from a scan's frame.
    #[error("self box: {0}")]
    SelfBox(String),
    /// The map frame cannot be chosen.
    #[error("map frame: {0}")]
    Frame(String),
    /// More point-cloud messages or bytes than the read limits allow.
    #[error("{what} on {topic} is {size}, over the limit of {limit}")]
    TooLarge {
        /// What was counted.
        what: &'static str,
        /// Topic.
        topic: String,
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
}

impl BagError {
    /// Wraps `self` with the file it concerns.
    pub fn in_file(self, path: &std::path::Path) -> Self {
        BagError::File {
            path: path.to_path_buf(),
            cause: Box::new(self),
        }
    }
}
