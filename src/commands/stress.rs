//! `vctp stress`: drives synthetic increments (random M × M m terrain bumps on a
//! fully observed map) through the real costd and plannerd processes at a fixed
//! rate, and prints the end-to-end latency distribution per stage (increment
//! published → cost update published → route status published, from the `sent_ns`
//! stamps), plus dropped and resynced counts. `--json` prints one JSON object.

use crate::launcher::bumps::{BumpParams, BumpSource};
use crate::launcher::locate::{start_daemons_and_send_goal, Stages};
use crate::launcher::run_prefix;
use crate::launcher::summary::Percentiles;
use crate::launcher::supervisor::Supervisor;
use crate::launcher::timeline::span_ms;
use anyhow::{bail, Result};
use clap::Args as ClapArgs;
use ipc_types::transport::{create_node, goal_request, MapSnapshotServer};
use ipc_types::transport::{CostSeen, GoalPublisher, Observer, RouteSeen};
use ipc_types::{cost_flags, monotonic_ns, RouteEvent};
use mapper::daemon::MapSource;
use serde_json::json;
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Arguments of `vctp stress`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Increments per second.
    #[arg(long, default_value_t = 50.0, value_parser = ipc_types::bounds::bounded_f64(0.1, 1000.0, "increments per second"))]
    pub rate: f64,
    /// Edge of each random patch, m.
    #[arg(long, default_value_t = 2.0, value_parser = ipc_types::bounds::bounded_f64(0.2, 40.0, "m"))]
    pub patch: f64,
    /// Measured duration, s.
    #[arg(long, default_value_t = 10.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub duration: f64,
    /// Largest bump height, m.
    #[arg(long, default_value_t = 0.04, value_parser = ipc_types::bounds::bounded_f64(0.0, 10.0, "m"))]
    pub amplitude: f64,
    /// Policy (A, B, D, E, F).
    #[arg(long, default_value = "A")]
    pub policy: String,
    /// Cost method of costd (baseline, no-surface, slope-magnitude,
    /// heading-average, center-cell, center-surface, body-center, body-contacts,
    /// vctp).
    #[arg(long, default_value = "vctp")]
    pub method: costd::Method,
    /// iceoryx2 prefix (default: unique for this run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The synthetic map source: the replayer's publish-and-serve logic.
struct Publisher {
    source: MapSource,
    server: MapSnapshotServer,
    published: usize,
}

impl Publisher {
    fn publish(
        &mut self,
        h: ipc_types::MapIncrementHeader,
        cells: &[ipc_types::MapCell],
    ) -> Result<u64> {
        let seq = self.source.publish(self.published, &h, cells)?;
        self.published += 1;
        Ok(seq)
    }

    fn serve(&mut self) -> Result<()> {
        Ok(self.source.serve(&self.server)?)
    }
}

#[derive(Default)]
struct Seen {
    costs: Vec<CostSeen>,
    routes: Vec<RouteSeen>,
}

fn pump(
    observer: &Observer,
    publisher: &mut Publisher,
    seen: &mut Seen,
    wait: Duration,
) -> Result<bool> {
    let obs = observer.wait(wait)?;
    seen.costs.extend(obs.costs);
    seen.routes.extend(obs.routes);
    publisher.serve()?;
    Ok(obs.terminate)
}

/// Runs the stress test (and removes its generated prefix's files afterwards).
pub fn run(args: Args) -> Result<()> {
    let prefix = args.prefix.clone().unwrap_or_else(run_prefix);
    if let Some(p) = &args.prefix {
        crate::launcher::supervisor::refuse_prefix_in_use(p)?;
    }
    let result = run_with_prefix(&args, &prefix);
    if args.prefix.is_none() {
        crate::launcher::cleanup::remove_prefix_files(&prefix);
    }
    result
}

