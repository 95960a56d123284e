//! `vctp conform costd`: the candidate between the reference replayer (the
//! hidden-object scenario, variant 0: a base map and its reveals) and the harness,
//! which watches `vctp/cost/updates`, asks `vctp/cost/snapshot` and compares the
//! field with the reference compiler's; then kills the candidate with SIGKILL,
//! lets the supervisor restart it, and checks that it comes back from the map
//! snapshot with the same field.

use super::report::Id;
use super::{Args, ConformError, Report};
use ipc_types::transport::{CostSeen, CostSnapshotClient, Observer};
use ipc_types::{cost_flags, CostUpdateHeader};
use launcher::supervisor::{StageEvent, Supervisor};
use std::time::{Duration, Instant};
use terrain::{Heading, QueryField};

/// Default relative tolerance of K against the reference field.
pub(super) const K_TOLERANCE: f64 = 1e-3;

const CONNECT: Id = (
    "connect",
    "ipc §2, §4.3",
    "publishes vctp/cost/updates with the contract's types",
);
const FIRST: Id = (
    "first-full",
    "ipc §4.3",
    "its first update is FULL | RESET (or SNAPSHOT_DUE)",
);
const SEQ: Id = (
    "seq",
    "ipc §5.2",
    "updates numbered 1, 2, 3, …; map_seq never decreases",
);
const COMPLETE: Id = (
    "complete",
    "ipc §5.1",
    "an update reflects the last increment",
);
const SNAPSHOT: Id = (
    "snapshot",
    "ipc §5.4",
    "vctp/cost/snapshot answers: the whole grid, map_seq of the last increment",
);
const FIELD: Id = (
    "field",
    "ipc §4.4",
    "the field equals the reference (reasons exact, K within tolerance)",
);
const RESTART: Id = (
    "restart",
    "ipc §5.2, §5.3",
    "after kill -9 and a restart: publishes again from seq 1, from the map snapshot",
);
const RESTART_FIELD: Id = (
    "restart-field",
    "ipc §5.4",
    "after the restart its snapshot equals the reference",
);
const RESTART_SELF: Id = (
    "restart-field",
    "ipc §5.4",
    "after the restart its snapshot equals its snapshot before the kill",
);

/// Judges a snapshot answer: `ids.0` the snapshot check (the whole grid of
/// `reference`, at map_seq `n`), `ids.1` the field check against `target` (reason
/// bits exact, K within `tol`; not run without a target). Returns the snapshot's
/// field.
fn judge(
    report: &mut Report,
    ids: (Option<Id>, Option<Id>),
    reference: &QueryField,
    target: Option<&QueryField>,
    got: Result<(CostUpdateHeader, QueryField), String>,
    n: u64,
    tol: f64,
) -> Option<QueryField> {
    let (snap_id, field_id) = ids;
    let (h, f) = match got {
        Ok(x) => x,
        Err(e) => {
            if let Some(id) = snap_id {
                report.add(id, Some(false), e);
            }
            if let Some(id) = field_id {
                report.add(id, None, "not run: no snapshot");
            }
            return None;
        }
    };
    let whole = f.geometry() == reference.geometry();
    if let Some(id) = snap_id {
        let ok = whole && h.map_seq == n;
        let g = (f.geometry(), reference.geometry());
        report.add(
            id,
            Some(ok),
            if ok {
                String::new()
            } else {
                format!(
                    "map_seq {} (want {n}), grid {} × {} (want {} × {})",
                    h.map_seq, g.0.width, g.0.height, g.1.width, g.1.height
                )
            },
        );
    }
    if let Some(id) = field_id {
        match target {
            None => report.add(id, None, "not run: nothing to compare with"),
            Some(_) if !whole => report.add(id, Some(false), "a different grid"),
            Some(t) => {
                let (reasons, k, first) = compare(&f, t, tol);
                report.add(
                    id,
                    Some(reasons == 0 && k == 0),
                    match first {
                        Some(d) => format!(
                            "{reasons} pairs with other reasons, {k} with K beyond {tol} (relative); first: {d}"
                        ),
                        None => format!("{} pairs equal", t.geometry().len() * Heading::COUNT),
                    },
                );
            }
        }
    }
    Some(f)
}

