#!/usr/bin/env python3
"""A Foxglove WebSocket client (protocol v1: it offers the subprotocols
`foxglove.websocket.v1` and `foxglove.sdk.v1`, the current name of the same protocol,
which is the only one the Foxglove SDK's server accepts), written from the
protocol's specification and independent of the Rust SDK: connects to the view that
`vctp demo --foxglove ADDR` serves, subscribes to every advertised channel, checks
each received message against the JSON schema the channel advertised (and that it is
the stored official schema), and prints one JSON summary line.

Exit code 0 when at least `--min-grids` foxglove.Grid and `--min-scenes`
foxglove.SceneUpdate messages arrived (all valid) before the timeout, else 1.

Protocol (v1): the server sends text frames {"op": "serverInfo"}, {"op": "advertise",
"channels": [{id, topic, encoding, schemaName, schema, schemaEncoding}]}; the client
answers {"op": "subscribe", "subscriptions": [{id, channelId}]}; messages arrive as
binary frames: u8 opcode 1, u32 LE subscription id, u64 LE log time (ns), payload.
"""

import argparse
import json
import os
import struct
import sys
import time

import jsonschema
from websockets.sync.client import connect

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]
OP_MESSAGE_DATA = 1


def stored_schemas(folder):
    out = {}
    for name in os.listdir(folder):
        if name.endswith(".json"):
            with open(os.path.join(folder, name), "rb") as f:
                data = f.read()
            out[json.loads(data)["title"]] = data
    return out


def connect_retrying(url, deadline):
    last = None
    while time.monotonic() < deadline:
        try:
            return connect(url, subprotocols=SUBPROTOCOLS, open_timeout=2, max_size=None)
        except Exception as e:  # refused until the stage listens
            last = e
            time.sleep(0.1)
    raise SystemExit(f"cannot connect to {url}: {last}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--schemas", required=True, help="folder of the stored official schemas")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--min-grids", type=int, default=1)
    ap.add_argument("--min-scenes", type=int, default=1)
    a = ap.parse_args()
    official = stored_schemas(a.schemas)
    deadline = time.monotonic() + a.timeout
    ws = connect_retrying(a.url, deadline)
    summary = {
        "subprotocol": ws.subprotocol,
        "server_name": None,
        "channels": {},
        "messages": {},
        "grids": 0,
        "scenes": 0,
        "errors": [],
    }
    by_sub = {}
    validators = {}
    next_sub = 1
    while time.monotonic() < deadline and (
        summary["grids"] < a.min_grids or summary["scenes"] < a.min_scenes
    ):
        try:
            frame = ws.recv(timeout=max(0.05, deadline - time.monotonic()))
        except TimeoutError:
            break
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "serverInfo":
                summary["server_name"] = msg.get("name")
            elif msg.get("op") == "advertise":
                subs = []
                for ch in msg["channels"]:
                    topic = ch["topic"]
                    summary["channels"][topic] = {
                        "encoding": ch["encoding"],
                        "schemaName": ch["schemaName"],
                        "schemaEncoding": ch.get("schemaEncoding"),
                    }
                    if ch["schemaName"] not in official:
                        summary["errors"].append(f"{topic}: unexpected schema {ch['schemaName']}")
                        continue
                    if ch["schema"].encode() != official[ch["schemaName"]]:
                        summary["errors"].append(f"{topic}: advertised schema differs from the stored one")
                    schema = json.loads(ch["schema"])
                    validators[topic] = jsonschema.Draft202012Validator(schema)
                    by_sub[next_sub] = (topic, ch["schemaName"])
                    subs.append({"id": next_sub, "channelId": ch["id"]})
                    next_sub += 1
                ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            continue
        if len(frame) < 13 or frame[0] != OP_MESSAGE_DATA:
            continue
        sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
        if sub_id not in by_sub:
            summary["errors"].append(f"message for unknown subscription {sub_id}")
            continue
        topic, schema_name = by_sub[sub_id]
        try:
            payload = json.loads(frame[13:])
        except ValueError as e:
            summary["errors"].append(f"{topic}: not JSON: {e}")
            continue
        for err in validators[topic].iter_errors(payload):
            summary["errors"].append(f"{topic}: {err.message} at {list(err.path)}")
        summary["messages"][topic] = summary["messages"].get(topic, 0) + 1
        if schema_name == "foxglove.Grid":
            summary["grids"] += 1
        elif schema_name == "foxglove.SceneUpdate":
            summary["scenes"] += 1
    ws.close()
    print(json.dumps(summary), flush=True)
    ok = (
        not summary["errors"]
        and summary["grids"] >= a.min_grids
        and summary["scenes"] >= a.min_scenes
    )
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