fn run_with_prefix(args: &Args, prefix: &str) -> Result<()> {
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 10_000.0) {
        bail!("--rate {} must be in (0, 10000] increments/s", args.rate);
    }
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 3600.0) {
        bail!("--duration {} must be in (0, 3600] s", args.duration);
    }
    if !(args.amplitude.is_finite() && args.amplitude >= 0.0 && args.amplitude <= 1.0) {
        bail!("--amplitude {} must be in [0, 1] m", args.amplitude);
    }
    let mut source = BumpSource::new(BumpParams {
        patch_m: args.patch,
        amplitude_m: args.amplitude,
        ..BumpParams::default()
    })?;
    let node = create_node("vctp-stress", Some(prefix))?;
    let (map_source, server) = MapSource::create(&node)?;
    let mut publisher = Publisher {
        source: map_source,
        server,
        published: 0,
    };
    let observer = Observer::create(&node)?;
    let mut goals = GoalPublisher::create(&node)?;
    let mut sup = Supervisor::new(0);
    let info = source.scenario().clone();
    let goal = goal_request(
        1,
        (
            info.start_x_m,
            info.start_y_m,
            info.start_psi_deg.to_radians(),
        ),
        (info.goal_x_m, info.goal_y_m),
    );
    start_daemons_and_send_goal(
        &mut sup,
        &Stages::new(prefix)?,
        (&args.policy, args.method),
        &mut goals,
        goal,
        || publisher.source.subscriber_count() >= 2,
    )?;
    let (h, cells) = source.base_increment();
    let base_seq = publisher.publish(h, &cells)?;
    let mut seen = Seen::default();
    // Warm-up: the base map is compiled and the first route planned.
    let deadline = Instant::now() + Duration::from_secs(120);
    while !seen.routes.iter().any(|r| r.header.map_seq >= base_seq) {
        if Instant::now() > deadline {
            bail!("no route for the base map within 120 s");
        }
        if pump(
            &observer,
            &mut publisher,
            &mut seen,
            Duration::from_millis(50),
        )? {
            bail!("interrupted");
        }
        if let Some(e) = sup.poll().into_iter().next() {
            bail!("a stage died during warm-up: {e}");
        }
    }
    let warm_routes = seen.routes.len();
    let warm_costs = seen.costs.len();
    let period = ipc_types::bounds::duration("--rate", 1.0 / args.rate)?;
    let total = (args.duration * args.rate).round().max(1.0) as u64;
    let t_start = Instant::now();
    let mut bump_seqs = Vec::with_capacity(total as usize);
    for k in 0..total {
        let due = t_start + period.mul_f64(k as f64);
        loop {
            let now = Instant::now();
            if now >= due {
                break;
            }
            if pump(&observer, &mut publisher, &mut seen, due - now)? {
                bail!("interrupted");
            }
        }
        let (h, cells) = source.next_bump(monotonic_ns());
        bump_seqs.push(publisher.publish(h, &cells)?);
    }
    let last = bump_seqs.last().copied().unwrap_or(base_seq);
    let settle_end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < settle_end {
        let cost_done = seen
            .costs
            .iter()
            .filter(|c| c.header.map_seq >= last)
            .map(|c| c.header.seq)
            .min();
        let done = cost_done.is_some_and(|cs| seen.routes.iter().any(|r| r.header.cost_seq >= cs));
        if done {
            break;
        }
        pump(
            &observer,
            &mut publisher,
            &mut seen,
            Duration::from_millis(50),
        )?;
    }
    let crashed: Vec<String> = sup.poll().into_iter().map(|e| e.to_string()).collect();
    sup.shutdown(Duration::from_secs(3));
    report(
        args,
        &seen,
        warm_costs,
        warm_routes,
        &bump_seqs,
        publisher.source.served(),
        &crashed,
        source.patch_cells(),
    )
}

