//! `vctp bench ipc` (docs/design.md §10, issue 25): the same payloads over iceoryx2
//! (the pipeline's `StreamPublisher`: loan, copy the bytes into the loan, send,
//! notify; the receiver wakes on a WaitSet) and, with `--compare uds`, over a Unix
//! domain socket (serialise header + bytes into a buffer, one length-prefixed
//! write; the receiver blocks in `read`). Same layout for both: this process sends,
//! one child process per transport (this binary again, `--child`) receives. One-way
//! latency on the shared CLOCK_MONOTONIC: sender's clock just before the publish
//! call (before the copy) → receiver's clock when the whole message is in its hands.
//! Each receiver checks every message's checksum (after taking the time).

mod child;
mod iceoryx;
mod plot;
mod report;
mod uds;

use anyhow::{bail, Context, Result};
use clap::{Args as ClapArgs, ValueEnum};
use std::io::{BufRead, BufReader, Lines};
use std::path::PathBuf;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

pub(crate) use child::{checksum, Received};

/// Default payload sizes, bytes: a 1.7 KB increment patch, a 40 KB patch, a 384 KB
/// cost update, 3 MB.
const DEFAULT_SIZES: &str = "1700,40000,384000,3000000";

/// A transport of the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Transport {
    /// iceoryx2 publish-subscribe with a WaitSet wake-up (the pipeline's transport).
    Iceoryx2,
    /// A Unix domain socket carrying length-prefixed, serialised copies.
    Uds,
}

/// Arguments of `vctp bench ipc`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Payload sizes, bytes, comma-separated.
    #[arg(long, default_value = DEFAULT_SIZES, value_delimiter = ',', value_parser = ipc_types::bounds::bounded_usize(16, 64 << 20, "bytes"))]
    pub sizes: Vec<usize>,
    /// Also send the same messages over this copying transport.
    #[arg(long)]
    pub compare: Option<Transport>,
    /// Measured messages per size and transport.
    #[arg(long, default_value_t = 2000, value_parser = ipc_types::bounds::bounded_usize(1, 1_000_000, "messages"))]
    pub messages: usize,
    /// Unmeasured messages per size and transport before the measured ones.
    #[arg(long, default_value_t = 32, value_parser = ipc_types::bounds::bounded_usize(0, 100_000, "messages"))]
    pub warmup: usize,
    /// Send period, µs (a message is sent at once when the previous one was late).
    #[arg(long, default_value_t = 2000, value_parser = ipc_types::bounds::bounded_usize(0, 1_000_000, "µs"))]
    pub period_us: usize,
    /// Do not touch the iceoryx2 data segment's pages before measuring (see
    /// `ipc_types::transport::prefault`): shows what first-touch page faults cost.
    #[arg(long)]
    pub no_prefault: bool,
    /// Print only the JSON object.
    #[arg(long)]
    pub json: bool,
    /// Draw p50/p99 against the size per transport into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Internal: run as the receiving child of this transport.
    #[arg(long, hide = true)]
    pub child: Option<Transport>,
    /// Internal: the child's iceoryx2 prefix or socket path.
    #[arg(long, hide = true)]
    pub endpoint: Option<String>,
}

/// The iceoryx2 service of the benchmark (under a unique prefix).
pub(crate) const SERVICE: &str = "vctp/bench/ipc";

/// How one message is sent: bytes, seq from 1, whether it is a warm-up.
pub(crate) struct Message<'a> {
    /// The payload.
    pub bytes: &'a [u8],
    /// [`checksum`] of the payload.
    pub checksum: u64,
    /// Unmeasured warm-up message.
    pub warmup: bool,
}

/// A sending side of one transport.
pub(crate) trait Sender {
    /// Sends one message; `t0_ns` is the CLOCK_MONOTONIC time before any copy.
    fn send(&mut self, m: &Message<'_>, t0_ns: u64) -> Result<()>;
}

/// A receiving child process: killed and reaped on drop.
struct ChildProc {
    child: Child,
    lines: Lines<BufReader<ChildStdout>>,
}

impl ChildProc {
    fn spawn(args: &Args, t: Transport, endpoint: &str) -> Result<Self> {
        let exe = std::env::current_exe()?;
        let sizes: Vec<String> = args.sizes.iter().map(|s| s.to_string()).collect();
        let mut child = Command::new(exe)
            .args(["bench", "ipc", "--child"])
            .arg(match t {
                Transport::Iceoryx2 => "iceoryx2",
                Transport::Uds => "uds",
            })
            .args(["--endpoint", endpoint, "--sizes", &sizes.join(",")])
            .args(["--messages", &args.messages.to_string()])
            .args(["--warmup", &args.warmup.to_string()])
            .args(args.no_prefault.then_some("--no-prefault"))
            .stdout(Stdio::piped())
            .spawn()
            .context("starting the receiving child")?;
        let stdout = child.stdout.take().context("child stdout")?;
        let mut lines = BufReader::new(stdout).lines();
        match lines.next() {
            Some(Ok(l)) if l == "READY" => {}
            other => bail!("the {t:?} receiver did not start: {other:?}"),
        }
        Ok(Self { child, lines })
    }

