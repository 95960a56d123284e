//! `vctp status [--prefix P] [--window-s S] [--json]`: what runs under a prefix —
//! its iceoryx2 nodes (name, process, alive or dead), its services (messaging
//! pattern, nodes attached) and, watched for `--window-s`, the message rate and the
//! newest header of each output stream (cost updates, routes, vehicle poses), and
//! each stage's own counters from `vctp/stage/counters` (docs/ipc.md §4.10).
//! Like `iox2 node list` / `iox2 service list`, plus the pipeline's own streams.
//! Exit 0 when at least one node is alive under the prefix, 1 otherwise.

use crate::LaunchError;
use clap::Args as ClapArgs;
use ipc_types::transport::{
    create_node, list_nodes, list_services, CountersSubscriber, NodeInfo, NodeLife, Observer,
    PoseSubscriber, ServiceInfo,
};
use ipc_types::StageCounters;
use serde_json::json;
use std::time::{Duration, Instant};

/// Arguments of `vctp status`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// iceoryx2 prefix of the pipeline (the one `vctp run` prints in its first
    /// timeline line, or gave its stages with `--prefix`).
    #[arg(long, env = "VCTP_PREFIX")]
    pub prefix: Option<String>,
    /// How long to watch the output streams for their message rates, s.
    #[arg(long, default_value_t = 1.0, value_parser = ipc_types::bounds::bounded_f64(0.1, 60.0, "s"))]
    pub window_s: f64,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// One output stream as watched.
#[derive(Debug, Clone, Default, PartialEq)]
struct StreamSeen {
    /// Messages in the window.
    messages: u64,
    /// The newest message's header, in words (`None`: none seen).
    newest: Option<String>,
}

impl StreamSeen {
    fn rate_hz(&self, window_s: f64) -> f64 {
        self.messages as f64 / window_s
    }
}

/// The newest counters sample of each stage process (by stage name and pid, in
/// the order first seen), and the samples refused by their check.
#[derive(Debug, Default)]
struct CountersSeen {
    stages: Vec<StageCounters>,
    refused: u64,
}

impl CountersSeen {
    fn take(&mut self, subscriber: &CountersSubscriber) -> Result<(), LaunchError> {
        for c in subscriber.take_all()? {
            if c.check().is_err() {
                self.refused += 1;
                continue;
            }
            match self
                .stages
                .iter_mut()
                .find(|s| s.pid == c.pid && s.stage == c.stage)
            {
                Some(s) if s.seq <= c.seq || s.stamp_ns != c.stamp_ns => *s = c,
                Some(_) => {}
                None => self.stages.push(c),
            }
        }
        Ok(())
    }

    /// Whether every alive node (other than this command's) has shown counters.
    fn covers(&self, nodes: &[NodeInfo]) -> bool {
        nodes
            .iter()
            .filter(|n| n.state == NodeLife::Alive && n.name != STATUS_NODE)
            .all(|n| self.stages.iter().any(|s| s.stage_name() == n.name))
    }
}

/// This command's node name.
const STATUS_NODE: &str = "vctp-status";

/// How long `watch` waits at most for counters beyond the window: stages publish
/// them once per second.
const COUNTERS_WAIT: Duration = Duration::from_millis(1500);

