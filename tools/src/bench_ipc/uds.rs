//! The copying transport of `vctp bench ipc --compare uds`: what a user would
//! otherwise write. Each message is serialised into one buffer (a 40-byte frame
//! header — length, seq, t0_ns, checksum, flags as little-endian u64 — then the
//! payload bytes, a copy) and written with one `write_all` on a Unix stream socket
//! (the kernel copies it in); the receiver blocks in `read_exact` for the header and
//! then the payload into its reused buffer (the kernel copies it out).

use super::child::Tally;
use super::{Message, Sender};
use anyhow::{Context, Result};
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};

const FRAME_HEADER: usize = 40;

/// Removes the socket file on drop.
pub(crate) struct SocketFile(pub PathBuf);

impl Drop for SocketFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The sending side: the connected socket and the reused serialisation buffer.
pub(crate) struct UdsSender {
    stream: UnixStream,
    frame: Vec<u8>,
    seq: u64,
}

impl UdsSender {
    /// Connects to the child's socket at `path`.
    pub(crate) fn connect(path: &Path) -> Result<Self> {
        let stream = UnixStream::connect(path)
            .with_context(|| format!("connecting to {}", path.display()))?;
        Ok(Self {
            stream,
            frame: Vec::new(),
            seq: 0,
        })
    }
}

impl Sender for UdsSender {
    fn send(&mut self, m: &Message<'_>, t0_ns: u64) -> Result<()> {
        self.seq += 1;
        self.frame.clear();
        for w in [
            m.bytes.len() as u64,
            self.seq,
            t0_ns,
            m.checksum,
            u64::from(m.warmup),
        ] {
            self.frame.extend_from_slice(&w.to_le_bytes());
        }
        self.frame.extend_from_slice(m.bytes);
        self.stream.write_all(&self.frame)?;
        Ok(())
    }
}

fn word(h: &[u8; FRAME_HEADER], k: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&h[8 * k..8 * k + 8]);
    u64::from_le_bytes(w)
}

/// Listens on `path`, accepts the sender and receives `expected` messages into
/// `tally` (or until the sender closes).
pub(crate) fn receive(
    path: &str,
    sizes: &[usize],
    expected: usize,
    tally: &mut Tally,
) -> Result<()> {
    let listener = UnixListener::bind(path).with_context(|| format!("binding {path}"))?;
    println!("READY");
    let (mut stream, _) = listener.accept()?;
    let mut buf = vec![0u8; sizes.iter().copied().max().unwrap_or(0)];
    let mut h = [0u8; FRAME_HEADER];
    while tally.total() < expected {
        match stream.read_exact(&mut h) {
            Err(e) if e.kind() == ErrorKind::UnexpectedEof => break,
            r => r?,
        }
        let len = usize::try_from(word(&h, 0))?;
        if len > buf.len() {
            buf.resize(len, 0);
        }
        stream.read_exact(&mut buf[..len])?;
        let now = ipc_types::monotonic_ns();
        let latency = now.saturating_sub(word(&h, 2));
        tally.record(&buf[..len], word(&h, 3), word(&h, 4) == 1, (latency, None));
    }
    Ok(())
}
