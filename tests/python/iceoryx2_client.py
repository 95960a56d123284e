#!/usr/bin/env python3
"""A VCTP pipeline client in Python, written from docs/ipc.md alone.

Publishes one goal on `vctp/plan/goals` (fixed-size GoalRequest, no user header)
and subscribes to `vctp/plan/routes` ([RouteSample] + RouteHeader), printing every
received route message as one JSON line on stdout. With `--pose X,Y,PSI_DEG` it also
publishes that vehicle pose on `vctp/vehicle/pose` (fixed-size VehiclePose, docs/ipc.md
§4.9) at 20 Hz while it waits, so plannerd plans repairs from it and reports `arrived`
when it lies within the goal tolerance. Exits 0 after it received a
message answering its goal with event `--until` (default: any event that carries a
route: planned, retained or repaired), or 1 on timeout.

Requires the PyPI package `iceoryx2==0.10.0` (pip install -r tests/python/requirements.txt).

Note (iceoryx2 issue #1533): in 0.10 `sample.payload().len()` is a byte count for
slices; the element count is read from `sample.header.number_of_elements`.
"""

import argparse
import ctypes
import json
import sys
import time

try:
    import iceoryx2 as iox2
except ImportError:  # pragma: no cover - reported to the test
    print("iceoryx2 python package missing: pip install -r tests/python/requirements.txt", file=sys.stderr)
    sys.exit(2)


# The common header prefix (docs/ipc.md §3; `ipc_types::header` in Rust), once:
# bytes 0-31 of every header, and bytes 0-67 of the three stream headers.
STAMP_FIELDS = [
    ("schema_version", ctypes.c_uint32),
    ("flags", ctypes.c_uint32),
    ("seq", ctypes.c_uint64),
    ("stamp_ns", ctypes.c_uint64),
    ("sent_ns", ctypes.c_uint64),
]
GRID_PREFIX_FIELDS = STAMP_FIELDS + [
    ("map_id", ctypes.c_uint64),
    ("origin_x_m", ctypes.c_double),
    ("origin_y_m", ctypes.c_double),
    ("resolution_m", ctypes.c_float),
    ("width", ctypes.c_uint32),
    ("height", ctypes.c_uint32),
]


class GoalRequest(ctypes.Structure):
    """docs/ipc.md §4.7, 88 bytes."""

    _fields_ = STAMP_FIELDS + [
        ("map_id", ctypes.c_uint64),
        ("goal_id", ctypes.c_uint64),
        ("start_x_m", ctypes.c_double),
        ("start_y_m", ctypes.c_double),
        ("start_psi_rad", ctypes.c_double),
        ("goal_x_m", ctypes.c_double),
        ("goal_y_m", ctypes.c_double),
    ]

    @staticmethod
    def type_name():
        return "vctp.GoalRequest.v1"


class VehiclePose(ctypes.Structure):
    """docs/ipc.md §4.9, 80 bytes."""

    _fields_ = STAMP_FIELDS + [
        ("map_id", ctypes.c_uint64),
        ("x_m", ctypes.c_double),
        ("y_m", ctypes.c_double),
        ("psi_rad", ctypes.c_double),
        ("speed_mps", ctypes.c_float),
        ("direction", ctypes.c_int8),
        ("quality", ctypes.c_uint8),
        ("reserved", ctypes.c_uint16),
        ("sigma_xy_m", ctypes.c_float),
        ("sigma_psi_rad", ctypes.c_float),
    ]

    @staticmethod
    def type_name():
        return "vctp.VehiclePose.v1"


