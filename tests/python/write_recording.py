#!/usr/bin/env python3
"""Writes a VCTP increment recording with the PyPI `mcap` package, packing every
message with `struct` from the layout in docs/ipc.md and docs/recording.md only
(independent of the Rust code). Used by tests/tests/recording_interop.rs.

Usage: write_recording.py SPEC.json OUT.mcap [--compression zstd|lz4|none] [--data-crc]

SPEC.json: {"scenario": null | {"family": str, "variant": int, "start_x_m": float,
            "start_y_m": float, "start_psi_deg": float, "goal_x_m": float, "goal_y_m": float},
            "increments": [{"header": {<every header field by name>},
                            "cells": [[z_support_m, z_upper_m, confidence, surface, flags], ...]}]}
A null height is written as NaN.
"""
import argparse
import json
import math
import struct

from mcap.writer import CompressionType, Writer

TOPIC = "/vctp/map/increments"
SCHEMA_NAME = "vctp.MapIncrement.v1"
SCHEMA_ENCODING = "vctp.layout+json"
MESSAGE_ENCODING = "vctp.MapIncrement.v1"
SCENARIO = "vctp.scenario"

# docs/ipc.md: 88-byte header, little-endian, no padding.
HEADER = struct.Struct("<IIQQQQddfIIIIIII")
HEADER_FIELDS = [
    "schema_version", "flags", "seq", "stamp_ns", "sent_ns", "map_id",
    "origin_x_m", "origin_y_m", "resolution_m", "width", "height",
    "patch_i0", "patch_j0", "patch_w", "patch_h", "reserved",
]
# 16-byte cell: z_support_m f32, z_upper_m f32, confidence f32, surface u8, flags u8, reserved u16.
CELL = struct.Struct("<fffBBH")
assert HEADER.size == 88 and CELL.size == 16

SCHEMA_DATA = json.dumps({
    "name": SCHEMA_NAME,
    "byte_order": "little-endian",
    "header": {"size": HEADER.size, "format": HEADER.format, "fields": HEADER_FIELDS},
    "cell": {"size": CELL.size, "format": CELL.format,
             "fields": ["z_support_m", "z_upper_m", "confidence", "surface", "flags", "reserved"]},
}).encode()


def height(v):
    return math.nan if v is None else float(v)


def encode(increment):
    h = increment["header"]
    out = bytearray(HEADER.pack(*[h[name] for name in HEADER_FIELDS]))
    for z, zu, conf, surface, flags in increment["cells"]:
        out += CELL.pack(height(z), height(zu), float(conf), surface, flags, 0)
    return bytes(out)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("spec")
    p.add_argument("out")
    p.add_argument("--compression", choices=["zstd", "lz4", "none"], default="zstd")
    p.add_argument("--data-crc", action="store_true", help="also write the data section CRC")
    a = p.parse_args()
    with open(a.spec) as f:
        spec = json.load(f)
    compression = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                   "none": CompressionType.NONE}[a.compression]
    with open(a.out, "wb") as f:
        w = Writer(f, compression=compression, chunk_size=4096, enable_data_crcs=a.data_crc)
        w.start(profile="", library="vctp-tests write_recording.py")
        sid = w.register_schema(name=SCHEMA_NAME, encoding=SCHEMA_ENCODING, data=SCHEMA_DATA)
        cid = w.register_channel(topic=TOPIC, message_encoding=MESSAGE_ENCODING, schema_id=sid)
        s = spec.get("scenario")
        if s is not None:
            w.add_metadata(SCENARIO, {k: repr(v) if isinstance(v, float) else str(v)
                                      for k, v in s.items()})
        for k, inc in enumerate(spec["increments"]):
            t = inc["header"]["stamp_ns"]
            w.add_message(channel_id=cid, log_time=t, publish_time=t, sequence=k,
                          data=encode(inc))
        w.finish()


if __name__ == "__main__":
    main()
