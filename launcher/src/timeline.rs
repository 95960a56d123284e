//! The live timeline and the final summary printed by `vctp run` / `vctp demo`.

use ipc_types::transport::{CostSeen, RouteSeen};
use ipc_types::{RouteEvent, RouteOutcome};
use serde_json::json;

/// Milliseconds between two CLOCK_MONOTONIC stamps (`None` if either is 0 or
/// they are out of order).
pub fn span_ms(from_ns: u64, to_ns: u64) -> Option<f64> {
    (from_ns > 0 && to_ns >= from_ns).then(|| (to_ns - from_ns) as f64 / 1e6)
}

fn fmt_ms(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.2} ms"))
}

/// Lower-case event name.
pub fn event_name(code: u32) -> &'static str {
    RouteEvent::from_code(code).map_or("unknown", RouteEvent::name)
}

/// Lower-case outcome name.
pub fn outcome_name(code: u32) -> &'static str {
    RouteOutcome::from_code(code).map_or("unknown", RouteOutcome::name)
}

/// Prints events as they arrive, either as text or as JSON lines.
#[derive(Debug)]
pub struct Timeline {
    t0_ns: std::cell::Cell<u64>,
    json: bool,
}

impl Timeline {
    /// A timeline whose times are relative to `t0_ns` (CLOCK_MONOTONIC).
    pub fn new(t0_ns: u64, json: bool) -> Self {
        Self {
            t0_ns: std::cell::Cell::new(t0_ns),
            json,
        }
    }

    /// Moves the time origin (e.g. after building the stage binaries).
    pub fn set_origin(&self, t0_ns: u64) {
        self.t0_ns.set(t0_ns);
    }

    fn t(&self, ns: u64) -> f64 {
        ns.saturating_sub(self.t0_ns.get()) as f64 / 1e6
    }

    /// One line: a JSON object (`fields` and `t_ms`) or, as text, the time, `label`
    /// and `text`.
    fn line(
        &self,
        t_ns: u64,
        label: &str,
        fields: impl FnOnce() -> serde_json::Value,
        text: impl FnOnce() -> String,
    ) {
        if self.json {
            let mut v = fields();
            v["t_ms"] = self.t(t_ns).into();
            println!("{v}");
        } else {
            println!("{:>9.1} ms  {label:<8} {}", self.t(t_ns), text());
        }
    }

    /// A line about the pipeline itself (stage started, crashed, ...).
    pub fn note(&self, now_ns: u64, kind: &str, text: &str) {
        self.line(
            now_ns,
            kind,
            || json!({"type": "note", "kind": kind, "text": text}),
            || text.to_string(),
        );
    }

    /// A cost update ("increment applied, pairs recomputed").
    pub fn cost(&self, c: &CostSeen) {
        let h = &c.header;
        let lat = span_ms(h.source_sent_ns, h.sent_ns);
        self.line(
            h.sent_ns,
            "cost",
            || {
                json!({
                    "type": "cost", "cost_seq": h.seq,
                    "map_seq": h.map_seq, "flags": h.flags,
                    "rect": [h.rect_i0, h.rect_j0, h.rect_w, h.rect_h],
                    "recomputed_pairs": h.recomputed_pairs,
                    "compute_ms": h.compute_ns as f64 / 1e6,
                    "increment_to_cost_ms": lat,
                })
            },
            || {
                format!(
                    "#{:<4} increment {:<4} rect {}×{} at ({},{})  {} pairs recomputed  compute {:.2} ms  increment→cost {}",
                    h.seq,
                    h.map_seq,
                    h.rect_w,
                    h.rect_h,
                    h.rect_i0,
                    h.rect_j0,
                    h.recomputed_pairs,
                    h.compute_ns as f64 / 1e6,
                    fmt_ms(lat)
                )
            },
        );
    }

    /// A route event (and, as text, a second line with its failure in words).
    pub fn route(&self, r: &RouteSeen) {
        let h = &r.header;
        let lat = span_ms(h.source_sent_ns, h.sent_ns);
        let why = plannerd::flags_in_words(h.flags);
        self.line(
            h.sent_ns,
            "route",
            || {
                json!({
                    "type": "route", "route_seq": h.seq,
                    "event": event_name(h.event), "outcome": outcome_name(h.outcome),
                    "goal_id": h.goal_id, "map_seq": h.map_seq, "cost_seq": h.cost_seq,
                    "length_m": h.length_m, "samples": r.samples.len(),
                    "gear_changes": h.gear_changes, "j": h.j,
                    "plan_ms": h.plan_ns as f64 / 1e6,
                    "increment_to_route_ms": lat,
                    "why": why,
                })
            },
            || {
                let route = if r.samples.is_empty() {
                    String::new()
                } else {
                    format!(
                        "  L {:.1} m  {} samples  {} gear changes",
                        h.length_m,
                        r.samples.len(),
                        h.gear_changes
                    )
                };
                let why = why
                    .as_deref()
                    .map(|w| format!("\n{:>9}     why      {w}", ""))
                    .unwrap_or_default();
                format!(
                    "#{:<4} {:<15} {:<12} cost #{}{route}  plan {:.2} ms  increment→route {}{why}",
                    h.seq,
                    event_name(h.event).to_uppercase(),
                    outcome_name(h.outcome),
                    h.cost_seq,
                    h.plan_ns as f64 / 1e6,
                    fmt_ms(lat)
                )
            },
        );
    }
}