#[allow(clippy::too_many_arguments)]
fn report(
    args: &Args,
    seen: &Seen,
    warm_costs: usize,
    warm_routes: usize,
    bump_seqs: &[u64],
    snapshots_served: u64,
    crashed: &[String],
    patch_cells: u32,
) -> Result<()> {
    let costs = &seen.costs[warm_costs.min(seen.costs.len())..];
    let routes = &seen.routes[warm_routes.min(seen.routes.len())..];
    let cost_sent: HashMap<u64, u64> = costs
        .iter()
        .map(|c| (c.header.seq, c.header.sent_ns))
        .collect();
    let inc_cost: Vec<f64> = costs
        .iter()
        .filter_map(|c| span_ms(c.header.source_sent_ns, c.header.sent_ns))
        .collect();
    let compute: Vec<f64> = costs
        .iter()
        .map(|c| c.header.compute_ns as f64 / 1e6)
        .collect();
    let retained = |r: &&RouteSeen| r.header.event == RouteEvent::Retained.code();
    let status = |r: &&RouteSeen| {
        r.header.event != RouteEvent::Repaired.code() && r.header.source_sent_ns > 0
    };
    let cost_route: Vec<f64> = routes
        .iter()
        .filter(status)
        .filter_map(|r| {
            cost_sent
                .get(&r.header.cost_seq)
                .and_then(|&c| span_ms(c, r.header.sent_ns))
        })
        .collect();
    let end_to_end: Vec<f64> = routes
        .iter()
        .filter(status)
        .filter_map(|r| span_ms(r.header.source_sent_ns, r.header.sent_ns))
        .collect();
    let check: Vec<f64> = routes
        .iter()
        .filter(retained)
        .map(|r| r.header.plan_ns as f64 / 1e6)
        .collect();
    let repairs: Vec<f64> = routes
        .iter()
        .filter(|r| r.header.event == RouteEvent::Repaired.code())
        .map(|r| r.header.plan_ns as f64 / 1e6)
        .collect();
    let reflected: std::collections::HashSet<u64> =
        costs.iter().map(|c| c.header.map_seq).collect();
    let not_reflected = bump_seqs.iter().filter(|s| !reflected.contains(s)).count();
    let resync_updates = costs
        .iter()
        .filter(|c| c.header.flags & cost_flags::RESYNC != 0)
        .count();
    let routed: std::collections::HashSet<u64> = routes.iter().map(|r| r.header.cost_seq).collect();
    let costs_without_route = costs
        .iter()
        .filter(|c| !routed.contains(&c.header.seq))
        .count();
    let count = |e: RouteEvent| routes.iter().filter(|r| r.header.event == e.code()).count();
    let p = |v: &[f64]| Percentiles::of(v);
    if args.json {
        let out = json!({
            "rate_hz": args.rate, "patch_m": args.patch, "patch_cells": patch_cells,
            "duration_s": args.duration, "policy": args.policy, "method": args.method.name(),
            "increments_published": bump_seqs.len(),
            "cost_updates": costs.len(), "route_messages": routes.len(),
            "increment_to_cost": p(&inc_cost).to_json(),
            "cost_compute": p(&compute).to_json(),
            "cost_to_route": p(&cost_route).to_json(),
            "end_to_end": p(&end_to_end).to_json(),
            "route_check": p(&check).to_json(),
            "repair_plan": p(&repairs).to_json(),
            "events": {
                "retained": count(RouteEvent::Retained), "withdrawn": count(RouteEvent::Withdrawn),
                "repaired": count(RouteEvent::Repaired),
                "no_continuation": count(RouteEvent::NoContinuation),
            },
            "increments_not_reflected": not_reflected,
            "cost_resync_updates": resync_updates,
            "cost_updates_without_route": costs_without_route,
            "snapshots_served": snapshots_served,
            "stage_exits": crashed,
        });
        println!("{out}");
    } else {
        println!(
            "vctp stress: {} increments of {}×{} cells ({} m) at {} Hz for {} s, policy {}, method {}",
            bump_seqs.len(),
            patch_cells,
            patch_cells,
            args.patch,
            args.rate,
            args.duration,
            args.policy,
            args.method
        );
        println!("  increment → cost update     {}", p(&inc_cost).text());
        println!("    (costd compute)           {}", p(&compute).text());
        println!("  cost update → route status  {}", p(&cost_route).text());
        println!("    (retained-route check)    {}", p(&check).text());
        println!("  end to end                  {}", p(&end_to_end).text());
        println!("  repairs (planning time)     {}", p(&repairs).text());
        println!(
            "  route events                retained {}, withdrawn {}, repaired {}, no continuation {}",
            count(RouteEvent::Retained),
            count(RouteEvent::Withdrawn),
            count(RouteEvent::Repaired),
            count(RouteEvent::NoContinuation)
        );
        println!(
            "  dropped / resynced          {not_reflected} increments not reflected by their own cost update, {resync_updates} RESYNC cost updates, {costs_without_route} cost updates without route status, {snapshots_served} map snapshots served"
        );
        if !crashed.is_empty() {
            println!("  stage exits                 {}", crashed.join("; "));
        }
    }
    if !crashed.is_empty() {
        bail!("a stage exited during the stress run");
    }
    Ok(())
}
