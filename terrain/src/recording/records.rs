//! Bounds-checked parsers for the MCAP record bodies a recording uses (schema,
//! channel, message, metadata). They never allocate more than the body length, so a
//! corrupt length field cannot demand memory (mcap's own parsers reserve declared
//! string lengths before reading them).

use std::collections::BTreeMap;

/// A parsed schema record (data not kept).
pub struct SchemaRecord {
    /// Schema ID.
    pub id: u16,
    /// Schema name.
    pub name: String,
    /// Schema encoding.
    pub encoding: String,
}

/// A parsed channel record.
pub struct ChannelRecord {
    /// Channel ID.
    pub id: u16,
    /// ID of the channel's schema.
    pub schema_id: u16,
    /// Topic.
    pub topic: String,
    /// Message encoding.
    pub message_encoding: String,
}

/// A parsed message record, borrowing its data.
pub struct MessageRecord<'a> {
    /// ID of the message's channel.
    pub channel_id: u16,
    /// Log time, ns.
    pub log_time_ns: u64,
    /// The message data.
    pub data: &'a [u8],
}

/// A parsed metadata record.
pub struct MetadataRecord {
    /// Metadata record name.
    pub name: String,
    /// Its key-value entries.
    pub entries: BTreeMap<String, String>,
}

struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }
    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n);
        match end.and_then(|end| self.bytes.get(self.at..end)) {
            Some(s) => {
                self.at += n;
                Ok(s)
            }
            None => Err(format!(
                "field {field} needs {n} bytes at offset {}, record has {}",
                self.at,
                self.bytes.len()
            )),
        }
    }
    fn array<const N: usize>(&mut self, field: &str) -> Result<[u8; N], String> {
        let s = self.take(N, field)?;
        let mut out = [0u8; N];
        out.copy_from_slice(s);
        Ok(out)
    }
    fn u16(&mut self, field: &str) -> Result<u16, String> {
        self.array(field).map(u16::from_le_bytes)
    }
    fn u32(&mut self, field: &str) -> Result<u32, String> {
        self.array(field).map(u32::from_le_bytes)
    }
    fn u64(&mut self, field: &str) -> Result<u64, String> {
        self.array(field).map(u64::from_le_bytes)
    }
    fn bytes_u32(&mut self, field: &str) -> Result<&'a [u8], String> {
        let n = self.u32(field)? as usize;
        self.take(n, field)
    }
    fn string(&mut self, field: &str) -> Result<String, String> {
        let raw = self.bytes_u32(field)?;
        std::str::from_utf8(raw)
            .map(str::to_string)
            .map_err(|_| format!("field {field} is not UTF-8"))
    }
    fn string_map(&mut self, field: &str) -> Result<BTreeMap<String, String>, String> {
        let raw = self.bytes_u32(field)?;
        let mut inner = Cursor::new(raw);
        let mut map = BTreeMap::new();
        while inner.at < raw.len() {
            let k = inner.string(field)?;
            let v = inner.string(field)?;
            if map.insert(k.clone(), v).is_some() {
                return Err(format!("field {field} has duplicate key {k:?}"));
            }
        }
        Ok(map)
    }
}

/// Parses a schema record body.
pub fn schema(body: &[u8]) -> Result<SchemaRecord, String> {
    let mut c = Cursor::new(body);
    let id = c.u16("id")?;
    let name = c.string("name")?;
    let encoding = c.string("encoding")?;
    let _data = c.bytes_u32("data")?;
    Ok(SchemaRecord { id, name, encoding })
}

/// Parses a channel record body.
pub fn channel(body: &[u8]) -> Result<ChannelRecord, String> {
    let mut c = Cursor::new(body);
    let id = c.u16("id")?;
    let schema_id = c.u16("schema_id")?;
    let topic = c.string("topic")?;
    let message_encoding = c.string("message_encoding")?;
    let _metadata = c.string_map("metadata")?;
    Ok(ChannelRecord {
        id,
        schema_id,
        topic,
        message_encoding,
    })
}

/// Parses a message record body.
pub fn message(body: &[u8]) -> Result<MessageRecord<'_>, String> {
    let mut c = Cursor::new(body);
    let channel_id = c.u16("channel_id")?;
    let _sequence = c.u32("sequence")?;
    let log_time_ns = c.u64("log_time")?;
    let _publish_time = c.u64("publish_time")?;
    let data = c.take(body.len() - c.at, "data")?;
    Ok(MessageRecord {
        channel_id,
        log_time_ns,
        data,
    })
}

/// Parses a metadata record body.
pub fn metadata(body: &[u8]) -> Result<MetadataRecord, String> {
    let mut c = Cursor::new(body);
    let name = c.string("name")?;
    let entries = c.string_map("metadata")?;
    Ok(MetadataRecord { name, entries })
}
