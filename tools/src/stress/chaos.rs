//! `vctp stress --chaos [--kill-every S] [--seed N] [--source replayer]`: while the
//! increments stream, SIGKILL a random running stage (costd, plannerd, the
//! simulated vehicle with `--vehicle-sim`; with `--source replayer` also the
//! replayer and the viewer, `super::source`; each kind once before any twice) at
//! random intervals (uniform in 0.5–1.5 × `--kill-every`, seeded) and let the
//! supervisor restart it; count kills and recoveries and watch each stage's
//! anonymous memory (docs/reliability.md §4). The verdict (final field and fresh
//! route equal to the offline run, every increment answered, no file of the prefix
//! left, memory bounded) is made in `super::run`.

use anyhow::{bail, Result};
use launcher::supervisor::{kill9, StageEvent, Supervisor};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Memory bound per stage: the largest anonymous RSS seen may exceed the first
/// one by this factor plus [`MEMORY_SLACK_KIB`].
const MEMORY_FACTOR: u64 = 2;
const MEMORY_SLACK_KIB: u64 = 64 * 1024;

/// Time without kills after the last increment, for the last victim to restart
/// and resync before the pipeline counts as settled.
pub(super) const QUIET: Duration = Duration::from_secs(3);

/// What `--chaos` was asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ChaosParams {
    /// Mean time between kills, s.
    pub kill_every_s: f64,
    /// Seed of the victim and interval choice.
    pub seed: u64,
}

/// One stage's memory as seen at the kills and at the end, KiB.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub(super) struct StageMemory {
    /// RssAnon at the first reading (after the warm-up).
    pub first_anon_kib: u64,
    /// Largest RssAnon read.
    pub max_anon_kib: u64,
}

/// The chaos part of a stress run.
#[derive(Debug, Clone, Serialize)]
pub(super) struct Chaos {
    #[serde(skip)]
    params: ChaosParams,
    #[serde(skip)]
    rng: u64,
    #[serde(skip)]
    next_kill: Instant,
    /// Kills per stage.
    pub kills: BTreeMap<String, u64>,
    /// Restarts the supervisor reported after a kill.
    pub recoveries: u64,
    /// Stages the supervisor gave up on (the run cannot go on).
    pub gave_up: Vec<String>,
    /// Memory per stage name (over all its incarnations).
    pub memory: BTreeMap<String, StageMemory>,
}

/// splitmix64: a small seeded generator (no dependency for one random choice).
fn next_u64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Chaos {
    /// Starts the clock: the first kill is one interval from now.
    pub(super) fn new(params: ChaosParams) -> Self {
        let mut c = Self {
            params,
            rng: params.seed,
            next_kill: Instant::now(),
            kills: BTreeMap::new(),
            recoveries: 0,
            gave_up: Vec::new(),
            memory: BTreeMap::new(),
        };
        c.next_kill = Instant::now() + c.interval();
        c
    }

    fn interval(&mut self) -> Duration {
        let u = (next_u64(&mut self.rng) >> 11) as f64 / (1u64 << 53) as f64;
        Duration::from_secs_f64(self.params.kill_every_s * (0.5 + u))
    }

    /// Reads every running stage's memory.
    pub(super) fn sample_memory(&mut self, sup: &Supervisor) {
        for (name, pid) in sup.running() {
            let Some(m) = super::memory::read(pid) else {
                continue;
            };
            let e = self.memory.entry(name).or_insert(StageMemory {
                first_anon_kib: m.rss_anon_kib,
                max_anon_kib: 0,
            });
            e.max_anon_kib = e.max_anon_kib.max(m.rss_anon_kib);
        }
    }

    /// Reaps and restarts dead stages (counting recoveries); fails if the
    /// supervisor gave one up.
    pub(super) fn poll(&mut self, sup: &mut Supervisor) -> Result<()> {
        for e in sup.poll() {
            if let StageEvent::Crashed {
                name,
                restarted,
                gave_up,
                ..
            } = &e
            {
                if *restarted {
                    self.recoveries += 1;
                    tracing::info!("chaos: {e}");
                }
                if *gave_up {
                    self.gave_up.push(name.clone());
                    bail!("chaos: {e}");
                }
            }
        }
        Ok(())
    }

    /// Polls, and kills a random running stage when its time has come.
    pub(super) fn tick(&mut self, sup: &mut Supervisor) -> Result<()> {
        self.poll(sup)?;
        if Instant::now() < self.next_kill {
            return Ok(());
        }
        self.sample_memory(sup);
        let running = sup.running();
        // Every kind of stage is killed once before any is killed twice (so a
        // short run covers them all), then the victims are random.
        let fresh: Vec<&(String, u32)> = running
            .iter()
            .filter(|(n, _)| !self.kills.contains_key(n))
            .collect();
        let pool: Vec<&(String, u32)> = if fresh.is_empty() {
            running.iter().collect()
        } else {
            fresh
        };
        if !pool.is_empty() {
            let k = (next_u64(&mut self.rng) % pool.len() as u64) as usize;
            let (name, pid) = pool[k];
            tracing::info!("chaos: SIGKILL {name} (pid {pid})");
            kill9(*pid);
            *self.kills.entry(name.clone()).or_insert(0) += 1;
        }
        self.next_kill = Instant::now() + self.interval();
        Ok(())
    }

    /// Total kills.
    pub(super) fn total_kills(&self) -> u64 {
        self.kills.values().sum()
    }

    /// Stages whose memory grew beyond the bound.
    pub(super) fn unbounded(&self) -> Vec<String> {
        self.memory
            .iter()
            .filter(|(_, m)| m.max_anon_kib > m.first_anon_kib * MEMORY_FACTOR + MEMORY_SLACK_KIB)
            .map(|(n, _)| n.clone())
            .collect()
    }
}

