//! Stages die with their launcher, and leave nothing behind in `/dev/shm`
//! (docs/design.md §11 "Launcher faults").
//!
//! The launcher (`vctp run`, `vctp stress`) starts each stage with
//! [`EXIT_WITH_PARENT_ENV`] set. A stage calls [`exit_with_parent`] at start-up: a
//! watchdog thread polls the parent PID (`getppid`, through the safe
//! `std::os::unix::process::parent_id`) and, when it changes (the launcher died, even
//! by `kill -9`, and the stage was re-parented), sends SIGTERM to its own process, so
//! the stage's normal shutdown path runs (iceoryx2 turns SIGTERM into a termination
//! request) and its node and services are removed. The stage then calls
//! [`parent_died`] and, if so, [`remove_dead_nodes`] for the launcher's own node. If
//! the clean shutdown does not finish within [`PARENT_DEATH_GRACE`], the watchdog
//! exits the process. Chosen over `PR_SET_PDEATHSIG` in a `pre_exec` hook, which needs
//! `unsafe` code (the workspace denies it) and kills without a clean shutdown.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2_bb_posix::process::Process;
use iceoryx2_bb_posix::signal::Signal;

use super::error::{reason, TransportError};

/// Environment variable the launcher sets (to `1`) for its stages.
pub const EXIT_WITH_PARENT_ENV: &str = "VCTP_EXIT_WITH_PARENT";

/// How often the watchdog checks the parent PID.
pub const PARENT_POLL: Duration = Duration::from_millis(50);

/// How long a stage may take to shut down cleanly after its parent died.
pub const PARENT_DEATH_GRACE: Duration = Duration::from_secs(3);

static PARENT_DIED: AtomicBool = AtomicBool::new(false);

/// Starts the parent watchdog when [`EXIT_WITH_PARENT_ENV`] is `1` (a no-op
/// otherwise, e.g. for a daemon started by hand).
pub fn exit_with_parent() {
    if std::env::var(EXIT_WITH_PARENT_ENV).as_deref() != Ok("1") {
        return;
    }
    let parent = std::os::unix::process::parent_id();
    let spawned = std::thread::Builder::new()
        .name("parent-watch".into())
        .spawn(move || {
            while std::os::unix::process::parent_id() == parent {
                std::thread::sleep(PARENT_POLL);
            }
            // Act first, log afterwards: the log goes to the dead launcher's pipe.
            PARENT_DIED.store(true, Ordering::SeqCst);
            let _ = Process::from_self().send_signal(Signal::Terminate);
            tracing::warn!("the launcher (pid {parent}) died: shutting down");
            std::thread::sleep(PARENT_DEATH_GRACE);
            std::process::exit(1);
        });
    if let Err(e) = spawned {
        tracing::warn!("cannot start the parent watchdog: {e}");
    }
}

/// Whether the watchdog saw the launcher die.
pub fn parent_died() -> bool {
    PARENT_DIED.load(Ordering::SeqCst)
}

/// Removes the resources of dead nodes under `prefix` (e.g. the killed launcher's
/// own node). Returns how many dead nodes were cleaned.
pub fn remove_dead_nodes(prefix: Option<&str>) -> Result<usize, TransportError> {
    let mut cleaned = 0usize;
    for_each_node(prefix, |state| {
        if let NodeState::Dead(view) = state {
            if view.try_remove_stale_resources().is_ok() {
                cleaned += 1;
            }
        }
    })?;
    Ok(cleaned)
}

/// Calls `f` with the state of every node under `prefix`.
fn for_each_node(
    prefix: Option<&str>,
    mut f: impl FnMut(NodeState<ipc::Service>),
) -> Result<(), TransportError> {
    let config = super::config_with_prefix(prefix)?;
    Node::<ipc::Service>::list(&config, |state| {
        f(state);
        CallbackProgression::Continue
    })
    .map_err(|e| TransportError::Node {
        name: "(listing nodes)".into(),
        reason: reason(e),
    })
}

/// The number of live nodes under `prefix` (another pipeline using it).
pub fn alive_nodes(prefix: Option<&str>) -> Result<usize, TransportError> {
    let mut alive = 0usize;
    for_each_node(prefix, |state| {
        if let NodeState::Alive(_) = state {
            alive += 1;
        }
    })?;
    Ok(alive)
}

/// After a stage's own shutdown: if its launcher died, removes the dead nodes of
/// `prefix` (the launcher's). Then, for an explicit prefix, the last process out
/// (no live node left under it) also removes what iceoryx2 keeps per prefix (the
/// global node-management segment), so nothing of the run stays in `/dev/shm`
/// after a clean exit either. The default prefix is shared by everything on the
/// machine and is never swept ([`super::cleanup::remove_prefix_files`] ignores
/// short prefixes).
pub fn cleanup_after_exit(prefix: Option<&str>) {
    if parent_died() {
        match remove_dead_nodes(prefix) {
            Ok(n) => tracing::info!("removed the resources of {n} dead node(s)"),
            Err(e) => tracing::warn!("cannot remove dead nodes: {e}"),
        }
    }
    if let (Some(p), Ok(0)) = (prefix, alive_nodes(prefix)) {
        super::cleanup::remove_prefix_files(p);
    }
}

/// Runs a stage's body between the launcher watchdog ([`exit_with_parent`]) and
/// the clean-up after its exit ([`cleanup_after_exit`]): the one wrapper of every
/// stage's `run` (replayer, mapper, costd, plannerd, the Foxglove view, the simulated
/// vehicle), whether started as its own program or as `vctp <stage>`. The body gets
/// the stage's shutdown flag for its loop; nothing sets it here (a stage program
/// stops on SIGINT/SIGTERM, which its loop handles), in-process callers such as
/// tests call the loop with a flag of their own.
pub fn run_stage<T, E>(
    prefix: Option<&str>,
    body: impl FnOnce(&AtomicBool) -> Result<T, E>,
) -> Result<T, E> {
    exit_with_parent();
    let shutdown = AtomicBool::new(false);
    let result = body(&shutdown);
    cleanup_after_exit(prefix);
    result
}