class RouteHeader(ctypes.Structure):
    """docs/ipc.md §4.5, 216 bytes."""

    _fields_ = GRID_PREFIX_FIELDS + [
        ("event", ctypes.c_uint32),
        ("outcome", ctypes.c_uint32),
        ("gear_changes", ctypes.c_uint32),
        ("goal_id", ctypes.c_uint64),
        ("map_seq", ctypes.c_uint64),
        ("cost_seq", ctypes.c_uint64),
        ("source_sent_ns", ctypes.c_uint64),
        ("plan_ns", ctypes.c_uint64),
        ("expansions_grid", ctypes.c_uint64),
        ("expansions_lattice", ctypes.c_uint64),
        ("length_m", ctypes.c_double),
        ("t_known", ctypes.c_double),
        ("f_bar", ctypes.c_double),
        ("c_s", ctypes.c_double),
        ("c_z", ctypes.c_double),
        ("u_bar", ctypes.c_double),
        ("g_bar", ctypes.c_double),
        ("q", ctypes.c_double),
        ("j", ctypes.c_double),
        ("violations", ctypes.c_uint32),
        ("sample_count", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return "vctp.RouteHeader.v1"


class RouteSample(ctypes.Structure):
    """docs/ipc.md §4.6, 40 bytes."""

    _fields_ = [
        ("x_m", ctypes.c_double),
        ("y_m", ctypes.c_double),
        ("s_m", ctypes.c_double),
        ("psi_rad", ctypes.c_float),
        ("v_mps", ctypes.c_float),
        ("kappa_1pm", ctypes.c_float),
        ("dir", ctypes.c_int8),
        ("reserved", ctypes.c_uint8 * 3),
    ]

    @staticmethod
    def type_name():
        return "vctp.RouteSample.v1"


class PointsHeader(ctypes.Structure):
    """docs/ipc.md §9.1, 96 bytes (user header of vctp/sensor/points)."""

    _fields_ = STAMP_FIELDS + [
        ("point_count", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("pose_x_m", ctypes.c_double),
        ("pose_y_m", ctypes.c_double),
        ("pose_z_m", ctypes.c_double),
        ("qx", ctypes.c_double),
        ("qy", ctypes.c_double),
        ("qz", ctypes.c_double),
        ("qw", ctypes.c_double),
    ]

    @staticmethod
    def type_name():
        return "vctp.PointsHeader.v1"


class Point(ctypes.Structure):
    """docs/ipc.md §9.2, 16 bytes (payload element of vctp/sensor/points)."""

    _fields_ = [
        ("x_m", ctypes.c_float),
        ("y_m", ctypes.c_float),
        ("z_m", ctypes.c_float),
        ("label", ctypes.c_uint16),
        ("reserved", ctypes.c_uint16),
    ]

    @staticmethod
    def type_name():
        return "vctp.Point.v1"


assert ctypes.sizeof(GoalRequest) == 88
assert ctypes.sizeof(VehiclePose) == 80
assert ctypes.sizeof(PointsHeader) == 96
assert PointsHeader.qw.offset == 88 and PointsHeader.pose_x_m.offset == 40
assert ctypes.sizeof(Point) == 16 and Point.label.offset == 12
assert ctypes.sizeof(RouteHeader) == 216 and RouteHeader.event.offset == 68
assert ctypes.sizeof(RouteSample) == 40

EVENTS = {1: "planned", 2: "retained", 3: "withdrawn", 4: "repaired", 5: "no_continuation", 6: "failed",
          7: "arrived"}
OUTCOMES = {1: "reached", 2: "partial", 3: "no_route", 4: "start_inadmissible",
            5: "goal_outside_map", 6: "budget_exhausted", 7: "cancelled"}
# RouteHeader.flags (docs/ipc.md §4.5): bit 0 provisional route; bits 1-3 the
# failure cause; bits 8-15 the blocking `reasons`; 16 unknown support; 17 map edge.
ROUTE_FLAGS = {"unknown_support": 1 << 0, "start_enclosed": 1 << 1, "goal_enclosed": 1 << 2,
               "manoeuvre": 1 << 3, "blocked_unknown": 1 << 16, "blocked_map_edge": 1 << 17}
REASONS = {"pitch": 1, "roll": 2, "residual": 4, "departure": 8, "clearance": 16, "outside": 32}


class Counter(ctypes.Structure):
    """docs/ipc.md §4.10, one entry, 32 bytes."""

    _fields_ = [("name", ctypes.c_char * 24), ("value", ctypes.c_uint64)]


class StageCounters(ctypes.Structure):
    """docs/ipc.md §4.10, 1096 bytes (fixed payload on vctp/stage/counters)."""

    _fields_ = STAMP_FIELDS + [
        ("stage", ctypes.c_char * 32),
        ("pid", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("counters", Counter * 32),
    ]

    @staticmethod
    def type_name():
        return "vctp.StageCounters.v1"


COUNTER_NAME_CHARS = set(b"abcdefghijklmnopqrstuvwxyz0123456789_")


def counters_record(c):
    """A received StageCounters as a JSON-able dict, or None if it fails §4.10's checks."""
    if c.schema_version != 1 or c.flags & ~1 or c.count > 32:
        return None
    values = {}
    for k in range(c.count):
        name = bytes(c.counters[k].name)  # c_char arrays stop at the first NUL
        if not name or not set(name) <= COUNTER_NAME_CHARS:
            return None
        values[name.decode()] = c.counters[k].value
    return {"type": "counters", "stage": bytes(c.stage).decode("utf-8", "replace"),
            "pid": c.pid, "seq": c.seq, "final": bool(c.flags & 1), "values": values}


def route_flag_names(flags):
    names = [k for k, b in ROUTE_FLAGS.items() if flags & b]
    blocked = (flags >> 8) & 0xFF
    return names + ["blocked_" + k for k, b in REASONS.items() if blocked & b]


SAMPLE_EVENT = 1
# CostUpdateHeader.flags (docs/ipc.md §4.3); SNAPSHOT_DUE: header only, fetch
# vctp/cost/snapshot (costd resynced).
COST_FLAGS = {"full": 1, "reset": 2, "resync": 4, "snapshot": 8, "snapshot_due": 16}


def open_event(node, name):
    """The same-named event service, with the settings of docs/ipc.md §2.1."""
    return (node.service_builder(iox2.ServiceName.new(name)).event()
            .event_id_max_value(15).max_notifiers(32).max_listeners(32)
            .notifier_dead_event(iox2.EventId.new(3))
            .notifier_created_event(iox2.EventId.new(4))
            .notifier_dropped_event(iox2.EventId.new(5))
            .open_or_create())


def monotonic_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--prefix", required=True, help="iceoryx2 prefix of the pipeline")
    ap.add_argument("--goal-id", type=int, default=7)
    ap.add_argument("--start", required=True, help="X,Y,PSI_DEG")
    ap.add_argument("--goal", required=True, help="X,Y")
    ap.add_argument("--pose", default=None,
                    help="X,Y,PSI_DEG: publish this vehicle pose at 20 Hz on vctp/vehicle/pose")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds")
    ap.add_argument("--until", default="route",
                    help="event name to wait for, or 'route' for any event carrying a route")
    ap.add_argument("--min-counter-stages", type=int, default=0,
                    help="also wait until counters (vctp/stage/counters) of this many stages arrived")
    a = ap.parse_args()
    sx, sy, spsi = (float(v) for v in a.start.split(","))
    gx, gy = (float(v) for v in a.goal.split(","))

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(a.prefix)
    node = (iox2.NodeBuilder.new().name(iox2.NodeName.new("py_client"))
            .config(config).create(iox2.ServiceType.Ipc))

    routes_svc = (node.service_builder(iox2.ServiceName.new("vctp/plan/routes"))
                  .publish_subscribe(iox2.Slice[RouteSample]).user_header(RouteHeader)
                  .enable_safe_overflow(True).history_size(1).subscriber_max_buffer_size(32)
                  .max_publishers(1).max_subscribers(8)
                  .open_or_create())
    subscriber = routes_svc.subscriber_builder().buffer_size(32).create()
    listener = open_event(node, "vctp/plan/routes").listener_builder().create()

    goals_svc = (node.service_builder(iox2.ServiceName.new("vctp/plan/goals"))
                 .publish_subscribe(GoalRequest)
                 .enable_safe_overflow(True).history_size(1).subscriber_max_buffer_size(16)
                 .max_publishers(8).max_subscribers(8)
                 .open_or_create())
    publisher = goals_svc.publisher_builder().create()
    notifier = (open_event(node, "vctp/plan/goals").notifier_builder()
                .default_event_id(iox2.EventId.new(SAMPLE_EVENT)).create())

    counters_svc = (node.service_builder(iox2.ServiceName.new("vctp/stage/counters"))
                    .publish_subscribe(StageCounters)
                    .enable_safe_overflow(True).history_size(1).subscriber_max_buffer_size(32)
                    .max_publishers(16).max_subscribers(8)
                    .open_or_create())
    counters_sub = counters_svc.subscriber_builder().buffer_size(32).create()
    counter_stages = set()
    answered = False

    pose_pub = pose_notifier = None
    pose_seq = 0
    if a.pose is not None:
        px, py, ppsi = (float(v) for v in a.pose.split(","))
        pose_svc = (node.service_builder(iox2.ServiceName.new("vctp/vehicle/pose"))
                    .publish_subscribe(VehiclePose)
                    .enable_safe_overflow(True).history_size(1).subscriber_max_buffer_size(16)
                    .max_publishers(4).max_subscribers(8)
                    .open_or_create())
        pose_pub = pose_svc.publisher_builder().create()
        pose_notifier = (open_event(node, "vctp/vehicle/pose").notifier_builder()
                         .default_event_id(iox2.EventId.new(SAMPLE_EVENT)).create())

    def send_pose():
        nonlocal pose_seq
        if pose_pub is None:
            return
        pose_seq += 1
        p = VehiclePose(schema_version=1, flags=0, seq=pose_seq, stamp_ns=0,
                        sent_ns=monotonic_ns(), map_id=0, x_m=px, y_m=py,
                        psi_rad=ppsi * 3.141592653589793 / 180.0, speed_mps=0.0,
                        direction=0, quality=2, reserved=0, sigma_xy_m=0.05,
                        sigma_psi_rad=0.01)
        ps = pose_pub.loan_uninit().write_payload(p)
        ps.send()
        pose_notifier.notify()

    send_pose()
    sample = publisher.loan_uninit()
    goal = GoalRequest(schema_version=1, flags=0, seq=1, stamp_ns=0, sent_ns=monotonic_ns(),
                       map_id=0, goal_id=a.goal_id, start_x_m=sx, start_y_m=sy,
                       start_psi_rad=spsi * 3.141592653589793 / 180.0, goal_x_m=gx, goal_y_m=gy)
    sample = sample.write_payload(goal)
    sample.send()
    notifier.notify()
    print(json.dumps({"type": "goal_sent", "goal_id": a.goal_id}), flush=True)

    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    guard = waitset.attach_notification(listener)
    tick = waitset.attach_interval(iox2.Duration.from_millis(50))
    deadline = time.monotonic() + a.timeout
    while time.monotonic() < deadline:
        attachments, _result = waitset.wait_and_process_with_timeout(iox2.Duration.from_millis(50))
        for att in attachments:
            if att.has_event_from(guard):
                listener.try_wait()
        # The goal stays in the service history: late-joining plannerd gets it here.
        publisher.update_connections()
        send_pose()
        while True:
            cs = counters_sub.receive()
            if cs is None:
                break
            rec = counters_record(cs.payload().contents)
            if rec is None:
                print(json.dumps({"type": "counters_refused"}), flush=True)
                continue
            counter_stages.add(rec["stage"])
            print(json.dumps(rec), flush=True)
        if answered and len(counter_stages) >= a.min_counter_stages:
            return 0
        while True:
            s = subscriber.receive()
            if s is None:
                break
            n = s.header.number_of_elements  # not payload().len(): issue #1533
            h = s.user_header().contents
            samples = iox2.Slice(s.payload().as_ptr(), n, RouteSample, owner=s)
            pts = [(samples[k].x_m, samples[k].y_m) for k in range(min(n, h.sample_count))]
            ev = EVENTS.get(h.event, "unknown")
            rec = {
                "type": "route", "seq": h.seq, "goal_id": h.goal_id, "event": ev,
                "outcome": OUTCOMES.get(h.outcome, "unknown"), "map_seq": h.map_seq,
                "cost_seq": h.cost_seq, "length_m": h.length_m, "sample_count": h.sample_count,
                "elements": n, "first": pts[0] if pts else None, "last": pts[-1] if pts else None,
                "latency_ms": (monotonic_ns() - h.sent_ns) / 1e6,
                "flags": route_flag_names(h.flags),
            }
            print(json.dumps(rec), flush=True)
            done = (ev in ("planned", "retained", "repaired")) if a.until == "route" else ev == a.until
            if done and h.goal_id == a.goal_id:
                answered = True
        if answered and len(counter_stages) >= a.min_counter_stages:
            return 0
    print(json.dumps({"type": "timeout", "seconds": a.timeout}), flush=True)
    return 1


if __name__ == "__main__":
    sys.exit(main())
