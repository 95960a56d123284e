#!/usr/bin/env python3
"""Opens a VCTP increment recording with the PyPI `mcap` reader, checks the channel
and schema, decodes the first increment with `struct` per docs/ipc.md and prints
JSON: channel/schema strings, message count, scenario metadata, the first message's
header fields and cells (NaN heights as null). Used by tests/tests/recording_interop.rs.

Usage: read_first_message.py FILE.mcap
"""
import json
import math
import struct
import sys

from mcap.reader import make_reader

TOPIC = "/vctp/map/increments"
HEADER = struct.Struct("<IIQQQQddfIIIIIII")
HEADER_FIELDS = [
    "schema_version", "flags", "seq", "stamp_ns", "sent_ns", "map_id",
    "origin_x_m", "origin_y_m", "resolution_m", "width", "height",
    "patch_i0", "patch_j0", "patch_w", "patch_h", "reserved",
]
CELL = struct.Struct("<fffBBH")


def nan_to_none(v):
    return None if math.isnan(v) else v


def main():
    with open(sys.argv[1], "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        channels = [c for c in summary.channels.values() if c.topic == TOPIC]
        if len(channels) != 1:
            sys.exit(f"expected one channel {TOPIC}, found {len(channels)}")
        channel = channels[0]
        schema = summary.schemas.get(channel.schema_id)
        if schema is None:
            sys.exit(f"channel {TOPIC} has no schema")
        scenario = {m.name: dict(m.metadata) for m in reader.iter_metadata()}.get("vctp.scenario")
        first = None
        count = 0
        for _schema, _channel, message in reader.iter_messages(topics=[TOPIC]):
            if first is None:
                first = message
            count += 1
        if first is None:
            sys.exit("no increment messages")
    data = first.data
    header = dict(zip(HEADER_FIELDS, HEADER.unpack_from(data, 0)))
    n = header["patch_w"] * header["patch_h"]
    if len(data) != HEADER.size + n * CELL.size:
        sys.exit(f"message is {len(data)} bytes, patch needs {HEADER.size + n * CELL.size}")
    cells = []
    for k in range(n):
        z, zu, conf, surface, flags, _ = CELL.unpack_from(data, HEADER.size + k * CELL.size)
        cells.append([nan_to_none(z), nan_to_none(zu), conf, surface, flags])
    print(json.dumps({
        "topic": channel.topic,
        "message_encoding": channel.message_encoding,
        "schema_name": schema.name,
        "schema_encoding": schema.encoding,
        "schema_data_len": len(schema.data),
        "message_count": count,
        "log_time": first.log_time,
        "scenario": scenario,
        "header": header,
        "cells": cells,
    }))


if __name__ == "__main__":
    main()
