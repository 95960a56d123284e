//! The final summary of a run: event counts, latencies, stage restarts, and the
//! planned → withdrawn → repaired sequence that `vctp demo` looks for.

use super::pipeline::RunReport;
use super::supervisor::StageEvent;
use super::timeline::{event_name, span_ms};
use ipc_types::transport::RouteSeen;
use ipc_types::RouteEvent;
use serde_json::{json, Value};

/// p50 / p90 / p99 / max of a sample, ms.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Percentiles {
    /// Number of values.
    pub n: usize,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum.
    pub max: f64,
}

impl Percentiles {
    /// Nearest-rank percentiles of `values` (`ipc_types::stats`; NaNs ignored).
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return Self::default();
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| ipc_types::stats::percentile_sorted(&v, q);
        Self {
            n: v.len(),
            p50: at(0.50),
            p90: at(0.90),
            p99: at(0.99),
            max: v[v.len() - 1],
        }
    }

    /// As JSON.
    pub fn to_json(self) -> Value {
        json!({"n": self.n, "p50_ms": self.p50, "p90_ms": self.p90, "p99_ms": self.p99, "max_ms": self.max})
    }

    /// As one line of text.
    pub fn text(self) -> String {
        if self.n == 0 {
            return "—".into();
        }
        format!(
            "p50 {:.2} ms  p90 {:.2} ms  p99 {:.2} ms  max {:.2} ms  (n = {})",
            self.p50, self.p90, self.p99, self.max, self.n
        )
    }
}

/// The planned → withdrawn → repaired steps of a run, if they happened in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepairSequence<'a> {
    /// The first `Planned`.
    pub planned: &'a RouteSeen,
    /// The first `Withdrawn` after it.
    pub withdrawn: &'a RouteSeen,
    /// The first `Repaired` after the withdrawal.
    pub repaired: &'a RouteSeen,
}

impl RepairSequence<'_> {
    /// Withdrawn published → repaired published, ms (docs/design.md §10 repair bar).
    pub fn repair_ms(&self) -> Option<f64> {
        span_ms(self.withdrawn.header.sent_ns, self.repaired.header.sent_ns)
    }
}

/// Finds planned → withdrawn → repaired in order.
pub fn repair_sequence(routes: &[RouteSeen]) -> Option<RepairSequence<'_>> {
    let is = |r: &RouteSeen, e: RouteEvent| r.header.event == e.code();
    let p = routes.iter().position(|r| is(r, RouteEvent::Planned))?;
    let w = p + routes[p..]
        .iter()
        .position(|r| is(r, RouteEvent::Withdrawn))?;
    let r = w + routes[w..]
        .iter()
        .position(|r| is(r, RouteEvent::Repaired))?;
    Some(RepairSequence {
        planned: &routes[p],
        withdrawn: &routes[w],
        repaired: &routes[r],
    })
}

/// Summary figures of a run.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Increments in the recording.
    pub increments: usize,
    /// Cost updates observed.
    pub cost_updates: usize,
    /// Route messages by event name.
    pub events: Vec<(&'static str, usize)>,
    /// Increment published → cost update published.
    pub increment_to_cost: Percentiles,
    /// Increment published → route status published (retained-route checks).
    pub increment_to_route: Percentiles,
    /// Withdrawn published → repaired published.
    pub repair: Percentiles,
    /// Stage crashes.
    pub crashes: usize,
    /// Restarts done.
    pub restarts: usize,
}

/// Computes the summary of a report.
pub fn summarize(r: &RunReport) -> Summary {
    let mut events = Vec::new();
    for e in RouteEvent::ALL {
        let n = r
            .routes
            .iter()
            .filter(|x| x.header.event == e.code())
            .count();
        events.push((event_name(e.code()), n));
    }
    let inc_cost: Vec<f64> = r
        .costs
        .iter()
        .filter_map(|c| span_ms(c.header.source_sent_ns, c.header.sent_ns))
        .collect();
    let inc_route: Vec<f64> = r
        .routes
        .iter()
        .filter(|x| x.header.event == RouteEvent::Retained.code())
        .filter_map(|x| span_ms(x.header.source_sent_ns, x.header.sent_ns))
        .collect();
    let mut repairs = Vec::new();
    let mut withdrawn_at: Option<u64> = None;
    for x in &r.routes {
        if x.header.event == RouteEvent::Withdrawn.code() {
            withdrawn_at = Some(x.header.sent_ns);
        } else if x.header.event == RouteEvent::Repaired.code()
            || x.header.event == RouteEvent::NoContinuation.code()
        {
            if let Some(w) = withdrawn_at.take() {
                if let Some(ms) = span_ms(w, x.header.sent_ns) {
                    repairs.push(ms);
                }
            }
        }
    }
    let crashes = r
        .stage_events
        .iter()
        .filter(|e| matches!(e, StageEvent::Crashed { .. }))
        .count();
    let restarts = r
        .stage_events
        .iter()
        .filter(|e| {
            matches!(
                e,
                StageEvent::Crashed {
                    restarted: true,
                    ..
                }
            )
        })
        .count();
    Summary {
        increments: r.increments,
        cost_updates: r.costs.len(),
        events,
        increment_to_cost: Percentiles::of(&inc_cost),
        increment_to_route: Percentiles::of(&inc_route),
        repair: Percentiles::of(&repairs),
        crashes,
        restarts,
    }
}

impl Summary {
    /// Prints the summary (text or one JSON object).
    pub fn print(&self, json_out: bool) {
        if json_out {
            let events: serde_json::Map<String, Value> = self
                .events
                .iter()
                .map(|(k, v)| ((*k).to_string(), json!(v)))
                .collect();
            println!(
                "{}",
                json!({
                    "type": "summary", "increments": self.increments,
                    "cost_updates": self.cost_updates, "route_events": events,
                    "increment_to_cost": self.increment_to_cost.to_json(),
                    "increment_to_route": self.increment_to_route.to_json(),
                    "repair": self.repair.to_json(),
                    "stage_crashes": self.crashes, "stage_restarts": self.restarts,
                })
            );
            return;
        }
        println!("summary");
        println!("  increments in recording   {}", self.increments);
        println!("  cost updates              {}", self.cost_updates);
        let ev: Vec<String> = self
            .events
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        println!("  route events              {}", ev.join(", "));
        println!(
            "  increment → cost update   {}",
            self.increment_to_cost.text()
        );
        println!(
            "  increment → route status  {}",
            self.increment_to_route.text()
        );
        println!("  withdrawn → repaired      {}", self.repair.text());
        println!(
            "  stage crashes / restarts  {} / {}",
            self.crashes, self.restarts
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let p = Percentiles::of(&v);
        assert_eq!(
            (p.n, p.p50, p.p90, p.p99, p.max),
            (100, 50.0, 90.0, 99.0, 100.0)
        );
        assert_eq!(Percentiles::of(&[]).n, 0);
        assert_eq!(Percentiles::of(&[f64::NAN, 2.0]).p50, 2.0);
    }
}