/// Waits up to `timeout` for cost updates until `done(seen)`; returns whether it
/// held. Stage events are collected.
fn pump(
    observer: &Observer,
    sup: &mut Supervisor,
    seen: &mut Vec<CostSeen>,
    events: &mut Vec<StageEvent>,
    timeout: Duration,
    done: impl Fn(&[CostSeen]) -> bool,
) -> Result<bool, ConformError> {
    let end = Instant::now() + timeout;
    while !done(seen) {
        if Instant::now() >= end {
            return Ok(false);
        }
        let obs = observer.wait(Duration::from_millis(50))?;
        seen.extend(obs.costs);
        events.extend(sup.poll());
        observer.cleanup_dead();
        if obs.terminate {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The differences between `got` and `want`: (pairs whose reasons differ, pairs
/// whose K differs beyond `tol`, first difference in words).
fn compare(got: &QueryField, want: &QueryField, tol: f64) -> (usize, usize, Option<String>) {
    let (mut reasons, mut k, mut first) = (0usize, 0usize, None);
    for cell in 0..want.geometry().len() {
        for h in Heading::ALL {
            let (a, b) = (got.get(cell, h), want.get(cell, h));
            let (i, j) = want.geometry().cell_of(cell);
            if a.reasons != b.reasons {
                reasons += 1;
                first.get_or_insert_with(|| {
                    format!(
                        "cell ({i}, {j}) heading {}: reasons {:#04x}, reference {:#04x}",
                        h.bin(),
                        a.reasons,
                        b.reasons
                    )
                });
            } else if b.reasons == 0 {
                let (x, y) = (f64::from(a.k), f64::from(b.k));
                // NaN is never within.
                let within = (x - y).abs() <= tol * y.abs().max(1.0);
                if !within {
                    k += 1;
                    first.get_or_insert_with(|| {
                        format!("cell ({i}, {j}) heading {}: K {x}, reference {y}", h.bin())
                    });
                }
            }
        }
    }
    (reasons, k, first)
}

/// Asks the candidate's snapshot; the field it holds, or why not.
fn snapshot(
    client: &mut CostSnapshotClient,
    timeout: Duration,
) -> Result<(CostUpdateHeader, QueryField), String> {
    let (h, cells) = client.request(timeout).map_err(|e| e.to_string())?;
    let g = terrain::GridGeometry::of_header(&h);
    let n = cells.len();
    QueryField::from_cells(g, cells)
        .map(|f| (h, f))
        .ok_or_else(|| format!("{n} cells for a {} × {} grid", g.width, g.height))
}

/// The checks of a costd candidate.
pub(super) fn check(args: &Args) -> Result<Report, ConformError> {
    let h = super::scene::Harness::open(args)?;
    let (timeout, scene, node, observer) = (h.timeout, &h.scene, &h.node, &h.observer);
    let mut report = Report::new("costd");
    let (n, reference) = (scene.increments, &scene.field);
    let mut snapshots =
        CostSnapshotClient::create(node, &ipc_types::transport::settings::COST_SNAPSHOT)?;
    let stages = scene.stages("costd", args)?;
    let mut sup = Supervisor::new(1);
    let pid = sup.start(stages.costd(&args.policy, args.method))?;
    let (mut seen, mut events) = (Vec::new(), Vec::new());
    let connected = super::scene::wait_connected(&mut sup, &mut events, timeout, || {
        observer.cost_publishers() > 0
    });
    report.add(
        CONNECT,
        Some(connected),
        if connected {
            String::new()
        } else {
            let died = events.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; ");
            format!(
                "no publisher with vctp.CostUpdateHeader.v1 / [vctp.CellCost.v1] connected within {:.0} s (a different layout or type name cannot connect){}",
                timeout.as_secs_f64(),
                if died.is_empty() { String::new() } else { format!("; {died}") }
            )
        },
    );
    if !connected {
        let rest = [
            FIRST,
            SEQ,
            COMPLETE,
            SNAPSHOT,
            FIELD,
            RESTART,
            RESTART_FIELD,
        ];
        let rest: Vec<Id> = rest
            .into_iter()
            .filter(|id| !(args.no_field && id.0 == FIELD.0))
            .collect();
        report.not_run(rest, "not run: the candidate never connected");
        sup.shutdown(Duration::from_secs(3));
        return Ok(report);
    }
    // The reference replayer, as fast as possible, once the candidate subscribed.
    sup.start(stages.replayer_for(scene.recording(), 0.0, None, 1))?;
    let complete = pump(observer, &mut sup, &mut seen, &mut events, timeout, |s| {
        s.iter().any(|c| c.header.map_seq >= n)
    })?;
    // Let the stream settle (updates after the last increment, if any).
    pump(
        observer,
        &mut sup,
        &mut seen,
        &mut events,
        Duration::from_millis(300),
        |_| false,
    )?;
    let first = seen.first().map(|c| c.header.flags);
    let first_ok = first.is_some_and(|f| {
        f & (cost_flags::FULL | cost_flags::RESET) == cost_flags::FULL | cost_flags::RESET
            || f & cost_flags::SNAPSHOT_DUE != 0
    });
    report.add(
        FIRST,
        Some(first_ok),
        match first {
            None => "no update".to_string(),
            Some(f) if !first_ok => format!("first update's flags {f:#x}"),
            Some(_) => String::new(),
        },
    );
    let mut seq_problem = None;
    for (k, w) in seen.windows(2).enumerate() {
        let (a, b) = (&w[0].header, &w[1].header);
        if b.seq != a.seq + 1 || b.map_seq < a.map_seq {
            seq_problem.get_or_insert(format!(
                "update {}: seq {} map_seq {} after seq {} map_seq {}",
                k + 2,
                b.seq,
                b.map_seq,
                a.seq,
                a.map_seq
            ));
        }
    }
    if let Some(c) = seen.first() {
        if c.header.seq != 1 {
            seq_problem.get_or_insert(format!("the first update has seq {}", c.header.seq));
        }
    }
    report.add(
        SEQ,
        Some(!seen.is_empty() && seq_problem.is_none()),
        seq_problem.unwrap_or_else(|| format!("{} updates", seen.len())),
    );
    report.add(
        COMPLETE,
        Some(complete),
        if complete {
            String::new()
        } else {
            format!(
                "newest map_seq {} of {n} after {:.0} s",
                seen.iter().map(|c| c.header.map_seq).max().unwrap_or(0),
                timeout.as_secs_f64()
            )
        },
    );
    let got = snapshot(&mut snapshots, timeout);
    let field_id = (!args.no_field).then_some(FIELD);
    let own = judge(
        &mut report,
        (Some(SNAPSHOT), field_id),
        reference,
        Some(reference),
        got,
        n,
        args.k_tolerance,
    );

    // kill -9; the supervisor restarts it; it must come back from the map snapshot.
    launcher::supervisor::kill9(pid);
    let before = seen.len();
    let back = pump(observer, &mut sup, &mut seen, &mut events, timeout, |s| {
        s.len() > before
    })?;
    let restarted = events.iter().any(|e| {
        matches!(
            e,
            StageEvent::Crashed {
                restarted: true,
                ..
            }
        )
    });
    let again = seen.get(before).map(|c| c.header);
    let restart_ok = back
        && restarted
        && again.is_some_and(|h| {
            h.seq == 1
                && (h.flags & cost_flags::SNAPSHOT_DUE != 0
                    || h.flags & (cost_flags::FULL | cost_flags::RESET)
                        == cost_flags::FULL | cost_flags::RESET)
        });
    report.add(
        RESTART,
        Some(restart_ok),
        match again {
            _ if !restarted => "the candidate was not restarted".to_string(),
            None => format!(
                "no update within {:.0} s of the restart",
                timeout.as_secs_f64()
            ),
            Some(h) if !restart_ok => format!(
                "first update after the restart: seq {} flags {:#x}",
                h.seq, h.flags
            ),
            Some(_) => String::new(),
        },
    );
    if restart_ok {
        // Its snapshot once it holds the whole map again.
        let end = Instant::now() + timeout;
        let got = loop {
            let got = snapshot(&mut snapshots, timeout);
            let done = matches!(&got, Ok((h, _)) if h.map_seq >= n);
            if done || Instant::now() >= end {
                break got;
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        let (id, target) = if args.no_field {
            (RESTART_SELF, own.as_ref())
        } else {
            (RESTART_FIELD, Some(reference))
        };
        judge(
            &mut report,
            (None, Some(id)),
            reference,
            target,
            got,
            n,
            args.k_tolerance,
        );
    } else {
        report.add(
            RESTART_FIELD,
            None,
            "not run: the candidate did not come back",
        );
    }
    sup.shutdown(Duration::from_secs(3));
    Ok(report)
}
