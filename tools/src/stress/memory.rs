//! Memory of the daemons during a stress run (an I/O module: it reads
//! `/proc/<pid>/status`). A sampler thread reads `VmRSS`, `RssAnon`, `RssShmem`
//! and `RssFile` of each process at a fixed interval.
//!
//! `VmRSS = RssAnon + RssFile + RssShmem`. The iceoryx2 shared-memory segments
//! (`/dev/shm`) are mapped into each process and every page of them the process
//! has touched counts in its `RssShmem` (and so in `VmRSS`), although the pages
//! exist once and are shared with the other processes: a publisher's loaned samples,
//! a subscriber's received ones. The process's own heap and stacks are `RssAnon`,
//! which is the figure that shows growth; the executable's mapped pages are
//! `RssFile`.

use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// One reading of a process's memory, KiB (as `/proc/<pid>/status` gives it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub(super) struct MemoryKib {
    /// Resident set size.
    pub vm_rss_kib: u64,
    /// Resident anonymous memory (heap, stacks).
    pub rss_anon_kib: u64,
    /// Resident shared memory (iceoryx2 segments touched by this process).
    pub rss_shmem_kib: u64,
    /// Resident file-backed memory (the executable, libraries).
    pub rss_file_kib: u64,
}

/// Parses the `Rss*` lines of a `/proc/<pid>/status` text; `None` without `VmRSS`
/// (a kernel thread, a zombie).
pub(super) fn parse_status(text: &str) -> Option<MemoryKib> {
    let mut m = MemoryKib::default();
    let mut seen_rss = false;
    for line in text.lines() {
        let Some((key, rest)) = line.split_once(':') else {
            continue;
        };
        let value = rest
            .split_whitespace()
            .next()
            .and_then(|v| v.parse::<u64>().ok());
        let Some(v) = value else { continue };
        match key {
            "VmRSS" => {
                m.vm_rss_kib = v;
                seen_rss = true;
            }
            "RssAnon" => m.rss_anon_kib = v,
            "RssShmem" => m.rss_shmem_kib = v,
            "RssFile" => m.rss_file_kib = v,
            _ => {}
        }
    }
    seen_rss.then_some(m)
}

/// Reads the memory of process `pid` now (`None` if it is gone).
pub(super) fn read(pid: u32) -> Option<MemoryKib> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    parse_status(&text)
}

/// One sample: seconds since the sampler started, and the reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(super) struct Sample {
    /// Time since the sampler started, s.
    pub t_s: f64,
    /// The reading.
    pub mem: MemoryKib,
}

/// A process to watch.
#[derive(Debug, Clone)]
pub(super) struct Watched {
    /// Stage name.
    pub name: String,
    /// Process id.
    pub pid: u32,
}

/// The samples of one process.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub(super) struct Series {
    /// Stage name.
    pub name: String,
    /// Samples in time order.
    pub samples: Vec<Sample>,
}

/// At most this many samples are kept per process (the interval is chosen so that
/// a run fits; memory stays bounded whatever `--duration` is).
pub(super) const MAX_SAMPLES: usize = 4096;

/// A thread that samples the watched processes until stopped.
pub(super) struct Sampler {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Vec<Series>>>,
    started: Instant,
}

impl Sampler {
    /// Starts sampling `procs` every `interval`.
    pub(super) fn start(procs: Vec<Watched>, interval: Duration) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let started = Instant::now();
        let handle = std::thread::Builder::new()
            .name("stress-memory".into())
            .spawn(move || {
                let mut out: Vec<Series> = procs
                    .iter()
                    .map(|p| Series {
                        name: p.name.clone(),
                        samples: Vec::new(),
                    })
                    .collect();
                loop {
                    let t_s = started.elapsed().as_secs_f64();
                    for (p, s) in procs.iter().zip(out.iter_mut()) {
                        if let (Some(mem), true) = (read(p.pid), s.samples.len() < MAX_SAMPLES) {
                            s.samples.push(Sample { t_s, mem });
                        }
                    }
                    if flag.load(Ordering::Relaxed) {
                        return out;
                    }
                    // Sleep in short slices so that stopping is prompt.
                    let until = Instant::now() + interval;
                    while Instant::now() < until && !flag.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(20).min(interval));
                    }
                }
            })?;
        Ok(Self {
            stop,
            handle: Some(handle),
            started,
        })
    }

    /// Seconds since the sampler started (to mark phases of the run).
    pub(super) fn now_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Takes a last sample, stops the thread and returns the series.
    pub(super) fn finish(mut self) -> Vec<Series> {
        self.stop.store(true, Ordering::Relaxed);
        self.handle
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default()
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The sampling interval for a measured phase of `duration_s`: 100 ms for short
/// runs, longer so that a run of any length keeps within [`MAX_SAMPLES`].
pub(super) fn interval_for(duration_s: f64) -> Duration {
    let warm_up_s = 120.0;
    let s = ((duration_s + warm_up_s) / (MAX_SAMPLES as f64 * 0.8)).max(0.1);
    Duration::from_secs_f64(s.min(10.0))
}

/// Start (first sample at or after `from_s`), peak and end of one process's memory
/// over the measured phase, MiB.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub(super) struct MemoryReport {
    /// Stage name.
    pub name: String,
    /// Samples in the measured phase.
    pub samples: usize,
    /// `VmRSS` at start, peak, end, MiB.
    pub rss_mib: [f64; 3],
    /// `RssAnon` at start, peak, end, MiB (the process's own memory).
    pub anon_mib: [f64; 3],
    /// `RssShmem` at start, peak, end, MiB (shared-memory pages touched).
    pub shmem_mib: [f64; 3],
    /// `RssAnon` end − start, MiB: growth over the measured phase.
    pub anon_growth_mib: f64,
}

