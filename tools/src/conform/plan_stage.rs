//! `vctp conform plannerd`: the candidate between the reference replayer and
//! costd (the hidden-object scenario, variant 0, at 4× its recorded pace, so the
//! parked vehicle is revealed after the first route) and the harness, which sends
//! the scenario's goal and watches `vctp/plan/routes`: the route stream's rules,
//! the final answer on the final map, each route sample checked against the
//! reference field (admissible at the nearest heading bin, body rectangle clear of
//! obstructions), then a restart after SIGKILL (the goal comes back from the goal
//! service's history).

use super::report::Id;
use super::{Args, ConformError, Report};
use ipc_types::transport::{goal_request, GoalPublisher, Observer, RouteSeen};
use ipc_types::{route_flags, RouteEvent, RouteOutcome};
use launcher::supervisor::{StageEvent, Supervisor};
use plannerd::Obstacles;
use std::time::{Duration, Instant};
use terrain::{Heading, QueryField, VehicleParams};

const CONNECT: Id = (
    "connect",
    "ipc §2, §4.5",
    "publishes vctp/plan/routes with the contract's types and subscribes to vctp/plan/goals",
);
const ANSWER: Id = (
    "answer",
    "ipc §4.5, §4.7",
    "answers the goal with a reached route",
);
const SEQ: Id = ("seq", "ipc §5.2", "route messages numbered 1, 2, 3, …");
const HEADER: Id = (
    "header",
    "ipc §4.5, §4.6",
    "every header names the goal, counts its samples, cost_seq never decreases, and a reached route has no failure flags",
);
const FINAL: Id = (
    "final",
    "ipc §4.5, design §6",
    "the newest route answers the final field (cost_seq of the last cost update)",
);
const VALID: Id = ("valid", "design §6, ipc §4.6", "the final route: starts at the start, ends within the goal tolerance, every sample admissible and clear");
const OTHER_MAP: Id = (
    "other-map",
    "ipc §4.7",
    "a goal naming another map is refused: no route for it, and the active goal is neither cancelled nor replaced",
);
const RESTART: Id = ("restart", "ipc §5.2, §5.3", "after kill -9 and a restart: routes from seq 1 again, a valid route for the goal from the goal history");

/// Goal tolerance the final route must end within, m (plannerd's default).
const GOAL_TOLERANCE_M: f64 = 1.0;
/// How far the first sample may be from the requested start, m (the lattice snap:
/// half a cell diagonal at 0.2 m, and some).
const START_TOLERANCE_M: f64 = 0.25;

/// What the harness saw.
#[derive(Default)]
struct Seen {
    routes: Vec<RouteSeen>,
    last_cost_seq: Option<u64>,
    last_cost_map_seq: u64,
    events: Vec<StageEvent>,
}

fn pump(
    observer: &Observer,
    goals: &mut GoalPublisher,
    sup: &mut Supervisor,
    seen: &mut Seen,
    timeout: Duration,
    done: impl Fn(&Seen) -> bool,
) -> Result<bool, ConformError> {
    let end = Instant::now() + timeout;
    while !done(seen) {
        if Instant::now() >= end {
            return Ok(false);
        }
        let obs = observer.wait(Duration::from_millis(50))?;
        for c in &obs.costs {
            seen.last_cost_seq = Some(c.header.seq);
            seen.last_cost_map_seq = c.header.map_seq;
        }
        seen.routes.extend(obs.routes);
        seen.events.extend(sup.poll());
        observer.cleanup_dead();
        // The goal stays in the service's history for a late or restarted planner.
        let _ = goals.update_connections();
        if obs.terminate {
            return Ok(false);
        }
    }
    Ok(true)
}

fn carries_route(r: &RouteSeen) -> bool {
    matches!(
        RouteEvent::from_code(r.header.event),
        Some(RouteEvent::Planned | RouteEvent::Retained | RouteEvent::Repaired)
    ) && r.header.outcome == RouteOutcome::Reached.code()
}

