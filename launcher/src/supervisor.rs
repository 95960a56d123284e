//! Supervises the stage processes: start, detect exits, restart crashed stages,
//! terminate on shutdown, and always reap (an unreaped killed child still looks
//! alive to iceoryx2's liveness checks).
//!
//! A stage that exits with an error code within [`STARTUP_WINDOW`] of being
//! started (it refused its arguments or inputs) is not restarted: restarting
//! would only repeat the refusal. Such a stage, or one that has used up its
//! restarts, is reported with `gave_up` and the last line it logged, and the
//! launcher ends the run. Stages are started with
//! [`ipc_types::transport::parent::EXIT_WITH_PARENT_ENV`] and a stdin pipe whose
//! end-of-file tells them at once that the launcher died.

use crate::LaunchError;
use iceoryx2_bb_posix::process::{Process, ProcessId};
use iceoryx2_bb_posix::signal::Signal;
use std::ffi::OsString;
use std::io::{BufRead, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A stage that exits with an error code this soon after being started failed
/// while starting and is not restarted.
pub const STARTUP_WINDOW: Duration = Duration::from_secs(3);

/// How to start one stage.
#[derive(Debug, Clone)]
pub struct StageSpec {
    /// Stage name for messages (`replayer`, `costd`, `plannerd`).
    pub name: String,
    /// Executable.
    pub program: PathBuf,
    /// Arguments.
    pub args: Vec<OsString>,
    /// Whether a clean exit (status 0) means the stage has finished its job (the
    /// replayer at the end of the recording) rather than a failure.
    pub may_finish: bool,
    /// Log filter passed to the stage as `VCTP_LOG`.
    pub log: String,
    /// Where the stage's stdout goes (its exit counters, docs/ipc.md §8): a file,
    /// or nowhere (`None`).
    pub stdout: Option<PathBuf>,
    /// Environment set for the stage besides `VCTP_LOG` and the parent watch (the
    /// run's prefix as [`crate::swap::PREFIX_ENV`]).
    pub env: Vec<(OsString, OsString)>,
    /// A user's command in place of the launcher's own stage (`vctp run --stage`):
    /// it is run exactly as given plus `--prefix P`; [`StageSpec::push_args`] adds
    /// nothing to it.
    pub foreign: bool,
}

impl StageSpec {
    /// The same stage with `extra` arguments appended ([`StageSpec::push_args`]).
    pub fn with_args<I: IntoIterator<Item = OsString>>(mut self, extra: I) -> Self {
        self.push_args(extra);
        self
    }

    /// Appends `extra` to the arguments of the launcher's own stage; a foreign
    /// command keeps the arguments its user wrote.
    pub fn push_args<I: IntoIterator<Item = OsString>>(&mut self, extra: I) {
        if !self.foreign {
            self.args.extend(extra);
        }
    }

    /// The same stage with its stdout written to `path` (created or truncated at
    /// each start).
    pub fn with_stdout(mut self, path: PathBuf) -> Self {
        self.stdout = Some(path);
        self
    }
}

/// Something that happened to a stage, reported by [`Supervisor::poll`].
#[derive(Debug, Clone, PartialEq)]
pub enum StageEvent {
    /// The stage finished its job (clean exit of a `may_finish` stage).
    Finished {
        /// Stage name.
        name: String,
    },
    /// The stage died (signal or non-zero exit, or a clean exit of a daemon).
    Crashed {
        /// Stage name.
        name: String,
        /// How it ended, e.g. `signal 9` or `exit code 1`.
        how: String,
        /// Whether it was started again.
        restarted: bool,
        /// Restarts so far.
        restarts: u32,
        /// Not restarted although it failed (failed while starting, or no restarts
        /// left): the run cannot go on.
        gave_up: bool,
        /// The last line the stage wrote to stderr (empty if none).
        last_line: String,
    },
}

impl std::fmt::Display for StageEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StageEvent::Finished { name } => write!(f, "{name} finished"),
            StageEvent::Crashed {
                name,
                how,
                restarted,
                restarts,
                gave_up,
                last_line,
            } => {
                write!(f, "{name} died ({how})")?;
                if *restarted {
                    write!(f, "; restarted (restart {restarts})")?;
                } else if *gave_up {
                    write!(f, "; not restarted")?;
                }
                if !last_line.is_empty() {
                    write!(f, "; its last log line: {last_line}")?;
                }
                Ok(())
            }
        }
    }
}

