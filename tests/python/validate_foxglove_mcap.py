#!/usr/bin/env python3
"""Validates the Foxglove messages of an MCAP recording made by `vctp … --record`
against the official JSON schemas stored in the repository (docs/foxglove-schemas/),
with the Python `mcap` reader and `jsonschema` (independent of the Rust code).

For every channel: schema encoding `jsonschema`, message encoding `json`, and the
schema record byte-identical to the stored file of that name. Every message is
validated twice: with the official schema, and with a strict copy of it in which
every object forbids properties the schema does not define (the official schemas
allow any, so a misspelt field would otherwise pass). Grids are also checked for
consistency: base64 data, row_stride = column_count · cell_stride, a whole number
of rows, fields inside the cell.

Prints one JSON summary line; exit code 1 when anything is wrong.
"""

import argparse
import base64
import copy
import json
import os
import sys

import jsonschema
from mcap.reader import make_reader

SIZES = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 8: 8}


def strict(schema):
    s = copy.deepcopy(schema)

    def walk(node):
        if isinstance(node, dict):
            if isinstance(node.get("properties"), dict):
                node["additionalProperties"] = False
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(s)
    return s


def grid_errors(g):
    errs = []
    try:
        data = base64.b64decode(g.get("data", ""), validate=True)
    except ValueError as e:
        return [f"data is not base64: {e}"]
    cols, cell, row = g.get("column_count", 0), g.get("cell_stride", 0), g.get("row_stride", 0)
    if cell <= 0 or row != cols * cell:
        errs.append(f"row_stride {row} != column_count {cols} * cell_stride {cell}")
    elif len(data) == 0 or len(data) % row != 0:
        errs.append(f"{len(data)} data bytes are not a whole number of {row}-byte rows")
    for f in g.get("fields", []):
        if f["offset"] + SIZES.get(f["type"], 0) > cell:
            errs.append(f"field {f['name']} does not fit in the {cell}-byte cell")
    return errs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mcap")
    ap.add_argument("--schemas", required=True)
    a = ap.parse_args()
    official = {}
    for name in os.listdir(a.schemas):
        if name.endswith(".json"):
            with open(os.path.join(a.schemas, name), "rb") as f:
                data = f.read()
            official[json.loads(data)["title"]] = data
    validators = {
        name: (
            jsonschema.Draft202012Validator(json.loads(data)),
            jsonschema.Draft202012Validator(strict(json.loads(data))),
        )
        for name, data in official.items()
    }
    summary = {"messages": {}, "schemas": {}, "errors": [], "last": {}}
    checked_channels = set()
    with open(a.mcap, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            topic = channel.topic
            if channel.id not in checked_channels:
                checked_channels.add(channel.id)
                summary["schemas"][topic] = schema.name if schema else None
                if schema is None or schema.name not in official:
                    summary["errors"].append(f"{topic}: no official schema ({schema and schema.name})")
                    continue
                if schema.encoding != "jsonschema" or channel.message_encoding != "json":
                    summary["errors"].append(
                        f"{topic}: encodings {schema.encoding}/{channel.message_encoding}"
                    )
                if schema.data != official[schema.name]:
                    summary["errors"].append(f"{topic}: schema record differs from the stored file")
            if schema is None or schema.name not in validators:
                continue
            try:
                msg = json.loads(message.data)
            except ValueError as e:
                summary["errors"].append(f"{topic}: not JSON: {e}")
                continue
            plain, strict_v = validators[schema.name]
            for err in plain.iter_errors(msg):
                summary["errors"].append(f"{topic}: {err.message} at {list(err.path)}")
            for err in strict_v.iter_errors(msg):
                summary["errors"].append(f"{topic} (strict): {err.message} at {list(err.path)}")
            if schema.name == "foxglove.Grid":
                summary["errors"].extend(f"{topic}: {e}" for e in grid_errors(msg))
            summary["messages"][topic] = summary["messages"].get(topic, 0) + 1
            summary["last"][topic] = msg
            if len(summary["errors"]) > 50:
                break
    # Keep the summary short: the last scene entities' metadata, not the grids.
    last = {}
    for topic, msg in summary["last"].items():
        if "entities" in msg:
            last[topic] = [
                {"id": e.get("id"), "metadata": {kv["key"]: kv["value"] for kv in e.get("metadata", [])},
                 "cubes": len(e.get("cubes", [])), "lines": len(e.get("lines", []))}
                for e in msg["entities"]
            ]
    summary["last"] = last
    print(json.dumps(summary), flush=True)
    sys.exit(1 if summary["errors"] else 0)


if __name__ == "__main__":
    main()
