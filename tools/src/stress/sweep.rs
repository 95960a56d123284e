//! `vctp stress --sweep`: steps the rate and the patch size on each map and finds
//! the saturation point — the highest rate the pipeline sustains with nothing
//! dropped and the end-to-end p99 within the bar (docs/design.md §10).
//!
//! Each step is a short, complete stress run with fresh daemons (`--step-duration`
//! s of bumps, default 2 s, but at least `--step-min-increments`, default 100, so
//! a 10 Hz step lasts 10 s and its p99 is not just its maximum; start-up, warm-up
//! and settling add a second or more), so steps do not inherit each other's
//! backlog and a sweep of a few dozen steps takes minutes. Rates are stepped
//! upwards per (map, patch). The saturation point is the highest rate below the
//! first failing one (sustained means every lower rate passed too); the drop-free
//! rate is the highest below the first that dropped or could not be sustained
//! (the throughput limit, the latency bar aside). A row stops at that first
//! overload unless `--sweep-full` is given.

use super::result::{self, Verdict};
use super::session::{run_step, Base, Step};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use launcher::summary::Percentiles;
use serde::Serialize;
use serde_json::{json, Value};

/// Default rates, increments per second.
pub(super) const DEFAULT_RATES: &str = "10,20,50,100,200,500,1000";
/// Default patch edges, m.
pub(super) const DEFAULT_PATCHES: &str = "1,2,5,10";

/// What a sweep runs.
#[derive(Debug, Clone)]
pub(super) struct SweepPlan {
    /// Rates, ascending, Hz.
    pub rates_hz: Vec<f64>,
    /// Patch edges, m.
    pub patches_m: Vec<f64>,
    /// Measured time per step, s.
    pub step_duration_s: f64,
    /// Keep stepping after the first rate that drops or is not sustained.
    pub full: bool,
    /// Fewest increments per step (a slow step lasts longer, so that its p99 rests
    /// on at least this many samples).
    pub min_increments: u64,
    /// End-to-end p99 bar, ms.
    pub p99_bar_ms: f64,
}

/// One measured step of a sweep.
#[derive(Debug, Clone, Serialize)]
pub(super) struct SweepRow {
    /// Map label.
    pub map: String,
    /// Map cells.
    pub map_cells: usize,
    /// Patch edge, m.
    pub patch_m: f64,
    /// Target rate, Hz.
    pub rate_hz: f64,
    /// End to end, ms.
    pub end_to_end: PercentilesRow,
    /// Dropped from the daemons' buffers.
    pub dropped: u64,
    /// Resyncs.
    pub resyncs: u64,
    /// The verdict.
    pub verdict: Verdict,
    /// The step's whole report.
    #[serde(skip)]
    pub detail: Value,
}

/// p50 / p90 / p99 / max, ms (serialisable).
#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct PercentilesRow {
    /// Samples.
    pub n: usize,
    /// Median, ms.
    pub p50_ms: f64,
    /// 90th percentile, ms.
    pub p90_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Maximum, ms.
    pub max_ms: f64,
}

impl From<Percentiles> for PercentilesRow {
    fn from(p: Percentiles) -> Self {
        Self {
            n: p.n,
            p50_ms: p.p50,
            p90_ms: p.p90,
            p99_ms: p.p99,
            max_ms: p.max,
        }
    }
}

/// The saturation point of one (map, patch).
#[derive(Debug, Clone, Serialize)]
pub(super) struct Saturation {
    /// Map label.
    pub map: String,
    /// Map cells.
    pub map_cells: usize,
    /// Patch edge, m.
    pub patch_m: f64,
    /// Highest rate with every rate up to it passing (`None`: the lowest failed).
    pub saturation_hz: Option<f64>,
    /// The first failing rate (`None`: every rate stepped passed — saturation is
    /// at or above the highest).
    pub first_failure_hz: Option<f64>,
    /// Why the first failing rate failed.
    pub failure: Option<String>,
    /// Highest rate with every rate up to it free of drops and sustained, the
    /// latency bar aside (the throughput limit).
    pub drop_free_hz: Option<f64>,
    /// The first rate that dropped or was not sustained (`None`: none did).
    pub first_overload_hz: Option<f64>,
}

