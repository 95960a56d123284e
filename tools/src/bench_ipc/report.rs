//! The figures of `vctp bench ipc`: p50/p99/max one-way latency per size and
//! transport, the copying transport's ratio to iceoryx2, a table and one JSON object
//! `{"sizes": [{"bytes", "iceoryx2": {…}, "iceoryx2_in_loan": {…}, "uds": {…},
//! "ratio_p50", "ratio_p99", "ratio_in_loan_p50"}, …]}` (`iceoryx2_in_loan`: the same
//! messages timed from the publisher's `sent_ns`, once the payload is in the loan).

use super::{Args, Received};
use crate::bench::Machine;
use anyhow::{bail, Result};
use serde::Serialize;

/// The 1-minute load average (`/proc/loadavg`), NaN when unreadable.
pub(super) fn load_1min() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Latency figures of one size over one transport.
#[derive(Debug, Serialize)]
pub(super) struct Figures {
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    /// Measured messages.
    pub n: usize,
    /// Messages received (warm-up included) and how many had the right checksum.
    pub received: usize,
    pub intact: usize,
}

impl Figures {
    fn of(r: &Received) -> Self {
        Self::of_latencies(r, &r.latency_ns)
    }

    /// The figures of `latency_ns` (ns), counts from `r`.
    fn of_latencies(r: &Received, latency_ns: &[u64]) -> Self {
        let mut us: Vec<f64> = latency_ns.iter().map(|&ns| ns as f64 / 1e3).collect();
        us.sort_by(f64::total_cmp);
        let q = |p| ipc_types::stats::percentile_sorted(&us, p);
        Self {
            p50_us: q(0.5),
            p99_us: q(0.99),
            max_us: q(1.0),
            n: us.len(),
            received: r.received,
            intact: r.intact,
        }
    }
}

/// One size of the report.
#[derive(Debug, Serialize)]
pub(super) struct SizeRow {
    pub bytes: usize,
    pub iceoryx2: Figures,
    /// iceoryx2 from the payload being in the loan (without the sender's copy).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iceoryx2_in_loan: Option<Figures>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uds: Option<Figures>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ratio_p50: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ratio_p99: Option<f64>,
    /// uds p50 ÷ iceoryx2 in-loan p50.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ratio_in_loan_p50: Option<f64>,
}

/// The report of one run.
#[derive(Debug, Serialize)]
pub(super) struct Report {
    bench: &'static str,
    machine: Machine,
    /// How latency is measured.
    clock: &'static str,
    load_1min_before: f64,
    load_1min_after: f64,
    messages: usize,
    warmup: usize,
    period_us: usize,
    prefault: bool,
    /// Expected messages per size and transport (warm-up included).
    expected_per_size: usize,
    pub sizes: Vec<SizeRow>,
}

impl Report {
    /// Joins the receivers' tallies (`uds` when compared) in the order of `args.sizes`.
    pub(super) fn new(
        args: &Args,
        ice: &[Received],
        uds: Option<&[Received]>,
        load_before: f64,
    ) -> Result<Self> {
        let mut sizes = Vec::new();
        for &bytes in &args.sizes {
            let find = |v: &[Received]| v.iter().find(|r| r.bytes == bytes).map(Figures::of);
            let Some(rx) = ice.iter().find(|r| r.bytes == bytes) else {
                bail!("the iceoryx2 receiver reported no {bytes}-byte messages");
            };
            let i = Figures::of(rx);
            let in_loan =
                (!rx.in_loan_ns.is_empty()).then(|| Figures::of_latencies(rx, &rx.in_loan_ns));
            let u = uds.and_then(find);
            let ratio = |f: fn(&Figures) -> f64| u.as_ref().map(|u| f(u) / f(&i));
            sizes.push(SizeRow {
                bytes,
                ratio_p50: ratio(|f| f.p50_us),
                ratio_p99: ratio(|f| f.p99_us),
                ratio_in_loan_p50: u
                    .as_ref()
                    .zip(in_loan.as_ref())
                    .map(|(u, l)| u.p50_us / l.p50_us),
                iceoryx2: i,
                iceoryx2_in_loan: in_loan,
                uds: u,
            });
        }
        Ok(Self {
            bench: "ipc",
            machine: Machine::detect(),
            clock: "one-way: sender CLOCK_MONOTONIC before the copy (iceoryx2_in_loan: once the payload is in the loan) -> receiver CLOCK_MONOTONIC with the whole message",
            load_1min_before: load_before,
            load_1min_after: load_1min(),
            messages: args.messages,
            warmup: args.warmup,
            period_us: args.period_us,
            prefault: !args.no_prefault,
            expected_per_size: args.messages + args.warmup,
            sizes,
        })
    }

    /// Prints the table (unless `json_only`) and the JSON object.
    pub(super) fn print(&self, json_only: bool) -> Result<()> {
        if !json_only {
            println!(
                "ipc benchmark: {} measured + {} warm-up messages per size, every {} µs, prefault {}; load {:.2} → {:.2} ({} × {})",
                self.messages, self.warmup, self.period_us, self.prefault,
                self.load_1min_before, self.load_1min_after, self.machine.nproc, self.machine.cpu
            );
            println!(
                "{:>9}  {:<9} {:>9} {:>9} {:>9}  {:>7} {:>7}",
                "bytes", "transport", "p50 µs", "p99 µs", "max µs", "×p50", "×p99"
            );
            for s in &self.sizes {
                let line = |name: &str, f: &Figures, r: (Option<f64>, Option<f64>)| {
                    let x = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.2}"));
                    println!(
                        "{:>9}  {:<9} {:>9.1} {:>9.1} {:>9.1}  {:>7} {:>7}",
                        s.bytes,
                        name,
                        f.p50_us,
                        f.p99_us,
                        f.max_us,
                        x(r.0),
                        x(r.1)
                    );
                };
                line("iceoryx2", &s.iceoryx2, (None, None));
                if let Some(l) = &s.iceoryx2_in_loan {
                    line("in loan", l, (s.ratio_in_loan_p50, None));
                }
                if let Some(u) = &s.uds {
                    line("uds", u, (s.ratio_p50, s.ratio_p99));
                }
            }
        }
        println!("{}", serde_json::to_string(self)?);
        Ok(())
    }

    /// Fails unless every transport delivered every message of every size intact.
    pub(super) fn check_intact(&self) -> Result<()> {
        for s in &self.sizes {
            for (name, f) in [("iceoryx2", Some(&s.iceoryx2)), ("uds", s.uds.as_ref())] {
                if let Some(f) = f {
                    if f.received != self.expected_per_size || f.intact != f.received {
                        bail!(
                            "{name}, {} bytes: {} of {} messages received, {} intact",
                            s.bytes,
                            f.received,
                            self.expected_per_size,
                            f.intact
                        );
                    }
                }
            }
        }
        Ok(())
    }
}
