#!/usr/bin/env python3
"""Writes a ROS 2 MCAP bag with the PyPI `rosbags` package (its own CDR serializer
and MCAP storage plugin, independent of the Rust code): a lidar on a moving vehicle
observing a known world, plus the same world points in the map frame as JSON, so a
test can check that the bag gives the same map as the points fed directly.

Usage: write_ros2_bag.py BAG_DIR WORLD.json

BAG_DIR is created (it must not exist) and holds `<name>.mcap` + metadata.yaml.

The world (map frame, metres): a tilted ground plane z = 1 + 0.05 x over
x in [0, 20), y in [0, 10); a box over x in [8, 10), y in [4, 6) whose top is 0.8 m
above the plane. Labels (field `label`): 1 where x < 5, 2 elsewhere; box points 3.

tf tree: map -> odom (/tf_static), odom -> base_link (/tf, 20 Hz, the vehicle
drives along x while its heading and lateral position oscillate), base_link ->
lidar (/tf_static, rotated). Scans are stamped between tf samples, so the reader has
to interpolate (lerp translation, slerp rotation, as tf2 does): this script computes
the sensor pose the same way and writes each world point in the lidar frame.

Scan layouts vary on purpose (the reader must follow each message's `fields`):
 - k % 3 == 0: x, y, z float32 at 0, 4, 8, label uint8 at 12, point_step 16, LE;
 - k % 3 == 1: label uint16 at 0, z, y, x float32 at 4, 8, 12, intensity at 16,
   point_step 24, big-endian data (is_bigendian) inside big-endian CDR;
 - k % 3 == 2: x, y, z float64 at 0, 8, 16, label uint32 at 24, point_step 32,
   organised height 2 with 8 padding bytes at the end of each row.
Some points are NaN (dropped by the reader, counted, not in WORLD.json); one scan is
in a frame that is not in the tree (dropped with a warning, not in WORLD.json).

WORLD.json: {"scans": [{"stamp_ns": int, "points": [[x, y, z, label], ...]}],
             "nan_points": int, "dropped_scans": int, "scans_written": int,
             "mcap": path}
"""
import json
import math
import struct
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

T0_NS = 1_700_000_000_000_000_000
TF_PERIOD_NS = 50_000_000
SCAN_PERIOD_NS = 100_000_000
SCANS = 12
RES = 0.2
RANGE_M = 6.0

store = get_typestore(Stores.ROS2_HUMBLE)
Header = store.types["std_msgs/msg/Header"]
Time = store.types["builtin_interfaces/msg/Time"]
PointField = store.types["sensor_msgs/msg/PointField"]
PointCloud2 = store.types["sensor_msgs/msg/PointCloud2"]
TFMessage = store.types["tf2_msgs/msg/TFMessage"]
TransformStamped = store.types["geometry_msgs/msg/TransformStamped"]
Transform = store.types["geometry_msgs/msg/Transform"]
Vector3 = store.types["geometry_msgs/msg/Vector3"]
Quaternion = store.types["geometry_msgs/msg/Quaternion"]

INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = range(1, 9)


