#!/usr/bin/env python3
"""A foreign plannerd in Python, written from docs/ipc.md: grid A* on costd's field.

The reference proof that the contract is enough to replace the planning stage
(`vctp conform plannerd -- python3 tests/python/ref_plannerd.py`, docs/deploy.md §5).
It is not the paper's planner: no lattice, no turning radius, no speed profile —
an 8-connected grid A* whose edge c -> c' in grid direction h costs its length times
the mean K of (c, h) and (c', h), admissible only where both pairs are (reasons 0).

What it does, per docs/ipc.md:
- mirrors the field from `vctp/cost/updates` (FULL replaces it, a rectangle is copied
  in; a first update with seq != 1, a gap, a restart of costd or SNAPSHOT_DUE makes it
  fetch `vctp/cost/snapshot`, §5.2 / §5.4);
- takes the newest goal of `vctp/plan/goals` (the service history gives a restarted
  planner the goal again); a goal naming another map (non-zero `map_id` that is not
  the field's) is refused and counted and leaves the active goal as it is (§4.7);
- after each applied update or goal, plans from the start's cell to the goal's cell
  and publishes on `vctp/plan/routes` (seq 1, 2, ...): `planned` first, then
  `retained` while the same path stays admissible, `repaired` when it changed;
  `withdrawn` with outcome no_route when no path exists.
Samples are the path's cell centres, heading the direction of travel, 1 m/s (0 at the
end). Metrics it does not compute are NaN.

Requires iceoryx2==0.10.0 and numpy (tests/python/requirements.txt).
"""

import argparse
import ctypes
import heapq
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from iceoryx2_client import GoalRequest, RouteHeader, RouteSample, monotonic_ns, open_event  # noqa: E402
from ref_common import (FULL, RESET, SNAPSHOT_DUE, CellCost, CostUpdateHeader,  # noqa: E402
                        SnapshotRequest, cells_of, snapshot_service, stage_node, stream)

import iceoryx2 as iox2  # noqa: E402


EV_PLANNED, EV_RETAINED, EV_WITHDRAWN, EV_REPAIRED = 1, 2, 3, 4
OUT_REACHED, OUT_NO_ROUTE, OUT_GOAL_OUTSIDE = 1, 3, 5
STEPS = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]


