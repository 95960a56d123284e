//! `vctp goal --prefix P --start X,Y,PSI --goal X,Y [--wait] [--json]`: the
//! documented goal client (docs/ipc.md `vctp/plan/goals`, `vctp/plan/routes`). It
//! sends one goal to whatever plannerd runs under the prefix (ours or another
//! implementation) and, with `--wait`, prints the route events of that goal until
//! the first answer to it (a plan, or why there is none); without, it stays until
//! plannerd's first route event for the goal (docs/ipc.md §2.1). Exit code with `--wait`:
//! 0 reached, 3 no route (no_route, start_inadmissible, goal_outside_map), 4 any
//! other answer (partial, budget_exhausted, cancelled), 1 on errors or timeout.

use super::run::{parse_pose, parse_xy};
use crate::LaunchError;
use clap::Args as ClapArgs;
use ipc_types::transport::{create_node, goal_request, GoalPublisher, Observer};
use ipc_types::{RouteEvent, RouteOutcome};
use std::time::{Duration, Instant};

/// Arguments of `vctp goal`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// iceoryx2 prefix of the pipeline (as given to its stages).
    #[arg(long, env = "VCTP_PREFIX")]
    pub prefix: Option<String>,
    /// Start pose `X,Y,PSI` (metres, degrees).
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    pub start: (f64, f64, f64),
    /// Goal position `X,Y` (metres).
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub goal: (f64, f64),
    /// Goal ID (a new goal replaces the planner's current one; default: the wall
    /// clock in ms, new on every call, so route events of an earlier goal are not
    /// taken for this one's).
    #[arg(long)]
    pub goal_id: Option<u64>,
    /// Wait for the planner's answer to this goal and print its route events.
    #[arg(long)]
    pub wait: bool,
    /// How long to wait for a planner to subscribe, and with `--wait` for its
    /// answer, s.
    #[arg(long, default_value_t = 30.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub timeout_s: f64,
    /// Print JSON lines (one per route event) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Without `--wait`: how long at most to keep the goal's publisher alive after
    /// sending, s. The client leaves as soon as plannerd answers the goal (proof it
    /// was taken); it must not leave at once, because iceoryx2 drops a sample whose
    /// publisher is gone before the subscriber has connected to it
    /// (docs/ipc.md §2.1).
    #[arg(long, default_value_t = 5.0, value_parser = ipc_types::bounds::duration_s(3600.0))]
    pub linger_s: f64,
}

/// Runs `vctp goal`; returns the process exit code.
pub fn run(args: &Args) -> Result<u8, LaunchError> {
    let result = run_client(args);
    // Its node is gone: as the last process out of an explicit prefix, leave no
    // file of it (iceoryx2's per-prefix `…global_mgmt` segment).
    ipc_types::transport::parent::cleanup_after_exit(args.prefix.as_deref());
    result
}

fn run_client(args: &Args) -> Result<u8, LaunchError> {
    let timeout = Duration::from_secs_f64(args.timeout_s);
    let goal_id = args.goal_id.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_millis() as u64)
    });
    let node = create_node("vctp-goal", args.prefix.as_deref())?;
    let mut goals = GoalPublisher::create(&node)?;
    // Also without --wait: its first route event for this goal tells the client
    // that plannerd has taken the goal, so the publisher may go.
    let observer = Observer::create(&node)?;
    let end = Instant::now() + timeout;
    while goals.subscriber_count() == 0 {
        if Instant::now() >= end {
            return Err(LaunchError::NoPlanner {
                timeout_s: args.timeout_s,
                prefix: args.prefix.as_deref().unwrap_or("none").to_string(),
            });
        }
        std::thread::sleep(Duration::from_millis(10));
        goals.update_connections()?;
    }
    let (x, y, psi_deg) = args.start;
    let seq = goals
        .send(goal_request(
            goal_id,
            (x, y, psi_deg.to_radians()),
            args.goal,
        ))
        .map_err(LaunchError::SendGoal)?;
    if !args.json {
        println!(
            "sent goal {} (seq {seq}): start ({x:.2}, {y:.2}, {psi_deg:.1}°) → goal ({:.2}, {:.2})",
            goal_id, args.goal.0, args.goal.1
        );
    }
    if !args.wait {
        return linger(&observer, goal_id, Duration::from_secs_f64(args.linger_s));
    }
    while Instant::now() < end {
        let seen = observer.wait(Duration::from_millis(100))?;
        for r in seen.routes.iter().filter(|r| r.header.goal_id == goal_id) {
            let h = &r.header;
            let event = RouteEvent::from_code(h.event).map_or("unknown", RouteEvent::name);
            let outcome = RouteOutcome::from_code(h.outcome);
            let outcome_name = outcome.map_or("unknown", RouteOutcome::name);
            if args.json {
                println!(
                    "{}",
                    serde_json::json!({
                        "goal_id": h.goal_id,
                        "event": event,
                        "outcome": outcome_name,
                        "length_m": h.length_m,
                        "samples": r.samples.len(),
                        "map_seq": h.map_seq,
                        "cost_seq": h.cost_seq,
                        "why": plannerd::flags_in_words(h.flags),
                    })
                );
            } else {
                println!(
                    "route      {event}: {outcome_name}, L {:.2} m, {} samples (map seq {})",
                    h.length_m,
                    r.samples.len(),
                    h.map_seq
                );
                if let Some(w) = plannerd::flags_in_words(h.flags) {
                    println!("why        {w}");
                }
            }
            // The answer to a new goal: a plan, or why there is none.
            if matches!(
                RouteEvent::from_code(h.event),
                Some(RouteEvent::Planned | RouteEvent::Failed)
            ) {
                return Ok(match outcome {
                    Some(RouteOutcome::Reached) => 0,
                    Some(
                        RouteOutcome::NoRoute
                        | RouteOutcome::StartInadmissible
                        | RouteOutcome::GoalOutsideMap,
                    ) => 3,
                    _ => 4,
                });
            }
        }
        if seen.terminate {
            return Err(LaunchError::Interrupted);
        }
    }
    Err(LaunchError::NoAnswer {
        goal_id,
        timeout_s: args.timeout_s,
    })
}

/// Without `--wait`: keeps the goal's publisher alive until plannerd's first route
/// event for `goal_id` (it has taken the goal) or `linger` has passed (a plannerd
/// still planning a large map: it has the goal by then, as it receives goals within
/// milliseconds even while planning). Exit code 0 either way.
fn linger(observer: &Observer, goal_id: u64, linger: Duration) -> Result<u8, LaunchError> {
    let end = Instant::now() + linger;
    while Instant::now() < end {
        let seen = observer.wait(Duration::from_millis(20))?;
        if seen.routes.iter().any(|r| r.header.goal_id == goal_id) {
            return Ok(0);
        }
        if seen.terminate {
            return Err(LaunchError::Interrupted);
        }
    }
    tracing::info!("no route event for goal {goal_id} within {linger:?}; leaving");
    Ok(0)
}