def stamp(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def quat_rpy(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,  # w
        sr * cp * cy - cr * sp * sy,  # x
        cr * sp * cy + sr * cp * sy,  # y
        cr * cp * sy - sr * sp * cy,  # z
    ])


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_matrix(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def slerp(a, b, s):
    d = float(np.dot(a, b))
    if d < 0:
        b, d = -b, -d
    if d > 1.0 - 1e-12:
        q = a + s * (b - a)
        return q / np.linalg.norm(q)
    theta = math.acos(d)
    return (math.sin((1 - s) * theta) * a + math.sin(s * theta) * b) / math.sin(theta)


# A transform is (t, q): p_parent = R(q) p_child + t.
def compose(a, b):
    ta, qa = a
    tb, qb = b
    return (ta + quat_matrix(qa) @ tb, quat_mul(qa, qb))


MAP_ODOM = (np.array([1.0, -0.5, 0.1]), quat_rpy(0.0, 0.0, math.radians(4.0)))
BASE_LIDAR = (np.array([0.4, 0.0, 1.6]), quat_rpy(math.radians(3.0), math.radians(-8.0), math.radians(90.0)))


def odom_base(ns):
    """The vehicle's sampled pose in odom at a tf sample time."""
    s = (ns - T0_NS) / 1e9
    x = 1.0 + 1.2 * s
    y = 4.8 + 0.6 * math.sin(0.9 * s)
    yaw = 0.3 * math.sin(0.7 * s)
    return (np.array([x, y, 0.0]), quat_rpy(0.0, 0.02 * math.sin(s), yaw))


TF_TIMES = [T0_NS - TF_PERIOD_NS + i * TF_PERIOD_NS for i in range(2 * SCANS + 4)]


def odom_base_interp(ns):
    """tf2's interpolation between the two samples bracketing `ns`."""
    for a, b in zip(TF_TIMES, TF_TIMES[1:]):
        if a <= ns <= b:
            s = (ns - a) / (b - a)
            ta, qa = odom_base(a)
            tb, qb = odom_base(b)
            return (ta + s * (tb - ta), slerp(qa, qb, s))
    raise ValueError("outside the tf samples")


def world_z(x, y):
    ground = 1.0 + 0.05 * x
    if 8.0 <= x < 10.0 and 4.0 <= y < 6.0:
        return ground + 0.8, 3
    return ground, 1 if x < 5.0 else 2


def world_points(sensor_xy, k):
    """Points of the world within RANGE_M of the sensor: two per cell, well inside
    the cell (never near a cell edge); box edge cells also see the box's foot."""
    rng = np.random.default_rng(1000 + k)
    pts = []
    cx, cy = sensor_xy
    for i in range(int(20 / RES)):
        for j in range(int(10 / RES)):
            x0, y0 = (i + 0.5) * RES, (j + 0.5) * RES
            if math.hypot(x0 - cx, y0 - cy) > RANGE_M:
                continue
            for _ in range(2):
                x = x0 + rng.uniform(-0.3, 0.3) * RES
                y = y0 + rng.uniform(-0.3, 0.3) * RES
                z, label = world_z(x, y)
                pts.append((x, y, z, label))
            on_box = 8.0 <= x0 < 10.0 and 4.0 <= y0 < 6.0
            edge = on_box and (x0 < 8.0 + RES or x0 > 10.0 - RES or y0 < 4.0 + RES or y0 > 6.0 - RES)
            if edge:
                pts.append((x0, y0, 1.0 + 0.05 * x0, 3))
    return pts


def cloud(k, ns, frame, sensor_pts):
    """A PointCloud2 in layout k % 3 (see the module docs), plus NaN points."""
    layout = k % 3
    nan = [(math.nan, 0.0, 0.0, 1), (1.0, math.nan, 2.0, 2)] if k % 2 == 0 else []
    rows = list(sensor_pts) + nan
    if layout == 0:
        fields = [PointField(name="x", offset=0, datatype=FLOAT32, count=1),
                  PointField(name="y", offset=4, datatype=FLOAT32, count=1),
                  PointField(name="z", offset=8, datatype=FLOAT32, count=1),
                  PointField(name="label", offset=12, datatype=UINT8, count=1)]
        rec = struct.Struct("<fffB3x")
        data = b"".join(rec.pack(x, y, z, lab) for x, y, z, lab in rows)
        height, width, step, row_step, big = 1, len(rows), 16, 16 * len(rows), False
    elif layout == 1:
        fields = [PointField(name="label", offset=0, datatype=UINT16, count=1),
                  PointField(name="z", offset=4, datatype=FLOAT32, count=1),
                  PointField(name="y", offset=8, datatype=FLOAT32, count=1),
                  PointField(name="x", offset=12, datatype=FLOAT32, count=1),
                  PointField(name="intensity", offset=16, datatype=FLOAT32, count=1)]
        rec = struct.Struct(">H2xffff4x")
        data = b"".join(rec.pack(lab, z, y, x, 7.0) for x, y, z, lab in rows)
        height, width, step, row_step, big = 1, len(rows), 24, 24 * len(rows), True
    else:
        if len(rows) % 2:
            rows.append((math.nan, math.nan, math.nan, 0))
        fields = [PointField(name="x", offset=0, datatype=FLOAT64, count=1),
                  PointField(name="y", offset=8, datatype=FLOAT64, count=1),
                  PointField(name="z", offset=16, datatype=FLOAT64, count=1),
                  PointField(name="label", offset=24, datatype=UINT32, count=1)]
        rec = struct.Struct("<dddI4x")
        width = len(rows) // 2
        row_step = 32 * width + 8
        data = b"".join(
            b"".join(rec.pack(*r) for r in rows[h * width:(h + 1) * width]) + b"\xee" * 8
            for h in range(2))
        height, step, big = 2, 32, False
    msg = PointCloud2(
        header=Header(stamp=stamp(ns), frame_id=frame),
        height=height, width=width, fields=fields, is_bigendian=big,
        point_step=step, row_step=row_step,
        data=np.frombuffer(data, dtype=np.uint8), is_dense=False)
    nan_count = sum(1 for r in rows if any(math.isnan(v) for v in r[:3]))
    return msg, (not big), nan_count


def tf_msg(parent, child, ns, tq):
    t, q = tq
    return TransformStamped(
        header=Header(stamp=stamp(ns), frame_id=parent), child_frame_id=child,
        transform=Transform(translation=Vector3(x=t[0], y=t[1], z=t[2]),
                            rotation=Quaternion(x=q[1], y=q[2], z=q[3], w=q[0])))


def main():
    bag_dir, world_path = Path(sys.argv[1]), Path(sys.argv[2])
    scans, nan_points, dropped = [], 0, 0
    with Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c_static = w.add_connection("/tf_static", TFMessage.__msgtype__, typestore=store)
        c_tf = w.add_connection("/tf", TFMessage.__msgtype__, typestore=store)
        c_pts = w.add_connection("/points", PointCloud2.__msgtype__, typestore=store)
        statics = TFMessage(transforms=[tf_msg("map", "odom", T0_NS, MAP_ODOM),
                                        tf_msg("base_link", "lidar", T0_NS, BASE_LIDAR)])
        w.write(c_static, T0_NS - TF_PERIOD_NS, store.serialize_cdr(statics, TFMessage.__msgtype__))
        events = [(ns, "tf", None) for ns in TF_TIMES]
        events += [(T0_NS + k * SCAN_PERIOD_NS + 37_000_000, "scan", k) for k in range(SCANS)]
        for ns, kind, k in sorted(events, key=lambda e: (e[0], e[1])):
            if kind == "tf":
                m = TFMessage(transforms=[tf_msg("odom", "base_link", ns, odom_base(ns))])
                w.write(c_tf, ns, store.serialize_cdr(m, TFMessage.__msgtype__))
                continue
            map_lidar = compose(compose(MAP_ODOM, odom_base_interp(ns)), BASE_LIDAR)
            t, q = map_lidar
            r = quat_matrix(q)
            pts = world_points((t[0], t[1]), k)
            sensor = [tuple(r.T @ (np.array(p[:3]) - t)) + (p[3],) for p in pts]
            frame = "lidar" if k != 5 else "camera_unknown"
            msg, little, nans = cloud(k, ns, frame, sensor)
            raw = store.serialize_cdr(msg, PointCloud2.__msgtype__, little_endian=little)
            w.write(c_pts, ns, raw)
            if frame != "lidar":
                dropped += 1
                continue
            nan_points += nans
            scans.append({"stamp_ns": ns, "points": [list(p) for p in pts]})
        mcap = bag_dir / f"{bag_dir.name}.mcap"
    world_path.write_text(json.dumps({
        "scans": scans, "nan_points": nan_points, "dropped_scans": dropped,
        "scans_written": SCANS, "mcap": str(mcap)}))
    print(json.dumps({"mcap": str(mcap), "scans": len(scans)}))


if __name__ == "__main__":
    main()