    fn result(mut self) -> Result<Vec<Received>> {
        let line = self.lines.next().context("no result from a receiver")??;
        Ok(serde_json::from_str(&line)?)
    }
}

impl Drop for ChildProc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Deterministic pseudo-random payload of `bytes` bytes (seeded by the size).
fn payload(bytes: usize) -> Vec<u8> {
    let mut rng = terrain::scenario::SplitMix64::new(bytes as u64);
    let mut v = Vec::with_capacity(bytes + 8);
    while v.len() < bytes {
        v.extend_from_slice(&rng.next_u64().to_le_bytes());
    }
    v.truncate(bytes);
    v
}

/// Sends warm-up + measured messages of every size over each sender in turn (per
/// size: iceoryx2 then the comparison), paced at `period`.
fn drive(args: &Args, senders: &mut [&mut dyn Sender]) -> Result<()> {
    let period = Duration::from_micros(args.period_us as u64);
    for &bytes in &args.sizes {
        let mut buf = payload(bytes);
        for s in senders.iter_mut() {
            let mut next = Instant::now();
            for k in 0..args.warmup + args.messages {
                if let Some(d) = next.checked_duration_since(Instant::now()) {
                    std::thread::sleep(d);
                }
                next = Instant::now() + period;
                // Each message differs (its index in the first 8 bytes). Its
                // checksum is taken before the clock, and the sender sleeps right
                // after sending: computed after the send (≈ 1 ms for 3 MB), it held
                // a core while the receiver waited to be woken on the loaded
                // 2-core machine, and that wait was counted as latency.
                let n = buf.len().min(8);
                buf[..n].copy_from_slice(&(k as u64).to_le_bytes()[..n]);
                let m = Message {
                    bytes: &buf,
                    checksum: checksum(&buf),
                    warmup: k < args.warmup,
                };
                s.send(&m, ipc_types::monotonic_ns())?;
            }
        }
    }
    Ok(())
}

/// Runs `vctp bench ipc`.
pub(crate) fn run(args: &Args) -> Result<()> {
    if let Some(t) = args.child {
        let endpoint = args
            .endpoint
            .as_deref()
            .context("--child needs --endpoint")?;
        let per_size = args.warmup + args.messages;
        return child::run(t, endpoint, &args.sizes, per_size, !args.no_prefault);
    }
    let load_before = report::load_1min();
    let prefix = ipc_types::transport::unique_prefix("bipc");
    let _ipc = ipc_types::transport::IpcCleanup::new(&prefix);
    let max_bytes = args.sizes.iter().copied().max().unwrap_or(16);
    let ice_child = ChildProc::spawn(args, Transport::Iceoryx2, &prefix)?;
    let mut ice = iceoryx::IceSender::connect(&prefix, max_bytes, !args.no_prefault)?;
    let socket = std::env::temp_dir().join(format!("{prefix}.sock"));
    let _sock_guard = uds::SocketFile(socket.clone());
    let uds_child = match args.compare {
        Some(Transport::Uds) => Some((
            ChildProc::spawn(args, Transport::Uds, &socket.to_string_lossy())?,
            uds::UdsSender::connect(&socket)?,
        )),
        _ => None,
    };
    let (uds_proc, mut uds_sender) = match uds_child {
        Some((p, s)) => (Some(p), Some(s)),
        None => (None, None),
    };
    {
        let mut senders: Vec<&mut dyn Sender> = vec![&mut ice];
        if let Some(s) = uds_sender.as_mut() {
            senders.push(s);
        }
        drive(args, &mut senders)?;
    }
    ice.finish()?;
    let ice_rx = ice_child.result()?;
    drop(uds_sender);
    let uds_rx = uds_proc.map(ChildProc::result).transpose()?;
    let rep = report::Report::new(args, &ice_rx, uds_rx.as_deref(), load_before)?;
    if let Some(png) = &args.png {
        plot::draw(png, &rep).with_context(|| format!("writing {}", png.display()))?;
    }
    rep.print(args.json)?;
    rep.check_intact()
}
