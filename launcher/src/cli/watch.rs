//! `vctp watch [--prefix P] [--json] [--count N] [--timeout-s S]`: prints the cost
//! updates and route events of a running pipeline (any implementation of its
//! stages) as they arrive, one line each in `vctp run`'s timeline format (JSON lines
//! with `--json`), until Ctrl-C, `N` messages or `S` seconds. A passive observer:
//! it publishes nothing.

use crate::{LaunchError, Timeline};
use clap::Args as ClapArgs;
use ipc_types::transport::{create_node, Observer};
use std::time::{Duration, Instant};

/// Arguments of `vctp watch`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// iceoryx2 prefix of the pipeline.
    #[arg(long, env = "VCTP_PREFIX")]
    pub prefix: Option<String>,
    /// Stop after this many messages (cost updates and route messages).
    #[arg(long)]
    pub count: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long, value_parser = ipc_types::bounds::duration_s(ipc_types::bounds::MAX_DURATION_S))]
    pub timeout_s: Option<f64>,
    /// JSON lines instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `vctp watch`; returns how many messages it printed.
pub fn run(args: &Args) -> Result<u64, LaunchError> {
    let result = run_client(args);
    // Its node is gone: as the last process out of an explicit prefix, leave no
    // file of it (iceoryx2's per-prefix `…global_mgmt` segment).
    ipc_types::transport::parent::cleanup_after_exit(args.prefix.as_deref());
    result
}

fn run_client(args: &Args) -> Result<u64, LaunchError> {
    let node = create_node("vctp-watch", args.prefix.as_deref())?;
    let observer = Observer::create(&node)?;
    let timeline = Timeline::new(ipc_types::monotonic_ns(), args.json);
    let end = args
        .timeout_s
        .map(|s| Instant::now() + Duration::from_secs_f64(s));
    let mut n = 0u64;
    loop {
        let obs = observer.wait(Duration::from_millis(100))?;
        for c in &obs.costs {
            timeline.cost(c);
        }
        for r in &obs.routes {
            timeline.route(r);
        }
        n += (obs.costs.len() + obs.routes.len()) as u64;
        observer.cleanup_dead();
        let counted = args.count.is_some_and(|c| n >= c);
        if obs.terminate || counted || end.is_some_and(|e| Instant::now() >= e) {
            return Ok(n);
        }
    }
}