fn failure_reason(v: &Verdict) -> String {
    let mut why = Vec::new();
    if !v.nothing_dropped {
        why.push("dropped/resynced");
    }
    if !v.p99_within_bar {
        why.push("p99 over the bar");
    }
    if !v.sustained {
        why.push("rate not sustained");
    }
    why.join(", ")
}

/// Runs the sweep over `maps`; `template` gives policy, method, amplitude.
pub(super) fn run_sweep(
    maps: &[Base],
    plan: &SweepPlan,
    template: &Step,
    prefix: &dyn Fn(usize) -> String,
    cleanup: &dyn Fn(&str),
) -> Result<(Vec<SweepRow>, Vec<Saturation>)> {
    let total = maps.len() * plan.patches_m.len() * plan.rates_hz.len();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps, {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let quiet = ProgressBar::hidden();
    let mut rows = Vec::new();
    let mut sats = Vec::new();
    let mut index = 0;
    for base in maps {
        for &patch_m in &plan.patches_m {
            let mut saturation = None;
            let mut failure: Option<(f64, String)> = None;
            let mut drop_free = None;
            // The first rate that dropped or could not be sustained.
            let mut overloaded: Option<f64> = None;
            for &rate_hz in &plan.rates_hz {
                if overloaded.is_some() && !plan.full {
                    bar.inc(1);
                    continue;
                }
                bar.set_message(format!("{} patch {patch_m} m at {rate_hz} Hz", base.label));
                let step = Step {
                    rate_hz,
                    patch_m,
                    duration_s: plan
                        .step_duration_s
                        .max(plan.min_increments as f64 / rate_hz),
                    ..template.clone()
                };
                let p = prefix(index);
                index += 1;
                let obs = run_step(base, &step, &p, &quiet);
                cleanup(&p);
                let obs = obs?;
                let r = result::report(base, &step, &obs, plan.p99_bar_ms);
                if r.verdict.pass && failure.is_none() {
                    saturation = Some(rate_hz);
                } else if !r.verdict.pass && failure.is_none() {
                    failure = Some((rate_hz, failure_reason(&r.verdict)));
                }
                let keeps_up = r.verdict.nothing_dropped && r.verdict.sustained;
                if keeps_up && overloaded.is_none() {
                    drop_free = Some(rate_hz);
                } else if !keeps_up && overloaded.is_none() {
                    overloaded = Some(rate_hz);
                }
                rows.push(SweepRow {
                    map: base.label.clone(),
                    map_cells: base.cells(),
                    patch_m,
                    rate_hz,
                    end_to_end: r.end_to_end.into(),
                    dropped: r.json["dropped"].as_u64().unwrap_or(0),
                    resyncs: r.json["resyncs"].as_u64().unwrap_or(0),
                    verdict: r.verdict,
                    detail: r.json,
                });
                bar.inc(1);
            }
            sats.push(Saturation {
                map: base.label.clone(),
                map_cells: base.cells(),
                patch_m,
                saturation_hz: saturation,
                first_failure_hz: failure.as_ref().map(|f| f.0),
                failure: failure.map(|f| f.1),
                drop_free_hz: drop_free,
                first_overload_hz: overloaded,
            });
        }
    }
    bar.finish_and_clear();
    Ok((rows, sats))
}

/// The sweep as one JSON object.
pub(super) fn to_json(plan: &SweepPlan, rows: &[SweepRow], sats: &[Saturation]) -> Value {
    let steps: Vec<Value> = rows
        .iter()
        .map(|r| {
            let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
            v["detail"] = r.detail.clone();
            v
        })
        .collect();
    json!({
        "type": "sweep",
        "rates_hz": plan.rates_hz, "patches_m": plan.patches_m,
        "step_duration_s": plan.step_duration_s, "step_min_increments": plan.min_increments,
        "p99_bar_ms": plan.p99_bar_ms,
        "saturation": sats,
        "steps": steps,
    })
}

/// The sweep as text: one line per step, then the saturation table.
pub(super) fn text(plan: &SweepPlan, rows: &[SweepRow], sats: &[Saturation]) -> Vec<String> {
    let mut out = vec![format!(
        "vctp stress --sweep: {} s per step, bar: end-to-end p99 ≤ {} ms, nothing dropped, rate sustained",
        plan.step_duration_s, plan.p99_bar_ms
    )];
    out.push(format!(
        "{:<22} {:>8} {:>7} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8}  verdict",
        "map", "cells", "patch", "rate", "p50 ms", "p99 ms", "max ms", "dropped", "resyncs"
    ));
    for r in rows {
        out.push(format!(
            "{:<22} {:>8} {:>5} m {:>5} Hz {:>9.2} {:>9.2} {:>9.2} {:>8} {:>8}  {}",
            r.map,
            r.map_cells,
            r.patch_m,
            r.rate_hz,
            r.end_to_end.p50_ms,
            r.end_to_end.p99_ms,
            r.end_to_end.max_ms,
            r.dropped,
            r.resyncs,
            if r.verdict.pass {
                "ok".to_string()
            } else {
                failure_reason(&r.verdict)
            }
        ));
    }
    out.push(String::new());
    out.push("saturation point (highest rate with every rate up to it within the bar)".into());
    out.push(format!(
        "{:<22} {:>8} {:>7} {:>12} {:>12}  first failure",
        "map", "cells", "patch", "saturation", "drop-free"
    ));
    for s in sats {
        let sat = match (s.saturation_hz, s.first_failure_hz) {
            (Some(hz), None) => format!("≥ {hz} Hz"),
            (Some(hz), Some(_)) => format!("{hz} Hz"),
            (None, _) => "< lowest".to_string(),
        };
        let fail = match (&s.first_failure_hz, &s.failure) {
            (Some(hz), Some(why)) => format!("{hz} Hz ({why})"),
            _ => "none".to_string(),
        };
        let free = match (s.drop_free_hz, s.first_overload_hz) {
            (Some(hz), None) => format!("≥ {hz} Hz"),
            (Some(hz), Some(_)) => format!("{hz} Hz"),
            (None, _) => "< lowest".to_string(),
        };
        out.push(format!(
            "{:<22} {:>8} {:>5} m {:>12} {:>12}  {fail}",
            s.map, s.map_cells, s.patch_m, sat, free
        ));
    }
    out
}

/// Parses a comma-separated list of numbers in `[min, max]` (ascending order kept
/// as given, duplicates refused).
pub(super) fn parse_list(s: &str, min: f64, max: f64, unit: &str, what: &str) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    for part in s.split(',') {
        let x = ipc_types::bounds::parse_f64_in(part, min, max, unit)
            .map_err(|e| anyhow::anyhow!("{what} `{part}`: {e}"))?;
        v.push(x);
    }
    if v.is_empty() || v.len() > 64 {
        anyhow::bail!("{what} `{s}`: give 1 to 64 comma-separated values");
    }
    if v.windows(2).any(|w| w[1] <= w[0]) {
        anyhow::bail!("{what} `{s}`: values must be strictly ascending");
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_are_bounded_and_ascending() {
        assert_eq!(
            parse_list("10, 20,50", 0.1, 1000.0, "Hz", "--sweep-rates").unwrap(),
            vec![10.0, 20.0, 50.0]
        );
        for bad in ["", "10,5", "10,10", "0", "1e9", "x", "nan"] {
            assert!(
                parse_list(bad, 0.1, 1000.0, "Hz", "--sweep-rates").is_err(),
                "{bad}"
            );
        }
    }
}
