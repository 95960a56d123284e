#!/usr/bin/env python3
"""A foreign costd in Python, written from docs/ipc.md: a simple cost model in numpy.

The reference proof that the contract is enough to replace the cost stage
(`vctp conform costd --no-field -- python3 tests/python/ref_costd.py`, docs/deploy.md
§5). Its cost model is deliberately not the paper's (no vehicle placement, no plane
fit, no Bekker sinkage), so its field is not compared with the reference; every rule
of the protocol is kept:
- map increments from `vctp/map/increments` applied in `seq` order; a first
  increment that does not start a map, a gap, or another publisher makes it fetch
  `vctp/map/snapshot` (§5.2, §5.4); a new map (NEW_MAP) resets the field;
- after each increment, one update on `vctp/cost/updates` numbered 1, 2, …:
  `FULL | RESET` for a new (or resynced) field, else the rectangle of cells whose
  pairs may have changed (the patch grown by the model's reach);
- `vctp/cost/snapshot` answered with the whole field (`FULL | SNAPSHOT`), or "no
  field yet" (`SNAPSHOT`, map_seq 0, empty) before the first map.
Model, per cell and heading bin h: the support slope along h from the neighbours
(central difference) is the pitch, across h the roll; inadmissible (reasons) where
|pitch| > 25°, |roll| > 15°, the cell lies on the grid's border (outside), or an
obstruction lies within 1.5 m (clearance); an unobserved neighbour leaves the
support unknown (not excluded, U = 1); K = 1 + 2·F + U with
F = max(|pitch|/25°, |roll|/15°)².

`--break layout|seq|resync` makes it wrong on purpose (tests of `vctp conform`):
publish under another type name, repeat `seq` 1, or never fetch a snapshot.

Requires iceoryx2==0.10.0 and numpy (tests/python/requirements.txt).
"""

import argparse
import ctypes
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from iceoryx2_client import monotonic_ns, open_event  # noqa: E402
from ref_common import (CELL, FULL, NEW_MAP, RESET, SNAPSHOT, CellCost,  # noqa: E402
                        CostUpdateHeader, MapCell, MapIncrementHeader, SnapshotRequest,
                        map_cells_of, snapshot_service, stage_node, stream)

import iceoryx2 as iox2  # noqa: E402

PITCH_MAX = math.radians(25.0)
ROLL_MAX = math.radians(15.0)
CLEARANCE_M = 1.5
R_PITCH, R_ROLL, R_CLEARANCE, R_OUTSIDE = 1, 2, 16, 32
GEOMETRY, OBSTRUCTION = 1, 4


class WrongCellCost(ctypes.Structure):
    """`--break layout`: the same bytes under another type name."""
    _fields_ = [("raw", ctypes.c_uint32 * 72)]

    @staticmethod
    def type_name():
        return "vctp.CellCost.v0"