/// Files of `prefix` left in `/dev/shm` and under `/tmp/iceoryx2` (nodes, services,
/// segments; not iceoryx2's per-prefix `…global_mgmt`).
pub(super) fn prefix_files(prefix: &str) -> Vec<String> {
    fn walk(dir: &std::path::Path, prefix: &str, depth: u32, out: &mut Vec<String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            // The per-prefix management segment is the last process's to remove
            // (`parent::cleanup_after_exit`), not a resource of a killed stage.
            if name.starts_with(prefix) && !name.ends_with(".global_mgmt") {
                out.push(p.display().to_string());
            }
            if depth > 0 && p.is_dir() {
                walk(&p, prefix, depth - 1, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(std::path::Path::new("/dev/shm"), prefix, 0, &mut out);
    walk(std::path::Path::new("/tmp/iceoryx2"), prefix, 3, &mut out);
    out
}

/// Adds the chaos figures to the report (`text`, `json["chaos"]`); returns what
/// failed (empty: nothing lost, nothing leaked).
pub(super) fn report(
    c: &Chaos,
    obs: &super::session::Observed,
    files_left: &[String],
    text: &mut Vec<String>,
    json: &mut serde_json::Value,
) -> Vec<String> {
    let resyncs = obs.counters.resyncs();
    let mut failures = Vec::new();
    if c.total_kills() == 0 {
        failures.push("no stage was killed (run longer or lower --kill-every)".to_string());
    }
    if !obs.settled {
        failures.push("the last increment was not answered".to_string());
    }
    if obs.source_final_equal == Some(false) {
        failures.push("the replayer's final map differs from the recording's".to_string());
    }
    match &obs.final_check {
        Some(f) if f.passed() => {}
        Some(_) => failures.push("the final field or route differs from the offline run".into()),
        None => failures.push("no final check".into()),
    }
    if !files_left.is_empty() {
        failures.push(format!(
            "{} file(s) of the prefix left: {files_left:?}",
            files_left.len()
        ));
    }
    let unbounded = c.unbounded();
    if !unbounded.is_empty() {
        failures.push(format!("memory grew beyond the bound: {unbounded:?}"));
    }
    let kills: Vec<String> = c.kills.iter().map(|(n, k)| format!("{n} {k}")).collect();
    text.push(format!(
        "chaos               {} kills ({}), {} recoveries, resyncs {} (last incarnations' counters), files left {}",
        c.total_kills(),
        kills.join(", "),
        c.recoveries,
        resyncs,
        files_left.len()
    ));
    for (n, m) in &c.memory {
        text.push(format!(
            "chaos memory        {n}: RssAnon first {:.1} MiB, max {:.1} MiB",
            m.first_anon_kib as f64 / 1024.0,
            m.max_anon_kib as f64 / 1024.0
        ));
    }
    text.push(format!(
        "chaos verdict       {}",
        if failures.is_empty() {
            "nothing lost, nothing leaked".to_string()
        } else {
            failures.join("; ")
        }
    ));
    json["chaos"] = serde_json::json!({
        "kills": c.kills,
        "total_kills": c.total_kills(),
        "recoveries": c.recoveries,
        "resyncs": resyncs,
        "files_left": files_left,
        "memory": c.memory,
        "failures": failures,
        "pass": failures.is_empty(),
    });
    failures
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_are_seeded_and_within_half_to_one_and_a_half_times_the_mean() {
        let p = ChaosParams {
            kill_every_s: 2.0,
            seed: 7,
        };
        let (mut a, mut b) = (Chaos::new(p), Chaos::new(p));
        for _ in 0..100 {
            let (x, y) = (a.interval(), b.interval());
            assert_eq!(x, y);
            assert!(
                x >= Duration::from_secs(1) && x <= Duration::from_secs(3),
                "{x:?}"
            );
        }
    }
}
