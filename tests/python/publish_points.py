#!/usr/bin/env python3
"""A live sensor driver in Python, written from docs/ipc.md §9 alone.

Publishes on `vctp/sensor/points` ([Point] + PointsHeader) one scan of a plane at
z = 0.5 m over 0 ≤ x, y < 4 m (4 returns per 0.2 m cell; surface 1 for x < 2,
surface 2 otherwise) seen from a sensor at (2, 2, 1.5) yawed by 90°, then one
sample with a NaN pose (which the mapper must drop). Waits for the mapper's
subscriber first. Prints one JSON line per sample sent.
"""

import argparse
import ctypes
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import iceoryx2_client as c  # noqa: E402  (PointsHeader, Point, open_event)

iox2 = c.iox2
SERVICE = "vctp/sensor/points"


def plane_in_sensor_frame(t, yaw):
    """The world points, moved into the sensor frame (inverse of the pose)."""
    pts = []
    s, co = math.sin(yaw), math.cos(yaw)
    for j in range(20):
        for i in range(20):
            cx, cy = (i + 0.5) * 0.2, (j + 0.5) * 0.2
            for dx, dy in ((-0.03, -0.03), (0.03, -0.03), (-0.03, 0.03), (0.03, 0.03)):
                wx, wy, wz = cx + dx, cy + dy, 0.5
                ddx, ddy, ddz = wx - t[0], wy - t[1], wz - t[2]
                label = 1 if cx < 2.0 else 2
                pts.append((co * ddx + s * ddy, -s * ddx + co * ddy, ddz, label))
    return pts


def publish(pub, notifier, header, pts):
    sample = pub.loan_slice_uninit(len(pts))
    ctypes.memmove(sample.user_header(), ctypes.byref(header), ctypes.sizeof(header))
    payload = sample.payload()
    for k, (x, y, z, label) in enumerate(pts):
        payload[k] = c.Point(x_m=x, y_m=y, z_m=z, label=label, reserved=0)
    sample.assume_init().send()
    notifier.notify()


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--prefix", required=True, help="iceoryx2 prefix of the pipeline")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the mapper")
    a = ap.parse_args()
    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(a.prefix)
    node = (iox2.NodeBuilder.new().name(iox2.NodeName.new("py_points"))
            .config(config).create(iox2.ServiceType.Ipc))
    # The settings of docs/ipc.md §9.
    svc = (node.service_builder(iox2.ServiceName.new(SERVICE))
           .publish_subscribe(iox2.Slice[c.Point]).user_header(c.PointsHeader)
           .enable_safe_overflow(True).history_size(0).subscriber_max_buffer_size(8)
           .max_publishers(1).max_subscribers(4).open_or_create())
    pub = (svc.publisher_builder().initial_max_slice_len(16384)
           .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo).create())
    notifier = (c.open_event(node, SERVICE).notifier_builder()
                .default_event_id(iox2.EventId.new(c.SAMPLE_EVENT)).create())
    deadline = time.monotonic() + a.timeout
    while svc.dynamic_config.number_of_subscribers < 1:
        if time.monotonic() > deadline:
            print(json.dumps({"type": "timeout"}), flush=True)
            return 1
        time.sleep(0.02)
    t, yaw = (2.0, 2.0, 1.5), math.pi / 2
    pts = plane_in_sensor_frame(t, yaw)
    good = c.PointsHeader(schema_version=1, seq=1, stamp_ns=1_000_000_000, sent_ns=c.monotonic_ns(),
                          point_count=len(pts), pose_x_m=t[0], pose_y_m=t[1], pose_z_m=t[2],
                          qz=math.sin(yaw / 2), qw=math.cos(yaw / 2))
    publish(pub, notifier, good, pts)
    print(json.dumps({"type": "sent", "seq": 1, "points": len(pts)}), flush=True)
    bad = c.PointsHeader.from_buffer_copy(good)
    bad.seq, bad.pose_x_m = 2, float("nan")
    publish(pub, notifier, bad, pts)
    print(json.dumps({"type": "sent", "seq": 2, "points": len(pts), "bad": True}), flush=True)
    time.sleep(1.0)  # keep the publisher's segment alive until the mapper has read
    return 0


if __name__ == "__main__":
    sys.exit(main())
