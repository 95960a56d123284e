//! The figures of one stress step, computed from what it observed: latency per
//! stage (from the `sent_ns` stamps), dropped and resynced counts, memory, the
//! verdict against the end-to-end bar; as text or JSON.

use super::memory::MemoryReport;
use super::session::{Base, Observed, Step};
use ipc_types::{cost_flags, RouteEvent};
use launcher::summary::Percentiles;
use launcher::timeline::{event_name, span_ms};
use serde_json::{json, Value};
use std::collections::{HashMap, HashSet};

/// docs/design.md §10, end to end (increment published → route status published):
/// p99 bar, ms.
pub(super) const P99_BAR_MS: f64 = 10.0;

/// The publisher kept the rate if it published at least this fraction of it.
pub(super) const SUSTAINED_FRACTION: f64 = 0.95;

/// The verdict of one step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub(super) struct Verdict {
    /// Nothing dropped: every increment applied by costd in order and every cost
    /// update applied by plannerd (no buffer overflow, no resync).
    pub nothing_dropped: bool,
    /// End-to-end p99 within the bar.
    pub p99_within_bar: bool,
    /// The stress publisher kept the rate and the pipeline answered the last
    /// increment within the settle time.
    pub sustained: bool,
    /// All three.
    pub pass: bool,
}

/// The figures of one step.
#[derive(Debug, Clone)]
pub(super) struct StepReport {
    /// The step's JSON object (every figure).
    pub json: Value,
    /// End to end.
    pub end_to_end: Percentiles,
    /// The verdict.
    pub verdict: Verdict,
    /// Lines of text.
    pub text: Vec<String>,
}

fn count_events(obs: &Observed, e: RouteEvent) -> usize {
    obs.routes.iter().filter(|r| r.event == e.code()).count()
}