class Map:
    def __init__(self, h):
        self.w, self.h, self.res = h.width, h.height, h.resolution_m
        self.ox, self.oy, self.map_id = h.origin_x_m, h.origin_y_m, h.map_id
        self.z = np.full((self.h, self.w), np.nan, dtype=np.float64)
        self.obstruction = np.zeros((self.h, self.w), dtype=bool)

    def apply(self, h, cells):
        c = cells.reshape(h.patch_h, h.patch_w)
        z = np.where(c["flags"] & GEOMETRY != 0, c["z"].astype(np.float64), np.nan)
        rows = slice(h.patch_j0, h.patch_j0 + h.patch_h)
        cols = slice(h.patch_i0, h.patch_i0 + h.patch_w)
        self.z[rows, cols] = z
        step = np.abs(np.nan_to_num(c["z_upper"] - c["z"], nan=0.0)) > 0.30
        self.obstruction[rows, cols] = (c["flags"] & OBSTRUCTION != 0) | step

    def field(self):
        """(K, reasons, pitch, roll, unknown) arrays of shape (h, w, 8)."""
        H, W = self.h, self.w
        zp = np.pad(self.z, 1, constant_values=np.nan)
        reach = int(math.ceil(CLEARANCE_M / self.res))
        ob = np.pad(self.obstruction, reach, constant_values=False)
        near = np.zeros((H, W), dtype=bool)
        for dj in range(-reach, reach + 1):
            for di in range(-reach, reach + 1):
                if (di * di + dj * dj) * self.res ** 2 <= CLEARANCE_M ** 2:
                    near |= ob[reach + dj:reach + dj + H, reach + di:reach + di + W]
        k = np.empty((H, W, 8), dtype=np.float32)
        reasons = np.zeros((H, W, 8), dtype=np.uint8)
        pitch = np.zeros((H, W, 8), dtype=np.float32)
        roll = np.zeros((H, W, 8), dtype=np.float32)
        unk = np.zeros((H, W, 8), dtype=np.uint8)
        gx = (zp[1:-1, 2:] - zp[1:-1, :-2]) / (2 * self.res)
        gy = (zp[2:, 1:-1] - zp[:-2, 1:-1]) / (2 * self.res)
        # A cell on the grid's border has a neighbour outside the map (reason
        # outside); elsewhere an unobserved neighbour only leaves the support
        # unknown: not excluded, priced by U = 1 (docs/ipc.md §4.4).
        border = np.zeros((H, W), dtype=bool)
        border[0, :] = border[-1, :] = border[:, 0] = border[:, -1] = True
        unknown = (np.isnan(gx) | np.isnan(gy)) & ~border
        for b in range(8):
            psi = 2 * math.pi * b / 8
            along = np.nan_to_num(gx * math.cos(psi) + gy * math.sin(psi))
            across = np.nan_to_num(-gx * math.sin(psi) + gy * math.cos(psi))
            p, r = np.arctan(along), np.arctan(across)
            bad = (np.abs(p) > PITCH_MAX) * R_PITCH + (np.abs(r) > ROLL_MAX) * R_ROLL \
                + near * R_CLEARANCE + border * R_OUTSIDE
            f = np.maximum(np.abs(p) / PITCH_MAX, np.abs(r) / ROLL_MAX) ** 2
            kk = (1.0 + 2.0 * np.minimum(f, 1.0) + 1.0 * unknown).astype(np.float32)
            kk[bad != 0] = np.inf
            k[:, :, b], reasons[:, :, b] = kk, bad.astype(np.uint8)
            pitch[:, :, b], roll[:, :, b] = p, r
            unk[:, :, b] = unknown
        return k, reasons, pitch, roll, unk


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default=os.environ.get("VCTP_PREFIX"), help="iceoryx2 prefix")
    ap.add_argument("--policy", default="A", help="accepted for the launcher; unused")
    ap.add_argument("--method", default="vctp", help="accepted for the launcher; unused")
    ap.add_argument("--break", dest="broken", choices=["none", "layout", "seq", "resync"],
                    default="none", help="break one rule on purpose (tests)")
    a = ap.parse_args()
    node = stage_node(a.prefix, "py_costd")

    inc_svc = stream(node, "vctp/map/increments", iox2.Slice[MapCell], MapIncrementHeader, 32, 1)
    increments = inc_svc.subscriber_builder().buffer_size(32).create()
    inc_listener = open_event(node, "vctp/map/increments").listener_builder().create()
    map_snap = snapshot_service(node, "vctp/map/snapshot", MapCell, MapIncrementHeader)
    map_client = map_snap.client_builder().create()
    map_snap_notifier = (open_event(node, "vctp/map/snapshot").notifier_builder()
                         .default_event_id(iox2.EventId.new(1)).create())
    cell_type = WrongCellCost if a.broken == "layout" else CellCost
    cost_svc = stream(node, "vctp/cost/updates", iox2.Slice[cell_type], CostUpdateHeader, 16, 1)
    costs = (cost_svc.publisher_builder().initial_max_slice_len(4096)
             .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo).create())
    cost_notifier = (open_event(node, "vctp/cost/updates").notifier_builder()
                     .default_event_id(iox2.EventId.new(1)).create())
    cost_snap = snapshot_service(node, "vctp/cost/snapshot", CellCost, CostUpdateHeader)
    server = (cost_snap.server_builder().initial_max_slice_len(32 * 1024)
              .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo).create())
    snap_listener = open_event(node, "vctp/cost/snapshot").listener_builder().create()
    snap_notifier = (open_event(node, "vctp/cost/snapshot").notifier_builder()
                     .default_event_id(iox2.EventId.new(2)).create())

    state = {"map": None, "map_seq": None, "origin": None, "cost_seq": 0, "field": None,
             "requests": 0}

    def field_cells(i0, j0, w, h):
        k, reasons, pitch, roll, unknown = state["field"]
        out = np.zeros(w * h, dtype=CELL)
        sl = (slice(j0, j0 + h), slice(i0, i0 + w))
        out["k"] = k[sl].reshape(-1, 8)
        out["reasons"] = reasons[sl].reshape(-1, 8)
        out["pitch"] = pitch[sl].reshape(-1, 8)
        out["roll"] = roll[sl].reshape(-1, 8)
        out["unknown"] = unknown[sl].reshape(-1, 8)
        out["u"] = unknown[sl].reshape(-1, 8)
        return out

    def header(flags, i0, j0, w, h, source_sent_ns=0):
        m = state["map"]
        return CostUpdateHeader(
            schema_version=1, flags=flags, seq=state["cost_seq"], stamp_ns=0,
            sent_ns=monotonic_ns(), map_id=m.map_id if m else 0,
            origin_x_m=m.ox if m else 0.0, origin_y_m=m.oy if m else 0.0,
            resolution_m=m.res if m else 0.0, width=m.w if m else 0, height=m.h if m else 0,
            rect_i0=i0, rect_j0=j0, rect_w=w, rect_h=h, reserved=0,
            map_seq=state["map_seq"] or 0, recomputed_pairs=w * h * 8,
            source_sent_ns=source_sent_ns, compute_ns=0)

    def send(sample, value, cells):
        # The header value is kept in a name while it is copied.
        ctypes.memmove(sample.user_header_ptr, ctypes.addressof(value), ctypes.sizeof(value))
        if cells is not None and len(cells):
            ctypes.memmove(sample.payload_ptr, cells.ctypes.data, cells.nbytes)
        sample.assume_init().send()

    def publish(flags, i0, j0, w, h, source_sent_ns):
        if a.broken != "seq" or state["cost_seq"] == 0:
            state["cost_seq"] += 1
        cells = field_cells(i0, j0, w, h)
        send(costs.loan_slice_uninit(w * h), header(flags, i0, j0, w, h, source_sent_ns), cells)
        cost_notifier.notify()

    def recompute():
        state["field"] = state["map"].field()

    def resync():
        """Rebuilds the map from vctp/map/snapshot (§5.4); False if there is none yet."""
        if a.broken == "resync":
            return False
        state["requests"] += 1
        req = map_client.loan_uninit().write_payload(SnapshotRequest(
            schema_version=1, flags=0, seq=state["requests"], sent_ns=monotonic_ns()))
        pending = req.send()
        map_snap_notifier.notify()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            r = pending.receive()
            if r is not None:
                h = MapIncrementHeader.from_buffer_copy(r.user_header().contents)
                n = r.header.number_of_elements  # not payload().len(): iceoryx2 issue #1533
                if h.seq == 0 or n == 0:
                    return False  # "no map yet": the next increment starts it
                m = Map(h)
                m.apply(h, map_cells_of(r.payload_ptr, n))
                state["map"], state["map_seq"] = m, h.seq
                state["origin"] = None
                recompute()
                publish(FULL | RESET, 0, 0, m.w, m.h, 0)
                return True
            time.sleep(0.005)
        return False

    def on_increment(s):
        h = MapIncrementHeader.from_buffer_copy(s.user_header().contents)
        n = s.header.number_of_elements
        origin = s.header.publisher_id.value
        last = state["map_seq"]
        restart = state["origin"] is not None and origin != state["origin"]
        if h.flags & NEW_MAP:
            m = Map(h)
            m.apply(h, map_cells_of(s.payload_ptr, n))
            state["map"], state["map_seq"], state["origin"] = m, h.seq, origin
            recompute()
            publish(FULL | RESET, 0, 0, m.w, m.h, h.sent_ns)
            return
        if last is None or restart or h.seq > last + 1:
            resync()
            return
        if h.seq <= last:
            return  # stale: already reflected
        m = state["map"]
        m.apply(h, map_cells_of(s.payload_ptr, n))
        state["map_seq"], state["origin"] = h.seq, origin
        recompute()
        grow = int(math.ceil(CLEARANCE_M / m.res)) + 1
        i0, j0 = max(0, h.patch_i0 - grow), max(0, h.patch_j0 - grow)
        i1 = min(m.w, h.patch_i0 + h.patch_w + grow)
        j1 = min(m.h, h.patch_j0 + h.patch_h + grow)
        publish(0, i0, j0, i1 - i0, j1 - j0, h.sent_ns)

    def serve():
        while True:
            active = server.receive()
            if active is None:
                return
            m = state["map"]
            if m is None or state["field"] is None:
                send(active.loan_slice_uninit(0), CostUpdateHeader(
                    schema_version=1, flags=SNAPSHOT, seq=state["cost_seq"]), None)
            else:
                send(active.loan_slice_uninit(m.w * m.h),
                     header(FULL | SNAPSHOT, 0, 0, m.w, m.h), field_cells(0, 0, m.w, m.h))
            snap_notifier.notify()

    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    g_inc = waitset.attach_notification(inc_listener)
    g_snap = waitset.attach_notification(snap_listener)
    waitset.attach_interval(iox2.Duration.from_millis(100))
    while True:
        attachments, result = waitset.wait_and_process_with_timeout(iox2.Duration.from_millis(100))
        if result in (iox2.WaitSetRunResult.TerminationRequest, iox2.WaitSetRunResult.Interrupt):
            return 0
        for att in attachments:
            if att.has_event_from(g_inc):
                inc_listener.try_wait()
            if att.has_event_from(g_snap):
                snap_listener.try_wait()
        while True:
            s = increments.receive()
            if s is None:
                break
            on_increment(s)
        serve()


if __name__ == "__main__":
    sys.exit(main())
