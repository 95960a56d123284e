//! IPC overhead per message over iceoryx2 (docs/design.md §10: ≤ 50 µs p99): a publisher
//! process sends `vctp/map/increments` samples of typical sizes (copy once into the
//! loan, stamp `sent_ns`, send, notify); a subscriber process (this example started
//! again with `--child`) waits on a WaitSet and records receive time − `sent_ns`
//! (CLOCK_MONOTONIC, same machine) per message. Prints one JSON line.
//!
//! `cargo run --release -p ipc-types --example ipc_latency [-- --messages 2000 --period-us 2000]`

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use ipc_types::transport::{
    attach_error, create_node, create_waitset, settings, unique_prefix, wait_once,
    IncrementPublisher, IncrementSubscriber, IpcCleanup, Wake,
};
use ipc_types::{MapCell, MapIncrementHeader, PROTOCOL_VERSION};

/// Patch sizes (cells): a 2 × 2 m patch at 0.2 m, a 10 × 10 m patch, a whole 200 × 120 map.
const SIZES: [(u32, u32); 3] = [(10, 10), (50, 50), (200, 120)];

struct Options {
    child: bool,
    prefix: String,
    messages: usize,
    period: Duration,
}

fn options() -> Result<Options> {
    let mut o = Options {
        child: false,
        prefix: String::new(),
        messages: 2000,
        period: Duration::from_micros(2000),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--child" => o.child = true,
            "--prefix" => o.prefix = args.next().context("--prefix needs a value")?,
            "--messages" => {
                o.messages = args.next().context("--messages needs a value")?.parse()?
            }
            "--period-us" => {
                o.period = Duration::from_micros(
                    args.next().context("--period-us needs a value")?.parse()?,
                )
            }
            other => bail!("unknown argument {other}"),
        }
    }
    Ok(o)
}

struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The `p`-th percentile (0–100) of latencies in ns, in µs (nearest rank).
fn percentile(sorted: &[u64], p: f64) -> f64 {
    let us: Vec<f64> = sorted.iter().map(|&ns| ns as f64 / 1000.0).collect();
    ipc_types::stats::percentile_sorted(&us, p / 100.0)
}

fn child(o: &Options) -> Result<()> {
    let node = create_node("ipc_latency_sub", Some(&o.prefix))?;
    let sub = IncrementSubscriber::create(&node, &settings::MAP_INCREMENTS)?;
    let ws = create_waitset()?;
    let _g = ws
        .attach_notification(sub.listener())
        .map_err(attach_error)?;
    println!("READY");
    // One warm-up message per size (not measured) precedes the measured ones.
    let total = (o.messages + 1) * SIZES.len();
    let mut seen = [0usize; SIZES.len()];
    let mut lat: Vec<Vec<u64>> = vec![Vec::with_capacity(o.messages); SIZES.len()];
    let mut received = 0usize;
    let mut tracker = ipc_types::SeqTracker::new();
    let end = Instant::now() + Duration::from_secs(120);
    while received + (tracker.lost() as usize) < total && Instant::now() < end {
        if wait_once(&ws, Duration::from_millis(100))? == Wake::Terminate {
            break;
        }
        sub.drain_events()?;
        while let Some(s) = sub.receive()? {
            let now = ipc_types::monotonic_ns();
            let h = s.user_header();
            let cells = s.payload().len();
            tracker.observe(s.origin().value(), h.seq);
            if let Some(k) = SIZES.iter().position(|&(w, hh)| (w * hh) as usize == cells) {
                seen[k] += 1;
                if seen[k] > 1 {
                    lat[k].push(now.saturating_sub(h.sent_ns));
                }
            }
            received += 1;
        }
    }
    let mut parts = Vec::new();
    for (k, v) in lat.iter_mut().enumerate() {
        v.sort_unstable();
        let (w, h) = SIZES[k];
        parts.push(format!(
            "{{\"cells\":{},\"bytes\":{},\"n\":{},\"p50_us\":{:.1},\"p99_us\":{:.1},\"max_us\":{:.1}}}",
            w * h,
            88 + 16 * w * h,
            v.len(),
            percentile(v, 50.0),
            percentile(v, 99.0),
            percentile(v, 100.0)
        ));
    }
    println!(
        "{{\"bench\":\"ipc_overhead_per_message\",\"service\":\"vctp/map/increments\",\"received\":{received},\"lost\":{},\"sizes\":[{}]}}",
        tracker.lost(),
        parts.join(",")
    );
    Ok(())
}

fn parent(o: &Options) -> Result<()> {
    let prefix = unique_prefix("bench");
    // Declared before the child's guard, so it drops after the child is reaped.
    let _ipc = IpcCleanup::new(&prefix);
    let exe = std::env::current_exe()?;
    let mut reap = Reap(
        Command::new(exe)
            .args([
                "--child",
                "--prefix",
                &prefix,
                "--messages",
                &o.messages.to_string(),
            ])
            .stdout(Stdio::piped())
            .spawn()?,
    );
    let stdout = reap.0.stdout.take().context("child stdout")?;
    let mut lines = BufReader::new(stdout).lines();
    match lines.next() {
        Some(Ok(l)) if l == "READY" => {}
        other => bail!("subscriber did not start: {other:?}"),
    }
    let node = create_node("ipc_latency_pub", Some(&prefix))?;
    let mut publisher = IncrementPublisher::create(&node, &settings::MAP_INCREMENTS)?;
    let connected_by = Instant::now() + Duration::from_secs(10);
    while publisher.subscriber_count() < 1 {
        if Instant::now() > connected_by {
            bail!("subscriber never connected");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let cell = MapCell {
        z_support_m: 1.0,
        z_upper_m: 1.0,
        confidence: 1.0,
        surface: 3,
        flags: 3,
        reserved: 0,
    };
    for (w, h) in SIZES {
        let cells = vec![cell; (w * h) as usize];
        let header = MapIncrementHeader {
            schema_version: PROTOCOL_VERSION,
            resolution_m: 0.2,
            width: 200,
            height: 120,
            patch_w: w,
            patch_h: h,
            ..Default::default()
        };
        // Warm-up: grow the data segment before measuring (PowerOfTwo growth).
        publisher.publish_slice(header, &cells)?;
        let mut next = Instant::now();
        for _ in 0..o.messages {
            next += o.period;
            publisher.publish_slice(header, &cells)?;
            if let Some(d) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(d);
            }
        }
    }
    let result = lines.next().context("no result from the subscriber")??;
    println!("{result}");
    let _ = reap.0.wait();
    Ok(())
}

fn main() -> Result<()> {
    let o = options()?;
    if o.child {
        child(&o)
    } else {
        parent(&o)
    }
}