/// Why `r` is not a valid route from `start` to `goal` on `field`, if it is not.
fn invalid(
    r: &RouteSeen,
    field: &QueryField,
    obstacles: &Obstacles,
    vehicle: &VehicleParams,
    start: (f64, f64),
    goal: (f64, f64),
) -> Option<String> {
    let (Some(first), Some(last)) = (r.samples.first(), r.samples.last()) else {
        return Some("no samples".into());
    };
    let d0 = (first.x_m - start.0).hypot(first.y_m - start.1);
    if d0 > START_TOLERANCE_M {
        return Some(format!("it starts {d0:.2} m from the start"));
    }
    let d1 = (last.x_m - goal.0).hypot(last.y_m - goal.1);
    if d1 > GOAL_TOLERANCE_M {
        return Some(format!("it ends {d1:.2} m from the goal"));
    }
    let g = field.geometry();
    let (hl, hw) = (
        0.5 * vehicle.body_length_m + vehicle.d_safe_m,
        0.5 * vehicle.body_width_m + vehicle.d_safe_m,
    );
    for (k, s) in r.samples.iter().enumerate() {
        let Some((i, j)) = g.cell_at(s.x_m, s.y_m) else {
            return Some(format!(
                "sample {k} ({:.2}, {:.2}) is off the map",
                s.x_m, s.y_m
            ));
        };
        let psi_rad = f64::from(s.psi_rad);
        let h = Heading::nearest(psi_rad);
        if field.k(g.index(i, j), h).is_none() {
            return Some(format!(
                "sample {k} ({:.2}, {:.2}, {:.0}°) is inadmissible (reasons {:#04x})",
                s.x_m,
                s.y_m,
                psi_rad.to_degrees(),
                field.get(g.index(i, j), h).reasons
            ));
        }
        if obstacles.rect_hits(s.x_m, s.y_m, psi_rad, hl, hw) {
            return Some(format!(
                "sample {k} ({:.2}, {:.2}): the body and its margin touch an obstruction",
                s.x_m, s.y_m
            ));
        }
    }
    None
}

/// The `other-map` check: a goal (id 2, the goal and start swapped) naming a map
/// that is not the current one must give no route message for it and none that
/// withdraws goal 1. Then goal 1 is sent again (the goal history must hold it for
/// the restart check) and answered.
fn other_map(
    report: &mut Report,
    (observer, goals, sup, seen): (&Observer, &mut GoalPublisher, &mut Supervisor, &mut Seen),
    map_id: u64,
    start: (f64, f64, f64),
    goal: (f64, f64),
    timeout: Duration,
) -> Result<(), ConformError> {
    const OTHER_GOAL: u64 = 2;
    seen.routes.clear();
    let mut wrong = goal_request(OTHER_GOAL, (goal.0, goal.1, start.2), (start.0, start.1));
    wrong.map_id = map_id ^ 0x5a5a_0000_0000_0001;
    goals.send(wrong)?;
    pump(observer, goals, sup, seen, Duration::from_secs(2), |_| {
        false
    })?;
    let answered_other = seen.routes.iter().find(|r| r.header.goal_id == OTHER_GOAL);
    let withdrawn = seen
        .routes
        .iter()
        .find(|r| r.header.goal_id == 1 && r.header.event == RouteEvent::Withdrawn.code());
    report.add(
        OTHER_MAP,
        Some(answered_other.is_none() && withdrawn.is_none()),
        match (answered_other, withdrawn) {
            (Some(r), _) => format!(
                "goal {OTHER_GOAL} for map {:#x} (the map is {map_id:#x}) was answered: {} {}",
                wrong.map_id,
                launcher::timeline::event_name(r.header.event),
                launcher::timeline::outcome_name(r.header.outcome)
            ),
            (None, Some(_)) => "goal 1 was withdrawn after a goal for another map".to_string(),
            (None, None) => String::new(),
        },
    );
    // Goal 1 again, so that the goal history holds it for the restart.
    seen.routes.clear();
    goals.send(goal_request(1, start, goal))?;
    pump(observer, goals, sup, seen, timeout, |s| {
        s.routes.iter().any(|r| r.header.goal_id == 1)
    })?;
    pump(
        observer,
        goals,
        sup,
        seen,
        Duration::from_millis(300),
        |_| false,
    )?;
    Ok(())
}