/// Watches cost updates, routes and poses for `window`, and the stages' counters
/// (up to [`COUNTERS_WAIT`] if the window is shorter and some are still missing).
fn watch(
    prefix: Option<&str>,
    window: Duration,
    nodes: &[NodeInfo],
) -> Result<([StreamSeen; 3], CountersSeen), LaunchError> {
    let node = create_node(STATUS_NODE, prefix)?;
    let observer = Observer::create(&node)?;
    let poses = PoseSubscriber::create(&node)?;
    let counters_sub = CountersSubscriber::create(&node)?;
    let mut counters = CountersSeen::default();
    let mut seen: [StreamSeen; 3] = Default::default();
    let start = Instant::now();
    let end = start + window;
    while Instant::now() < end {
        counters.take(&counters_sub)?;
        let left = end.saturating_duration_since(Instant::now());
        let obs = observer.wait(left.min(Duration::from_millis(100)))?;
        seen[0].messages += obs.costs.len() as u64;
        if let Some(c) = obs.costs.last() {
            seen[0].newest = Some(format!(
                "seq {} (map_seq {}), {} cells",
                c.header.seq, c.header.map_seq, c.cells
            ));
        }
        seen[1].messages += obs.routes.len() as u64;
        if let Some(r) = obs.routes.last() {
            seen[1].newest = Some(format!(
                "seq {}, goal {}, {} {}, {} samples",
                r.header.seq,
                r.header.goal_id,
                crate::timeline::event_name(r.header.event),
                crate::timeline::outcome_name(r.header.outcome),
                r.samples.len()
            ));
        }
        let batch = poses.take_newest()?;
        seen[2].messages += batch.accepted;
        if let Some(p) = batch.newest {
            seen[2].newest = Some(format!(
                "({:.2}, {:.2}) ψ {:.0}°",
                p.x_m,
                p.y_m,
                p.psi_rad.to_degrees()
            ));
        }
        if obs.terminate {
            break;
        }
    }
    let counters_end = start + window.max(COUNTERS_WAIT);
    loop {
        counters.take(&counters_sub)?;
        if counters.covers(nodes) || Instant::now() >= counters_end {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok((seen, counters))
}

/// Seconds since the stage started (its `stamp_ns`, CLOCK_MONOTONIC of this host).
fn uptime_s(c: &StageCounters) -> f64 {
    ipc_types::monotonic_ns().saturating_sub(c.stamp_ns) as f64 * 1e-9
}

fn counters_text(c: &StageCounters) -> String {
    c.entries()
        .map(|(name, value)| format!("{name} {value}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn counters_json(c: &StageCounters) -> serde_json::Value {
    let values: serde_json::Map<String, serde_json::Value> = c
        .entries()
        .map(|(name, value)| (name, json!(value)))
        .collect();
    json!({
        "stage": c.stage_name(),
        "pid": c.pid,
        "uptime_s": uptime_s(c),
        "final": c.is_final(),
        "seq": c.seq,
        "values": values,
    })
}

fn print_text(
    prefix: &str,
    nodes: &[NodeInfo],
    services: &[ServiceInfo],
    streams: &[StreamSeen; 3],
    counters: &CountersSeen,
    window_s: f64,
) {
    let alive = nodes.iter().filter(|n| n.state == NodeLife::Alive).count();
    println!(
        "prefix {prefix}: {alive} node(s) alive, {} dead or unknown",
        nodes.len() - alive
    );
    println!("\n{:<24} {:>8}  {:<12} state", "node", "pid", "executable");
    for n in nodes {
        let pid = n.pid.map_or_else(|| "—".to_string(), |p| p.to_string());
        let name = if n.name.is_empty() {
            "(unnamed)"
        } else {
            &n.name
        };
        println!(
            "{name:<24} {pid:>8}  {:<12} {}",
            n.executable,
            n.state.name()
        );
    }
    println!("\n{:<32} {:<18} nodes", "service", "pattern");
    for s in services {
        println!("{:<32} {:<18} {}", s.name, s.pattern, s.nodes);
    }
    println!("\nwatched {window_s} s");
    for (name, s) in ["cost updates", "routes", "vehicle poses"]
        .iter()
        .zip(streams)
    {
        println!(
            "{name:<14} {:>5} messages  {:>7.1} Hz  newest {}",
            s.messages,
            s.rate_hz(window_s),
            s.newest.as_deref().unwrap_or("—")
        );
    }
    println!("\ncounters (vctp/stage/counters)");
    if counters.stages.is_empty() {
        println!("  none received (stages publish them once per second)");
    }
    for c in &counters.stages {
        println!(
            "{:<14} pid {:>7}, up {:.1} s{}: {}",
            c.stage_name(),
            c.pid,
            uptime_s(c),
            if c.is_final() { " (stopped)" } else { "" },
            counters_text(c)
        );
    }
    if counters.refused > 0 {
        println!("  {} invalid counters sample(s) refused", counters.refused);
    }
}

/// Runs `vctp status`; returns the process exit code.
pub fn run(args: &Args) -> Result<u8, LaunchError> {
    let prefix = args.prefix.as_deref();
    let shown = prefix.unwrap_or(ipc_types::transport::DEFAULT_PREFIX);
    // Listed before this command's own node exists.
    let nodes = list_nodes(prefix)?;
    let services = list_services(prefix)?;
    if !nodes.iter().any(|n| n.state == NodeLife::Alive) {
        let dead = nodes.len();
        if args.json {
            println!(
                "{}",
                json!({"prefix": shown, "alive": 0, "nodes": dead, "services": services.len()})
            );
        }
        eprintln!(
            "vctp status: no live iceoryx2 node under prefix {shown} ({dead} dead or unknown, {} services left)",
            services.len()
        );
        return Ok(1);
    }
    let (streams, counters) = watch(prefix, Duration::from_secs_f64(args.window_s), &nodes)?;
    if args.json {
        let nodes_json: Vec<_> = nodes
            .iter()
            .map(|n| json!({"name": n.name, "pid": n.pid, "executable": n.executable, "state": n.state.name()}))
            .collect();
        let services_json: Vec<_> = services
            .iter()
            .map(|s| json!({"name": s.name, "pattern": s.pattern, "nodes": s.nodes}))
            .collect();
        let stream_json = |s: &StreamSeen| json!({"messages": s.messages, "rate_hz": s.rate_hz(args.window_s), "newest": s.newest});
        println!(
            "{}",
            json!({
                "prefix": shown,
                "alive": nodes.iter().filter(|n| n.state == NodeLife::Alive).count(),
                "nodes": nodes_json,
                "services": services_json,
                "window_s": args.window_s,
                "streams": {
                    "cost_updates": stream_json(&streams[0]),
                    "routes": stream_json(&streams[1]),
                    "vehicle_poses": stream_json(&streams[2]),
                },
                "counters": counters.stages.iter().map(counters_json).collect::<Vec<_>>(),
                "counters_refused": counters.refused,
            })
        );
    } else {
        print_text(shown, &nodes, &services, &streams, &counters, args.window_s);
    }
    Ok(0)
}
