//! sqlite3 bags (`.db3`, rosbag2's storage up to ROS 2 Humble) read with
//! `rusqlite` (bundled SQLite), read-only and immutable: the `topics` table
//! (`id, name, type, serialization_format, …`) gives each topic's role, the
//! `messages` table (`id, topic_id, timestamp, data`) the CDR messages, read in
//! timestamp order into the same [`Visitor`] as MCAP files. Counts and sizes are
//! checked with SQL before any message is loaded; SQLite's own length limit bounds
//! a single value.

use std::path::Path;

use rusqlite::{limits::Limit, Connection, OpenFlags};

use super::bag::{Role, Topic, Visitor};
use super::BagError;

/// The tables `ros2 bag record -s sqlite3` creates (rosbag2 metadata version 4,
/// Humble), as SQL: what this reader expects; for writing test bags and fuzz seeds.
pub const ROSBAG2_SCHEMA_SQL: &str = "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
INSERT INTO schema VALUES (4, 'humble');
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
    timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);";

/// Most rows of the `topics` table read.
const MAX_TOPICS: i64 = 10_000;

fn sql(what: &'static str) -> impl Fn(rusqlite::Error) -> BagError {
    move |e| BagError::Storage(format!("sqlite3: {what}: {e}"))
}

/// Hands the topics and messages of the sqlite3 bag file `path` to `visitor`
/// (a [`super::bag::BagBuilder`] for the first pass), until it says stop.
pub fn read_db3(path: &Path, visitor: &mut dyn Visitor) -> Result<(), BagError> {
    let limits = *visitor.limits();
    let meta =
        std::fs::metadata(path).map_err(|e| BagError::Storage(format!("cannot open: {e}")))?;
    if !meta.is_file() {
        return Err(BagError::Storage("not a regular file".into()));
    }
    if meta.len() > limits.max_file_bytes {
        return Err(BagError::Storage(format!(
            "{} bytes, over the limit of {}",
            meta.len(),
            limits.max_file_bytes
        )));
    }
    // immutable=1: no locks, no journal, works on read-only media.
    let uri = format!(
        "file:{}?mode=ro&immutable=1",
        uri_escape(&path.to_string_lossy())
    );
    let conn = Connection::open_with_flags(
        uri,
        OpenFlags::SQLITE_OPEN_READ_ONLY
            | OpenFlags::SQLITE_OPEN_URI
            | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(sql("cannot open"))?;
    let max_value = i32::try_from(limits.max_record_bytes).unwrap_or(i32::MAX);
    conn.set_limit(Limit::SQLITE_LIMIT_LENGTH, max_value)
        .map_err(sql("cannot set the length limit"))?;
    let mut topics = conn
        .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id LIMIT ?1")
        .map_err(sql("the topics table"))?;
    let rows: Vec<(i64, String, String, String)> = topics
        .query_map([MAX_TOPICS + 1], |r| {
            Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?))
        })
        .map_err(sql("the topics table"))?
        .collect::<Result<_, _>>()
        .map_err(sql("the topics table"))?;
    if rows.len() as i64 > MAX_TOPICS {
        return Err(BagError::Storage(format!(
            "the topics table has more than {MAX_TOPICS} rows"
        )));
    }
    let mut read: Vec<(i64, Role)> = Vec::new();
    for (id, name, type_name, format) in &rows {
        let role = visitor.topic(&Topic {
            channel: *id,
            name,
            type_name,
            encoding: format,
        })?;
        if visitor.wants(role) {
            read.push((*id, role));
        }
    }
    for (id, role) in &read {
        let (count, bytes, largest): (i64, i64, i64) = conn
            .query_row(
                "SELECT count(*), coalesce(sum(length(data)), 0), coalesce(max(length(data)), 0) \
                 FROM messages WHERE topic_id = ?1",
                [id],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
            .map_err(sql("the messages table"))?;
        if largest as u64 > limits.max_record_bytes as u64 {
            return Err(BagError::Storage(format!(
                "a message of topic ID {id} is {largest} bytes, over the limit of {}",
                limits.max_record_bytes
            )));
        }
        if *role == Role::Points {
            visitor.reserve_clouds(count.max(0) as u64, bytes.max(0) as u64)?;
        } else if count as u64 > limits.max_messages as u64
            || bytes as u64 > limits.max_total_message_bytes
        {
            return Err(BagError::Storage(format!(
                "topic ID {id} has {count} messages of {bytes} bytes, over the limits ({} messages, {} bytes)",
                limits.max_messages, limits.max_total_message_bytes
            )));
        }
    }
    // tf first (any order is fine for the buffer), then the clouds, each in
    // timestamp order as rosbag2 plays them.
    for (id, role) in &read {
        let mut stmt = conn
            .prepare("SELECT data FROM messages WHERE topic_id = ?1 ORDER BY timestamp, id")
            .map_err(sql("the messages table"))?;
        let mut rows = stmt.query([id]).map_err(sql("the messages table"))?;
        while let Some(row) = rows.next().map_err(sql("the messages table"))? {
            let data = row
                .get_ref(0)
                .map_err(sql("a message"))?
                .as_blob()
                .map_err(|e| BagError::Storage(format!("sqlite3: a message's data: {e}")))?;
            if !visitor.message(*role, data)? {
                return Ok(());
            }
        }
    }
    Ok(())
}

/// Escapes a path for an SQLite `file:` URI.
fn uri_escape(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    for b in path.bytes() {
        match b {
            b'?' | b'#' | b'%' | 0x80..=0xff | 0..=0x1f => out.push_str(&format!("%{b:02X}")),
            _ => out.push(char::from(b)),
        }
    }
    out
}
