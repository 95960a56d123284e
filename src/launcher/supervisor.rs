//! Supervises the stage processes: start, detect exits, restart crashed stages,
//! terminate on shutdown, and always reap (an unreaped killed child still looks
//! alive to iceoryx2's liveness checks).

use anyhow::{Context, Result};
use iceoryx2_bb_posix::process::{Process, ProcessId};
use iceoryx2_bb_posix::signal::Signal;
use std::ffi::OsString;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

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
    },
}

#[derive(Debug)]
struct Stage {
    spec: StageSpec,
    child: Option<Child>,
    restarts: u32,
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

fn spawn(spec: &StageSpec) -> Result<Child> {
    Command::new(&spec.program)
        .args(&spec.args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .env("VCTP_LOG", &spec.log)
        .spawn()
        .with_context(|| format!("cannot start {} ({})", spec.name, spec.program.display()))
}

fn send(child: &Child, signal: Signal) {
    let pid = ProcessId::new(child.id() as _);
    let _ = Process::from_pid(pid).send_signal(signal);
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
    pub fn start(&mut self, spec: StageSpec) -> Result<u32> {
        let child = spawn(&spec)?;
        let pid = child.id();
        self.stages.push(Stage {
            spec,
            child: Some(child),
            restarts: 0,
        });
        Ok(pid)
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
            let restart = !asked && stage.restarts < self.max_restarts;
            if restart {
                match spawn(&stage.spec) {
                    Ok(c) => {
                        stage.child = Some(c);
                        stage.restarts += 1;
                    }
                    Err(e) => tracing::error!("{e:#}"),
                }
            }
            events.push(StageEvent::Crashed {
                name,
                how: describe(status),
                restarted: stage.child.is_some(),
                restarts: stage.restarts,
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