fn mib(kib: u64) -> f64 {
    kib as f64 / 1024.0
}

impl MemoryReport {
    /// The report of `series` over the samples at or after `from_s`.
    pub(super) fn of(series: &Series, from_s: f64) -> Self {
        let phase: Vec<&Sample> = series.samples.iter().filter(|s| s.t_s >= from_s).collect();
        let (Some(first), Some(last)) = (phase.first(), phase.last()) else {
            return Self {
                name: series.name.clone(),
                ..Self::default()
            };
        };
        let triple = |f: fn(&MemoryKib) -> u64| {
            let peak = phase.iter().map(|s| f(&s.mem)).max().unwrap_or(0);
            [mib(f(&first.mem)), mib(peak), mib(f(&last.mem))]
        };
        let anon = triple(|m| m.rss_anon_kib);
        Self {
            name: series.name.clone(),
            samples: phase.len(),
            rss_mib: triple(|m| m.vm_rss_kib),
            anon_mib: anon,
            shmem_mib: triple(|m| m.rss_shmem_kib),
            anon_growth_mib: anon[2] - anon[0],
        }
    }

    /// One line of text.
    pub(super) fn text(&self) -> String {
        if self.samples == 0 {
            return format!("{}: no samples", self.name);
        }
        let t = |v: [f64; 3]| format!("{:.1} / {:.1} / {:.1}", v[0], v[1], v[2]);
        format!(
            "{:<9} RSS {} MiB (anon {}, shmem {}; start / peak / end), anon growth {:+.1} MiB",
            self.name,
            t(self.rss_mib),
            t(self.anon_mib),
            t(self.shmem_mib),
            self.anon_growth_mib
        )
    }
}

/// Writes every sample of `series` as CSV (`stage,t_s,vm_rss_kib,rss_anon_kib,
/// rss_shmem_kib,rss_file_kib`) to `path`.
pub(super) fn write_csv(path: &std::path::Path, series: &[Series]) -> anyhow::Result<()> {
    use anyhow::Context;
    let mut out = String::from("stage,t_s,vm_rss_kib,rss_anon_kib,rss_shmem_kib,rss_file_kib\n");
    for s in series {
        for x in &s.samples {
            let m = x.mem;
            out.push_str(&format!(
                "{},{:.3},{},{},{},{}\n",
                s.name, x.t_s, m.vm_rss_kib, m.rss_anon_kib, m.rss_shmem_kib, m.rss_file_kib
            ));
        }
    }
    std::fs::write(path, out).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_status_lines() {
        let text = "Name:\tcostd\nVmPeak:\t  9000 kB\nVmRSS:\t   26624 kB\nRssAnon:\t   20000 kB\n\
                    RssFile:\t    4000 kB\nRssShmem:\t    2624 kB\nThreads:\t3\n";
        let m = parse_status(text).unwrap();
        assert_eq!(
            m,
            MemoryKib {
                vm_rss_kib: 26624,
                rss_anon_kib: 20000,
                rss_shmem_kib: 2624,
                rss_file_kib: 4000
            }
        );
        assert_eq!(parse_status("Name:\tkthread\n"), None);
    }

    #[test]
    fn reads_this_process() {
        let m = read(std::process::id()).unwrap();
        assert!(m.vm_rss_kib > 0 && m.vm_rss_kib >= m.rss_anon_kib);
    }

    #[test]
    fn report_uses_the_measured_phase() {
        let at = |t_s: f64, anon: u64| Sample {
            t_s,
            mem: MemoryKib {
                vm_rss_kib: anon + 1024,
                rss_anon_kib: anon,
                rss_shmem_kib: 1024,
                rss_file_kib: 0,
            },
        };
        let s = Series {
            name: "costd".into(),
            samples: vec![
                at(0.0, 100 * 1024),
                at(1.0, 2048),
                at(2.0, 4096),
                at(3.0, 3072),
            ],
        };
        let r = MemoryReport::of(&s, 1.0);
        assert_eq!(r.samples, 3);
        assert_eq!(r.anon_mib, [2.0, 4.0, 3.0]);
        assert_eq!(r.anon_growth_mib, 1.0);
        assert_eq!(r.shmem_mib, [1.0, 1.0, 1.0]);
    }
}
