//! I/O: the Foxglove SDK side of the view. One SDK `Context` holds the view's
//! channels (JSON messages, official JSON schemas); a WebSocket server
//! (protocol v1, subprotocol `foxglove.sdk.v1`) and/or an MCAP writer are its sinks, so the live view
//! and the recording carry the same channels and the same bytes.

use crate::error::ViewerError;
use crate::layers::{MapLayer, COST_TOPIC};
use crate::scene::{OBSTRUCTION_TOPIC, ROUTE_TOPIC, VEHICLE_TOPIC};
use crate::schema::{
    self, GRID_JSON, GRID_NAME, MESSAGE_ENCODING, SCENE_UPDATE_JSON, SCENE_UPDATE_NAME,
};
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{
    Context, McapWriterHandle, PartialMetadata, RawChannel, WebSocketServer, WebSocketServerHandle,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How long closing the WebSocket server may take before it is left behind.
const SERVER_STOP_TIMEOUT: Duration = Duration::from_secs(1);

/// Sets a flag when a WebSocket client subscribes to a channel, so the daemon
/// sends the current state to it at once instead of at the next change.
#[derive(Debug, Default)]
struct ResendOnSubscribe(Arc<AtomicBool>);

impl ServerListener for ResendOnSubscribe {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The view's channels and sinks.
pub struct FoxgloveSink {
    _context: Arc<Context>,
    channels: BTreeMap<&'static str, Arc<RawChannel>>,
    server: Option<WebSocketServerHandle>,
    address: Option<SocketAddr>,
    mcap: Option<(PathBuf, McapWriterHandle<BufWriter<File>>)>,
    resend: Arc<AtomicBool>,
}

impl std::fmt::Debug for FoxgloveSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FoxgloveSink")
            .field("topics", &self.channels.keys().collect::<Vec<_>>())
            .field("address", &self.address)
            .field("mcap", &self.mcap.as_ref().map(|(p, _)| p))
            .finish_non_exhaustive()
    }
}

/// Every topic with its schema name and schema text.
pub fn topics() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut v: Vec<_> = MapLayer::ALL
        .iter()
        .map(|l| (l.topic(), GRID_NAME, GRID_JSON))
        .collect();
    v.push((COST_TOPIC, GRID_NAME, GRID_JSON));
    for t in [ROUTE_TOPIC, VEHICLE_TOPIC, OBSTRUCTION_TOPIC] {
        v.push((t, SCENE_UPDATE_NAME, SCENE_UPDATE_JSON));
    }
    v
}

impl FoxgloveSink {
    /// Creates the channels (with `metadata` on each, e.g. the heading shown), then
    /// the MCAP writer at `record` (overwriting the file) and the WebSocket server on
    /// `listen`, whichever are given.
    pub fn open(
        listen: Option<SocketAddr>,
        record: Option<&Path>,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Self, ViewerError> {
        let context = Context::new();
        let mut channels = BTreeMap::new();
        for (topic, name, json) in topics() {
            let channel = context
                .channel_builder(topic)
                .message_encoding(MESSAGE_ENCODING)
                .schema(schema::schema(name, json))
                .metadata(metadata.clone())
                .build_raw()
                .map_err(|e| ViewerError::Foxglove {
                    what: format!("channel {topic}"),
                    reason: e.to_string(),
                })?;
            channels.insert(topic, channel);
        }
        let mcap = match record {
            None => None,
            Some(path) => {
                let file = File::create(path).map_err(|e| ViewerError::Record {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                })?;
                let handle = context
                    .mcap_writer()
                    .create(BufWriter::new(file))
                    .map_err(|e| ViewerError::Record {
                        path: path.to_path_buf(),
                        reason: e.to_string(),
                    })?;
                Some((path.to_path_buf(), handle))
            }
        };
        let resend = Arc::new(AtomicBool::new(false));
        let (server, address) = match listen {
            None => (None, None),
            Some(addr) => {
                let handle = WebSocketServer::new()
                    .name("vctp")
                    .context(&context)
                    .bind(addr.ip().to_string(), addr.port())
                    .listener(Arc::new(ResendOnSubscribe(Arc::clone(&resend))))
                    .start_blocking()
                    .map_err(|e| ViewerError::Listen {
                        address: addr.to_string(),
                        reason: e.to_string(),
                    })?;
                let bound = SocketAddr::new(addr.ip(), handle.port());
                (Some(handle), Some(bound))
            }
        };
        Ok(Self {
            _context: context,
            channels,
            server,
            address,
            mcap,
            resend,
        })
    }

    /// The address the WebSocket server listens on (the port resolved if 0 was asked).
    pub fn address(&self) -> Option<SocketAddr> {
        self.address
    }

    /// Whether a client subscribed since the last call.
    pub fn take_resend(&self) -> bool {
        self.resend.swap(false, Ordering::Relaxed)
    }

    /// Publishes `message` as JSON on `topic` with log time `log_time_ns` (ns since
    /// the Unix epoch). Returns whether a sink took it (false when nobody listens,
    /// then nothing is encoded).
    pub fn publish(
        &self,
        topic: &str,
        message: &impl serde::Serialize,
        log_time_ns: u64,
    ) -> Result<bool, ViewerError> {
        let Some(channel) = self.channels.get(topic) else {
            return Err(ViewerError::Foxglove {
                what: format!("channel {topic}"),
                reason: "no such channel".into(),
            });
        };
        if !channel.has_sinks() {
            return Ok(false);
        }
        let bytes = serde_json::to_vec(message).map_err(|e| ViewerError::Foxglove {
            what: format!("message on {topic}"),
            reason: e.to_string(),
        })?;
        channel.log_with_meta(&bytes, PartialMetadata::with_log_time(log_time_ns));
        Ok(true)
    }

    /// Stops the server (bounded wait) and finishes the recording.
    pub fn close(mut self) -> Result<(), ViewerError> {
        if let Some(server) = self.server.take() {
            let shutdown = server.stop();
            let (tx, rx) = std::sync::mpsc::channel();
            let waiter = std::thread::Builder::new()
                .name("foxglove-stop".into())
                .spawn(move || {
                    shutdown.wait_blocking();
                    let _ = tx.send(());
                });
            if waiter.is_ok() && rx.recv_timeout(SERVER_STOP_TIMEOUT).is_err() {
                tracing::warn!("the Foxglove WebSocket server did not stop within 1 s");
            }
        }
        if let Some((path, handle)) = self.mcap.take() {
            handle.close().map_err(|e| ViewerError::Record {
                path,
                reason: e.to_string(),
            })?;
        }
        Ok(())
    }
}
