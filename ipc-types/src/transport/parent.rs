//! Stages die with their launcher, and leave nothing behind in `/dev/shm`
//! (docs/design.md §11 "Launcher faults").
//!
//! The launcher (`vctp run`, `vctp stress`) starts each stage with
//! [`EXIT_WITH_PARENT_ENV`] and [`PARENT_STDIN_ENV`] set and the stage's stdin a pipe
//! whose only write end the launcher holds. A stage calls [`exit_with_parent`] at
//! start-up: a watchdog thread blocks reading stdin, and end-of-file means the
//! launcher is gone (the kernel closes the write end when it dies, even by
//! `kill -9`): no poll, it wakes at once. Without [`PARENT_STDIN_ENV`] (a launcher
//! of someone else's that only sets [`EXIT_WITH_PARENT_ENV`]) it polls the parent
//! PID every [`PARENT_POLL`] instead. Either way it then sends SIGTERM to its own
//! process, so the stage's normal shutdown runs (iceoryx2 turns SIGTERM into a
//! termination request that ends the WaitSet wait). A stage still busy after
//! [`PARENT_CLEAN_GRACE`] (a long field update) leaves at once through
//! [`leave_now`], which removes dead nodes and, as the last process out, the
//! prefix's files. Chosen over `PR_SET_PDEATHSIG` and pidfds, which need `unsafe`
//! (the workspace denies it), and over polling alone (up to one period late).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2_bb_posix::process::Process;
use iceoryx2_bb_posix::signal::Signal;

use super::error::{reason, TransportError};

/// Environment variable the launcher sets (to `1`) for its stages.
pub const EXIT_WITH_PARENT_ENV: &str = "VCTP_EXIT_WITH_PARENT";

/// Environment variable the launcher sets (to `1`) when the stage's stdin is a pipe
/// whose write end only the launcher holds: end-of-file on it means the launcher died.
pub const PARENT_STDIN_ENV: &str = "VCTP_PARENT_STDIN";

/// How often the watchdog checks the parent PID (without [`PARENT_STDIN_ENV`]).
pub const PARENT_POLL: Duration = Duration::from_millis(20);

/// How long a stage may take to shut down cleanly after its parent died before it
/// leaves at once ([`leave_now`]).
pub const PARENT_CLEAN_GRACE: Duration = Duration::from_millis(100);

/// How long the last process out waits for the others before it leaves anyway.
const LAST_OUT_WAIT: Duration = Duration::from_secs(2);

static PARENT_DIED: AtomicBool = AtomicBool::new(false);

/// Starts the parent watchdog when [`EXIT_WITH_PARENT_ENV`] is `1` (a no-op
/// otherwise, e.g. for a daemon started by hand). `prefix` is the stage's, for
/// [`leave_now`].
pub fn exit_with_parent(prefix: Option<&str>) {
    if std::env::var(EXIT_WITH_PARENT_ENV).as_deref() != Ok("1") {
        return;
    }
    let by_stdin = std::env::var(PARENT_STDIN_ENV).as_deref() == Ok("1");
    let prefix = prefix.map(str::to_string);
    let parent = std::os::unix::process::parent_id();
    let spawned = std::thread::Builder::new()
        .name("parent-watch".into())
        .spawn(move || {
            if by_stdin {
                wait_for_eof(std::io::stdin().lock());
            } else {
                while std::os::unix::process::parent_id() == parent {
                    std::thread::sleep(PARENT_POLL);
                }
            }
            // Act first, log afterwards: the log goes to the dead launcher's pipe.
            PARENT_DIED.store(true, Ordering::SeqCst);
            let _ = Process::from_self().send_signal(Signal::Terminate);
            tracing::warn!("the launcher (pid {parent}) died: shutting down");
            std::thread::sleep(PARENT_CLEAN_GRACE);
            leave_now(prefix.as_deref());
        });
    if let Err(e) = spawned {
        tracing::warn!("cannot start the parent watchdog: {e}");
    }
}

/// Blocks until `r` reaches end-of-file or fails (bytes read are ignored).
fn wait_for_eof(mut r: impl std::io::Read) {
    let mut buf = [0u8; 64];
    loop {
        match r.read(&mut buf) {
            Ok(0) => return,
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return,
        }
    }
}

static TERMINATION_SEEN: AtomicBool = AtomicBool::new(false);

/// Whether this process should stop: its launcher died or SIGINT/SIGTERM arrived.
/// For loops that do long work between waits (costd's backlog of increments).
/// iceoryx2's `SignalHandler::termination_requested` consumes the signal, so it is
/// remembered here and [`super::waiting::wait_once`] reports it too.
pub fn stop_requested() -> bool {
    if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
        TERMINATION_SEEN.store(true, Ordering::SeqCst);
    }
    parent_died() || termination_seen()
}

/// Whether [`stop_requested`] took a termination signal from iceoryx2's handler.
pub fn termination_seen() -> bool {
    TERMINATION_SEEN.load(Ordering::SeqCst)
}

/// Exits the process now (code 1), for a stage whose clean shutdown takes too long
/// after its launcher died. Nothing of the prefix is left behind: the dead nodes
/// (the launcher's, stages that left before) are removed, and the process with the
/// smallest PID among the live nodes of the prefix stays until it is the only
/// one (at most [`LAST_OUT_WAIT`]), then removes the prefix's files: any process
/// that leaves after it found it alive, so one of the two sweeps last.
pub fn leave_now(prefix: Option<&str>) -> ! {
    let me = std::process::id();
    let end = std::time::Instant::now() + LAST_OUT_WAIT;
    loop {
        let _ = remove_dead_nodes(prefix);
        let mut others = Vec::new();
        let listed = for_each_node(prefix, |state| {
            if let NodeState::Alive(view) = state {
                // An unknown PID counts as larger: wait for it.
                let pid = view
                    .id()
                    .pid::<ipc::Service>()
                    .map_or(u32::MAX, |p| u32::try_from(p.value()).unwrap_or(u32::MAX));
                if pid != me {
                    others.push(pid);
                }
            }
        });
        if listed.is_err() || others.iter().any(|&p| p < me) {
            break;
        }
        if others.is_empty() {
            if let Some(p) = prefix {
                super::cleanup::remove_prefix_files(p);
            }
            break;
        }
        if std::time::Instant::now() >= end {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    std::process::exit(1)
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
    exit_with_parent(prefix);
    let shutdown = AtomicBool::new(false);
    let result = body(&shutdown);
    cleanup_after_exit(prefix);
    result
}