class Field:
    """The mirrored field: K (inf where inadmissible) per cell and heading bin."""

    def __init__(self, h):
        self.w, self.h = h.width, h.height
        self.res = h.resolution_m
        self.ox, self.oy = h.origin_x_m, h.origin_y_m
        self.map_id = h.map_id
        self.k = np.full((self.h, self.w, 8), np.inf, dtype=np.float64)

    def same_grid(self, h):
        return (h.width, h.height, h.resolution_m, h.origin_x_m, h.origin_y_m) == \
            (self.w, self.h, self.res, self.ox, self.oy)

    def write(self, i0, j0, w, h, cells):
        k = cells["k"].astype(np.float64)
        k[cells["reasons"] != 0] = np.inf
        self.k[j0:j0 + h, i0:i0 + w, :] = k.reshape(h, w, 8)

    def cell(self, x, y):
        i = math.floor((x - self.ox) / self.res)
        j = math.floor((y - self.oy) / self.res)
        return (i, j) if 0 <= i < self.w and 0 <= j < self.h else None

    def centre(self, i, j):
        return self.ox + (i + 0.5) * self.res, self.oy + (j + 0.5) * self.res

    def edge(self, i, j, d):
        di, dj = STEPS[d]
        ni, nj = i + di, j + dj
        if not (0 <= ni < self.w and 0 <= nj < self.h):
            return math.inf
        a, b = self.k[j, i, d], self.k[nj, ni, d]
        if math.isinf(a) or math.isinf(b):
            return math.inf
        return (math.sqrt(2.0) if di and dj else 1.0) * self.res * 0.5 * (a + b)

    def astar(self, s, g):
        """Cell path from s to g (each (i, j)), or None."""
        if s == g:
            return [s]
        def h(c):
            dx, dy = abs(c[0] - g[0]), abs(c[1] - g[1])
            return self.res * (max(dx, dy) + (math.sqrt(2.0) - 1.0) * min(dx, dy))
        best = {s: 0.0}
        parent = {}
        heap = [(h(s), 0.0, s)]
        while heap:
            _, cost, c = heapq.heappop(heap)
            if c == g:
                path = [c]
                while c in parent:
                    c = parent[c]
                    path.append(c)
                return path[::-1]
            if cost > best.get(c, math.inf):
                continue
            for d, (di, dj) in enumerate(STEPS):
                e = self.edge(c[0], c[1], d)
                if math.isinf(e):
                    continue
                n = (c[0] + di, c[1] + dj)
                nc = cost + e
                if nc < best.get(n, math.inf):
                    best[n] = nc
                    parent[n] = c
                    heapq.heappush(heap, (nc + h(n), nc, n))
        return None

    def admissible(self, path):
        for a, b in zip(path, path[1:]):
            d = STEPS.index((b[0] - a[0], b[1] - a[1]))
            if math.isinf(self.edge(a[0], a[1], d)):
                return False
        return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default=os.environ.get("VCTP_PREFIX"), help="iceoryx2 prefix")
    ap.add_argument("--policy", default="A", help="accepted for the launcher; unused")
    ap.add_argument("--break", dest="broken", choices=["flags", "map-id"], default=None,
                    help="break the contract on purpose (tests of vctp conform): "
                         "flags = mark every route START_ENCLOSED, a failure flag (§4.5); "
                         "map-id = take goals naming another map (§4.7)")
    a = ap.parse_args()
    node = stage_node(a.prefix, "py_plannerd")

    costs_svc = stream(node, "vctp/cost/updates", iox2.Slice[CellCost], CostUpdateHeader, 16, 1)
    costs = costs_svc.subscriber_builder().buffer_size(16).create()
    cost_listener = open_event(node, "vctp/cost/updates").listener_builder().create()
    goals_svc = stream(node, "vctp/plan/goals", GoalRequest, None, 16, 8)
    goals = goals_svc.subscriber_builder().buffer_size(16).create()
    goal_listener = open_event(node, "vctp/plan/goals").listener_builder().create()
    routes_svc = stream(node, "vctp/plan/routes", iox2.Slice[RouteSample], RouteHeader, 32, 1)
    routes = (routes_svc.publisher_builder().initial_max_slice_len(2048)
              .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo).create())
    route_notifier = (open_event(node, "vctp/plan/routes").notifier_builder()
                      .default_event_id(iox2.EventId.new(1)).create())
    snap_svc = snapshot_service(node, "vctp/cost/snapshot", CellCost, CostUpdateHeader)
    snap_client = snap_svc.client_builder().create()
    snap_notifier = (open_event(node, "vctp/cost/snapshot").notifier_builder()
                     .default_event_id(iox2.EventId.new(1)).create())

    field = None
    cost_seq = None          # newest applied cost seq
    map_seq = 0
    goal = None
    path = None              # the held path
    route_seq = 0
    request_seq = 0
    plan_started_ns = 0

    def snapshot():
        """Fetches vctp/cost/snapshot (§5.4); returns (header, cells) or None."""
        nonlocal request_seq
        request_seq += 1
        req = snap_client.loan_uninit().write_payload(
            SnapshotRequest(schema_version=1, flags=0, seq=request_seq, sent_ns=monotonic_ns()))
        pending = req.send()
        snap_notifier.notify()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            r = pending.receive()
            if r is not None:
                h = r.user_header().contents
                n = r.header.number_of_elements if h.map_seq != 0 else 0  # issue #1533
                cells = cells_of(r.payload_ptr, n) if n else None
                return CostUpdateHeader.from_buffer_copy(h), cells
            time.sleep(0.005)
        return None

    def resync():
        nonlocal field, cost_seq, map_seq
        got = snapshot()
        if got is None or got[1] is None:
            return False       # no field yet: wait for costd's next FULL update
        h, cells = got
        field = Field(h)
        field.write(0, 0, h.width, h.height, cells)
        cost_seq, map_seq = h.seq, h.map_seq
        return True

    def publish(event, outcome, samples, length_m):
        nonlocal route_seq
        route_seq += 1
        n = len(samples)
        sample = routes.loan_slice_uninit(n)
        arr = (RouteSample * n).from_address(sample.payload_ptr)
        for k, s in enumerate(samples):
            arr[k] = s
        nan = float("nan")
        # Kept in a name while it is copied (a temporary's memory is freed at once).
        value = RouteHeader(
            schema_version=1, flags=0x2 if a.broken == "flags" else 0, seq=route_seq,
            stamp_ns=0, sent_ns=monotonic_ns(), map_id=field.map_id if field else 0,
            origin_x_m=field.ox if field else 0.0, origin_y_m=field.oy if field else 0.0,
            resolution_m=field.res if field else 0.0, width=field.w if field else 0,
            height=field.h if field else 0, event=event, outcome=outcome, gear_changes=0,
            goal_id=goal.goal_id, map_seq=map_seq, cost_seq=cost_seq or 0, source_sent_ns=0,
            plan_ns=monotonic_ns() - plan_started_ns, expansions_grid=0, expansions_lattice=0, length_m=length_m,
            t_known=nan, f_bar=nan, c_s=nan, c_z=nan, u_bar=nan, g_bar=nan, q=nan, j=nan,
            violations=0, sample_count=n)
        hdr = sample.user_header().contents
        ctypes.memmove(ctypes.addressof(hdr), ctypes.addressof(value), ctypes.sizeof(RouteHeader))
        sample.assume_init().send()
        route_notifier.notify()

    def plan():
        nonlocal path, plan_started_ns
        if field is None or goal is None:
            return
        plan_started_ns = monotonic_ns()
        s = field.cell(goal.start_x_m, goal.start_y_m)
        g = field.cell(goal.goal_x_m, goal.goal_y_m)
        if s is None or g is None:
            publish(EV_WITHDRAWN, OUT_GOAL_OUTSIDE, [], 0.0)
            path = None
            return
        if path is not None and path[0] == s and path[-1] == g and field.admissible(path):
            event, new = EV_RETAINED, path
        else:
            new = field.astar(s, g)
            event = EV_PLANNED if path is None else EV_REPAIRED
        if new is None:
            publish(EV_WITHDRAWN, OUT_NO_ROUTE, [], 0.0)
            path = None
            return
        samples, s_m = [], 0.0
        for k, (i, j) in enumerate(new):
            x, y = field.centre(i, j)
            nxt = new[min(k + 1, len(new) - 1)]
            prv = new[max(k - 1, 0)]
            di, dj = (nxt[0] - i, nxt[1] - j) if k + 1 < len(new) else (i - prv[0], j - prv[1])
            if k > 0:
                px, py = field.centre(*prv)
                s_m += math.hypot(x - px, y - py)
            samples.append(RouteSample(x_m=x, y_m=y, s_m=s_m, psi_rad=math.atan2(dj, di),
                                       v_mps=0.0 if k + 1 == len(new) else 1.0,
                                       kappa_1pm=0.0, dir=1))
        path = new
        publish(event, OUT_REACHED, samples, s_m)

    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    g_cost = waitset.attach_notification(cost_listener)
    g_goal = waitset.attach_notification(goal_listener)
    waitset.attach_interval(iox2.Duration.from_millis(100))
    publisher_id = None
    rejected = goals_other_map = 0
    while True:
        attachments, result = waitset.wait_and_process_with_timeout(iox2.Duration.from_millis(100))
        if result in (iox2.WaitSetRunResult.TerminationRequest, iox2.WaitSetRunResult.Interrupt):
            print(f"py_plannerd: rejected {rejected}, goals_other_map {goals_other_map}",
                  file=sys.stderr)
            return 0
        for att in attachments:
            if att.has_event_from(g_cost):
                cost_listener.try_wait()
            if att.has_event_from(g_goal):
                goal_listener.try_wait()
        changed = False
        while True:
            gs = goals.receive()
            if gs is None:
                break
            g = GoalRequest.from_buffer_copy(gs.payload().contents)
            current = field.map_id if field is not None else 0
            if (a.broken != "map-id" and g.map_id != 0 and current != 0
                    and g.map_id != current):
                rejected += 1
                goals_other_map += 1
                continue      # another map's goal: refused, the active goal stays
            if goal is None or g.goal_id != goal.goal_id or g.seq != goal.seq:
                goal, path, changed = g, None, True
        while True:
            cs = costs.receive()
            if cs is None:
                break
            h = CostUpdateHeader.from_buffer_copy(cs.user_header().contents)
            origin = cs.header.publisher_id.value
            n = cs.header.number_of_elements  # not payload().len(): iceoryx2 issue #1533
            restart = publisher_id is not None and origin != publisher_id
            publisher_id = origin
            if h.flags & FULL and not (cost_seq is not None and h.seq <= cost_seq and not restart
                                       and not h.flags & RESET):
                field = Field(h)
                field.write(0, 0, h.width, h.height, cells_of(cs.payload_ptr, n))
                cost_seq, map_seq, changed = h.seq, h.map_seq, True
            elif h.flags & SNAPSHOT_DUE or cost_seq is None or restart or h.seq > cost_seq + 1:
                if h.seq == 1 and not h.flags & SNAPSHOT_DUE and cost_seq is None and field is None:
                    continue
                changed = resync() or changed
            elif h.seq <= cost_seq:
                continue      # stale
            else:
                if field is not None and field.same_grid(h) and h.rect_w * h.rect_h == n:
                    field.write(h.rect_i0, h.rect_j0, h.rect_w, h.rect_h, cells_of(cs.payload_ptr, n))
                cost_seq, map_seq, changed = h.seq, h.map_seq, True
        if changed:
            plan()


if __name__ == "__main__":
    sys.exit(main())