/// Computes the figures of `obs`.
pub(super) fn report(base: &Base, step: &Step, obs: &Observed, p99_bar_ms: f64) -> StepReport {
    let costs = &obs.costs;
    let routes = &obs.routes;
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
    // Route statuses answering an increment (repairs are timed separately).
    let status: Vec<_> = routes
        .iter()
        .filter(|r| r.event != RouteEvent::Repaired.code() && r.source_sent_ns > 0)
        .collect();
    let cost_route: Vec<f64> = status
        .iter()
        .filter_map(|r| {
            cost_sent
                .get(&r.cost_seq)
                .and_then(|&c| span_ms(c, r.sent_ns))
        })
        .collect();
    let end_to_end: Vec<f64> = status
        .iter()
        .filter_map(|r| span_ms(r.source_sent_ns, r.sent_ns))
        .collect();
    let check: Vec<f64> = routes
        .iter()
        .filter(|r| r.event == RouteEvent::Retained.code())
        .map(|r| r.plan_ns as f64 / 1e6)
        .collect();
    let repairs: Vec<f64> = routes
        .iter()
        .filter(|r| r.event == RouteEvent::Repaired.code())
        .map(|r| r.plan_ns as f64 / 1e6)
        .collect();
    let reflected: HashSet<u64> = costs.iter().map(|c| c.header.map_seq).collect();
    let not_reflected = obs
        .bump_seqs
        .iter()
        .filter(|s| !reflected.contains(s))
        .count();
    let resync_updates = costs
        .iter()
        .filter(|c| c.header.flags & cost_flags::RESYNC != 0)
        .count();
    let routed: HashSet<u64> = routes.iter().map(|r| r.cost_seq).collect();
    let costs_without_route = costs
        .iter()
        .filter(|c| !routed.contains(&c.header.seq))
        .count();
    let n = obs.bump_seqs.len();
    let achieved_hz = if n > 1 && obs.publish_span_s > 0.0 {
        (n - 1) as f64 / obs.publish_span_s
    } else {
        step.rate_hz
    };
    // The base map is one more increment published.
    let published = n as u64 + 1;
    let k = &obs.counters;
    let dropped = k.dropped(published);
    let resyncs = k.resyncs();
    let e2e = Percentiles::of(&end_to_end);
    let counters_read = k.present == (true, true);
    let verdict = {
        let nothing_dropped = counters_read && dropped == 0 && resyncs == 0;
        let p99_within_bar = e2e.n > 0 && e2e.p99 <= p99_bar_ms;
        let sustained = obs.settled && achieved_hz >= SUSTAINED_FRACTION * step.rate_hz;
        Verdict {
            nothing_dropped,
            p99_within_bar,
            sustained,
            pass: nothing_dropped && p99_within_bar && sustained,
        }
    };
    let memory: Vec<MemoryReport> = obs
        .memory
        .iter()
        .map(|s| MemoryReport::of(s, obs.measured_from_s))
        .collect();
    let p = |v: &[f64]| Percentiles::of(v);
    let counts: Vec<(&'static str, usize)> = RouteEvent::ALL
        .iter()
        .map(|&e| (event_name(e.code()), count_events(obs, e)))
        .collect();
    let events: serde_json::Map<String, Value> = counts
        .iter()
        .map(|(k, n)| ((*k).to_string(), json!(n)))
        .collect();
    let json = json!({
        "map": base.label, "map_cells": base.cells(),
        "rate_hz": step.rate_hz, "achieved_rate_hz": achieved_hz,
        "patch_m": step.patch_m, "patch_cells": obs.patch_cells,
        "duration_s": step.duration_s, "policy": step.policy, "method": step.method.name(),
        "slow_consumer": step.slow,
        "increments_published": n,
        "cost_updates": costs.len(), "route_messages": routes.len(),
        "increment_to_cost": p(&inc_cost).to_json(),
        "cost_compute": p(&compute).to_json(),
        "cost_to_route": p(&cost_route).to_json(),
        "end_to_end": e2e.to_json(),
        "route_check": p(&check).to_json(),
        "repair_plan": p(&repairs).to_json(),
        "events": events,
        "increments_not_reflected": not_reflected,
        "cost_resync_updates": resync_updates,
        "cost_updates_without_route": costs_without_route,
        "snapshots_served": obs.map_snapshots_served,
        "daemon_counters": k,
        "dropped": dropped,
        "resyncs": resyncs,
        "settled": obs.settled,
        "memory": memory,
        "memory_measured_from_s": obs.measured_from_s,
        "final_check": obs.final_check,
        "verdict": verdict,
        "p99_bar_ms": p99_bar_ms,
        "stage_exits": obs.stage_exits,
    });
    let mut text = vec![
        format!(
            "vctp stress on {} ({} cells): {} increments of {}×{} cells ({} m) at {} Hz (achieved {:.1} Hz) for {} s, policy {}, method {}{}",
            base.label,
            base.cells(),
            n,
            obs.patch_cells,
            obs.patch_cells,
            step.patch_m,
            step.rate_hz,
            achieved_hz,
            step.duration_s,
            step.policy,
            step.method,
            step.slow
                .map(|s| format!(", slow {} ({} ms per update)", s.stage.name(), s.ms))
                .unwrap_or_default()
        ),
        format!("  increment → cost update     {}", p(&inc_cost).text()),
        format!("    (costd compute)           {}", p(&compute).text()),
        format!("  cost update → route status  {}", p(&cost_route).text()),
        format!("    (retained-route check)    {}", p(&check).text()),
        format!("  end to end                  {}", e2e.text()),
        format!("  repairs (planning time)     {}", p(&repairs).text()),
        format!(
            "  route events                {}",
            counts
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        format!(
            "  dropped / resynced          {dropped} dropped from the daemons' buffers ({} increments costd did not apply in order, {} gaps seen by costd; {} cost updates plannerd did not apply), {resyncs} resyncs (costd from the map snapshot {}, plannerd field {} / map {})",
            published.saturating_sub(k.costd_increments),
            k.costd_gaps,
            k.costd_updates.saturating_sub(k.plannerd_cost_updates),
            k.costd_resyncs,
            k.plannerd_cost_resyncs,
            k.plannerd_map_resyncs
        ),
        format!(
            "  as observed                 {not_reflected} increments without their own cost update, {resync_updates} RESYNC cost updates, {costs_without_route} cost updates without route status, {} map snapshots served",
            obs.map_snapshots_served
        ),
    ];
    if !counters_read {
        text.push("  (a daemon printed no exit counters: dropped counts unknown)".into());
    }
    for m in &memory {
        text.push(format!("  memory  {}", m.text()));
    }
    if let Some(f) = &obs.final_check {
        text.push(format!("  final state vs offline      {}", f.text()));
    }
    text.push(format!(
        "  verdict                     {} (nothing dropped {}, end-to-end p99 ≤ {p99_bar_ms} ms {}, rate sustained {})",
        if verdict.pass { "within the bar" } else { "NOT within the bar" },
        verdict.nothing_dropped,
        verdict.p99_within_bar,
        verdict.sustained
    ));
    if !obs.stage_exits.is_empty() {
        text.push(format!(
            "  stage exits                 {}",
            obs.stage_exits.join("; ")
        ));
    }
    StepReport {
        json,
        end_to_end: e2e,
        verdict,
        text,
    }
}