#[derive(Debug)]
struct Stage {
    spec: StageSpec,
    child: Option<Child>,
    restarts: u32,
    started: Instant,
    last_line: Arc<Mutex<String>>,
}

/// The set of running stages.
#[derive(Debug)]
pub struct Supervisor {
    stages: Vec<Stage>,
    max_restarts: u32,
}

fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("signal {s}"),
        _ => status.to_string(),
    }
}

/// Starts the stage; its stderr is forwarded line by line to ours, and the last
/// non-empty line is kept in `last_line` (control characters escaped).
fn spawn(spec: &StageSpec, last_line: &Arc<Mutex<String>>) -> Result<Child, LaunchError> {
    let stdout = match &spec.stdout {
        Some(path) => {
            Stdio::from(
                std::fs::File::create(path).map_err(|source| LaunchError::Output {
                    path: path.clone(),
                    stage: spec.name.to_string(),
                    source,
                })?,
            )
        }
        None => Stdio::null(),
    };
    let mut child = Command::new(&spec.program)
        .args(&spec.args)
        // The stage's stdin is a pipe whose write end only this process holds (in
        // the `Child`, until it is reaped): when the launcher dies, even by
        // `kill -9`, the stage reads end-of-file at once (`parent::exit_with_parent`).
        .stdin(Stdio::piped())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .env("VCTP_LOG", &spec.log)
        .envs(spec.env.iter().map(|(k, v)| (k, v)))
        .env(ipc_types::transport::parent::EXIT_WITH_PARENT_ENV, "1")
        .env(ipc_types::transport::parent::PARENT_STDIN_ENV, "1")
        .spawn()
        .map_err(|source| LaunchError::Spawn {
            stage: spec.name.to_string(),
            program: spec.program.clone(),
            source,
        })?;
    if let Some(err) = child.stderr.take() {
        let keep = Arc::clone(last_line);
        let forwarded = std::thread::Builder::new()
            .name(format!("{}-stderr", spec.name))
            .spawn(move || {
                let reader = std::io::BufReader::new(err);
                for line in reader.split(b'\n').map_while(Result::ok) {
                    let mut out = std::io::stderr().lock();
                    let _ = out.write_all(&line);
                    let _ = out.write_all(b"\n");
                    let text = String::from_utf8_lossy(&line);
                    let text = text.trim();
                    if !text.is_empty() {
                        if let Ok(mut k) = keep.lock() {
                            *k = text.escape_debug().to_string();
                        }
                    }
                }
            });
        if let Err(e) = forwarded {
            tracing::warn!("cannot forward the log of {}: {e}", spec.name);
        }
    }
    Ok(child)
}

/// Refuses a prefix that live iceoryx2 nodes already use (another pipeline would
/// be joined, not started). Only then are dead nodes left by a killed run cleaned:
/// cleaning first could take a node of a pipeline that is still starting (not yet
/// reported alive) for a dead one and remove its resources.
pub fn refuse_prefix_in_use(prefix: &str) -> Result<(), LaunchError> {
    use ipc_types::transport::parent::{alive_nodes, remove_dead_nodes};
    let n = alive_nodes(Some(prefix))?;
    if n > 0 {
        return Err(LaunchError::PrefixInUse {
            prefix: prefix.to_string(),
            nodes: n,
        });
    }
    let _ = remove_dead_nodes(Some(prefix));
    Ok(())
}

fn send(child: &Child, signal: Signal) {
    let pid = ProcessId::new(child.id() as _);
    let _ = Process::from_pid(pid).send_signal(signal);
}

/// SIGKILL to the stage process `pid` (a fault injected on purpose, e.g. by
/// `vctp conform`); the supervisor then sees it die and restarts it.
pub fn kill9(pid: u32) {
    let _ = Process::from_pid(ProcessId::new(pid as _)).send_signal(Signal::Kill);
}