/// The checks of a plannerd candidate.
pub(super) fn check(args: &Args) -> Result<Report, ConformError> {
    let h = super::scene::Harness::open(args)?;
    let (timeout, scene, node, observer) = (h.timeout, &h.scene, &h.node, &h.observer);
    let mut report = Report::new("plannerd");
    let (n, info) = (scene.increments, &scene.info);
    let (field, vehicle) = (&scene.field, &scene.vehicle);
    let obstacles = Obstacles::from_map(&scene.map);
    let (start, goal) = (
        (info.start_x_m, info.start_y_m),
        (info.goal_x_m, info.goal_y_m),
    );

    let mut goals = GoalPublisher::create(node)?;
    let stages = scene.stages("plannerd", args)?;
    let mut sup = Supervisor::new(1);
    sup.start(stages.costd(&args.policy, args.method))?;
    let pid = sup.start(stages.plannerd(&args.policy))?;
    let mut seen = Seen::default();
    let connected = super::scene::wait_connected(&mut sup, &mut seen.events, timeout, || {
        observer.route_publishers() > 0 && goals.subscriber_count() > 0
    });
    report.add(
        CONNECT,
        Some(connected),
        if connected {
            String::new()
        } else {
            format!(
                "route publishers {}, goal subscribers {} (waited up to {:.0} s; a different layout or type name cannot connect){}",
                observer.route_publishers(),
                goals.subscriber_count(),
                timeout.as_secs_f64(),
                seen.events.iter().map(|e| format!("; {e}")).collect::<String>()
            )
        },
    );
    if !connected {
        report.not_run(
            [ANSWER, SEQ, HEADER, FINAL, VALID, OTHER_MAP, RESTART],
            "not run: the candidate never connected",
        );
        sup.shutdown(Duration::from_secs(3));
        return Ok(report);
    }
    const GOAL_ID: u64 = 1;
    goals.send(goal_request(
        GOAL_ID,
        (start.0, start.1, info.start_psi_deg.to_radians()),
        goal,
    ))?;
    sup.start(stages.replayer_for(scene.recording(), 4.0, None, 2))?;
    // The whole recording costed, and the candidate's answer to that field.
    let answered = pump(observer, &mut goals, &mut sup, &mut seen, timeout, |s| {
        s.last_cost_map_seq >= n
            && s.last_cost_seq.is_some_and(|c| {
                s.routes
                    .iter()
                    .any(|r| r.header.goal_id == GOAL_ID && r.header.cost_seq >= c)
            })
    })?;
    pump(
        observer,
        &mut goals,
        &mut sup,
        &mut seen,
        Duration::from_millis(500),
        |_| false,
    )?;
    let routes = std::mem::take(&mut seen.routes);
    let reached = routes
        .iter()
        .any(|r| r.header.goal_id == GOAL_ID && carries_route(r));
    report.add(
        ANSWER,
        Some(reached),
        if reached {
            String::new()
        } else {
            format!(
                "{} route messages, none a reached route for goal {GOAL_ID}",
                routes.len()
            )
        },
    );
    let seq_problem = routes
        .iter()
        .enumerate()
        .find(|(k, r)| r.header.seq != *k as u64 + 1)
        .map(|(k, r)| format!("message {} has seq {}", k + 1, r.header.seq));
    report.add(
        SEQ,
        Some(!routes.is_empty() && seq_problem.is_none()),
        seq_problem.unwrap_or_else(|| format!("{} messages", routes.len())),
    );
    let header_problem = routes.iter().enumerate().find_map(|(k, r)| {
        let before = k.checked_sub(1).and_then(|p| routes.get(p));
        if r.header.goal_id != GOAL_ID {
            Some(format!("message {}: goal {}", k + 1, r.header.goal_id))
        } else if r.header.sample_count as usize != r.samples.len() {
            Some(format!(
                "message {}: sample_count {} for {} samples",
                k + 1,
                r.header.sample_count,
                r.samples.len()
            ))
        } else if r.header.outcome == RouteOutcome::Reached.code()
            && r.header.flags & !route_flags::UNKNOWN_SUPPORT != 0
        {
            Some(format!(
                "message {}: a reached route carries failure-explanation flags {:#x} (bits 1-17 are for Partial/NoRoute/BudgetExhausted only)",
                k + 1,
                r.header.flags
            ))
        } else if before.is_some_and(|b| b.header.cost_seq > r.header.cost_seq) {
            Some(format!("message {}: cost_seq went back", k + 1))
        } else {
            None
        }
    });
    report.add(
        HEADER,
        Some(header_problem.is_none() && !routes.is_empty()),
        header_problem.unwrap_or_default(),
    );
    let newest = routes.iter().rev().find(|r| r.header.goal_id == GOAL_ID);
    let final_ok = answered && newest.is_some_and(carries_route);
    report.add(
        FINAL,
        Some(final_ok),
        match newest {
            None => "no route message".to_string(),
            Some(r) if !final_ok => format!(
                "newest: {} {} at cost_seq {} (the last cost update is {:?})",
                launcher::timeline::event_name(r.header.event),
                launcher::timeline::outcome_name(r.header.outcome),
                r.header.cost_seq,
                seen.last_cost_seq
            ),
            Some(_) => String::new(),
        },
    );
    let last_route = routes
        .iter()
        .rev()
        .find(|r| r.header.goal_id == GOAL_ID && carries_route(r));
    match last_route {
        Some(r) => {
            let why = invalid(r, field, &obstacles, vehicle, start, goal);
            report.add(
                VALID,
                Some(why.is_none()),
                why.unwrap_or_else(|| format!("{} samples", r.samples.len())),
            );
        }
        None => report.add(VALID, None, "not run: no route"),
    }

    other_map(
        &mut report,
        (observer, &mut goals, &mut sup, &mut seen),
        scene.map.map_id(),
        (start.0, start.1, info.start_psi_deg.to_radians()),
        goal,
        timeout,
    )?;

    // kill -9; the supervisor restarts it; the goal returns from the history.
    seen.routes.clear();
    launcher::supervisor::kill9(pid);
    let back = pump(observer, &mut goals, &mut sup, &mut seen, timeout, |s| {
        s.routes.iter().any(carries_route)
    })?;
    let restarted = seen.events.iter().any(|e| {
        matches!(
            e,
            StageEvent::Crashed {
                restarted: true,
                ..
            }
        )
    });
    let again = seen.routes.first();
    let route_again = seen.routes.iter().find(|r| carries_route(r));
    let why = route_again.and_then(|r| invalid(r, field, &obstacles, vehicle, start, goal));
    let ok = back && restarted && again.is_some_and(|r| r.header.seq == 1) && why.is_none();
    report.add(
        RESTART,
        Some(ok),
        if !restarted {
            "the candidate was not restarted".to_string()
        } else if !back {
            format!(
                "no route within {:.0} s of the restart",
                timeout.as_secs_f64()
            )
        } else if let Some(w) = why {
            format!("its route after the restart: {w}")
        } else if !ok {
            format!(
                "the first message after the restart has seq {}",
                again.map_or(0, |r| r.header.seq)
            )
        } else {
            String::new()
        },
    );
    sup.shutdown(Duration::from_secs(3));
    Ok(report)
}