/// SIGTERM to the stage process `pid`: it stops cleanly and the supervisor sees
/// a stage that was asked to stop (not restarted).
pub fn terminate(pid: u32) {
    let _ = Process::from_pid(ProcessId::new(pid as _)).send_signal(Signal::Terminate);
}

impl Supervisor {
    /// An empty supervisor that restarts a crashed stage up to `max_restarts` times.
    pub fn new(max_restarts: u32) -> Self {
        Self {
            stages: Vec::new(),
            max_restarts,
        }
    }

    /// Starts a stage.
    pub fn start(&mut self, spec: StageSpec) -> Result<u32, LaunchError> {
        let last_line = Arc::new(Mutex::new(String::new()));
        let child = spawn(&spec, &last_line)?;
        let pid = child.id();
        self.stages.push(Stage {
            spec,
            child: Some(child),
            restarts: 0,
            started: Instant::now(),
            last_line,
        });
        Ok(pid)
    }

    /// The running stages: name and pid, in start order.
    pub fn running(&self) -> Vec<(String, u32)> {
        self.stages
            .iter()
            .filter_map(|s| Some((s.spec.name.clone(), s.child.as_ref()?.id())))
            .collect()
    }

    /// Reaps exited stages and restarts crashed ones (within the restart budget).
    pub fn poll(&mut self) -> Vec<StageEvent> {
        let mut events = Vec::new();
        for stage in &mut self.stages {
            let Some(child) = stage.child.as_mut() else {
                continue;
            };
            let Ok(Some(status)) = child.try_wait() else {
                continue;
            };
            stage.child = None;
            let name = stage.spec.name.clone();
            if status.success() && stage.spec.may_finish {
                events.push(StageEvent::Finished { name });
                continue;
            }
            // A stage ended by SIGINT/SIGTERM, or a daemon's clean exit (it only exits
            // 0 when asked to), was asked to stop, e.g. by a Ctrl-C that reached the
            // whole process group: do not restart it.
            let asked = matches!(status.signal(), Some(2 | 15)) || status.success();
            // An error exit right after (re)starting: the stage refused its inputs.
            let refused =
                status.code().is_some_and(|c| c != 0) && stage.started.elapsed() < STARTUP_WINDOW;
            let restart = !asked && !refused && stage.restarts < self.max_restarts;
            if restart {
                match spawn(&stage.spec, &stage.last_line) {
                    Ok(c) => {
                        stage.child = Some(c);
                        stage.restarts += 1;
                        stage.started = Instant::now();
                    }
                    Err(e) => tracing::error!("{e:#}"),
                }
            }
            // The forwarding thread may still be copying the final lines.
            std::thread::sleep(Duration::from_millis(20));
            let last_line = stage
                .last_line
                .lock()
                .map(|l| l.clone())
                .unwrap_or_default();
            events.push(StageEvent::Crashed {
                name,
                how: describe(status),
                restarted: stage.child.is_some(),
                restarts: stage.restarts,
                gave_up: !asked && stage.child.is_none(),
                last_line,
            });
        }
        events
    }

    /// SIGTERM to every running stage, in reverse start order; waits up to `grace`
    /// for them to exit, then SIGKILLs the rest. Reaps all.
    pub fn shutdown(&mut self, grace: Duration) {
        for stage in self.stages.iter().rev() {
            if let Some(child) = &stage.child {
                send(child, Signal::Terminate);
            }
        }
        let end = Instant::now() + grace;
        for stage in self.stages.iter_mut().rev() {
            let Some(mut child) = stage.child.take() else {
                continue;
            };
            loop {
                match child.try_wait() {
                    Ok(Some(_)) => break,
                    Ok(None) if Instant::now() < end => {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    _ => {
                        tracing::warn!("{} did not stop in time; killing it", stage.spec.name);
                        let _ = child.kill();
                        let _ = child.wait();
                        break;
                    }
                }
            }
        }
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        self.shutdown(Duration::from_secs(3));
    }
}
