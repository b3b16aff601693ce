#!/usr/bin/env python3
"""Reads a rosbag2 folder (or one .mcap file) with the `rosbags` library, as a user of the
suite's recordings would, and prints one JSON object on stdout.

    bag_check.py BAG [--odom-topic /odom]

The message types are registered from the bag's own `ros2msg` schemas only (an empty
typestore), so decoding proves the stored definitions match the bytes. Output:

    {"ok": true, "ros_distro": ..., "message_count": N,
     "start_ns": .., "end_ns": .., "log_monotonic": bool,
     "topics": {"/odom": {"type": .., "count": n, "count_meta": n, "qos": [..],
                "first_ns": .., "last_ns": .., "header_monotonic": bool|null,
                "first_stamp_s": .., "last_stamp_s": ..}},
     "odom": {"x0": .., "x1": .., "distance_m": ..,  "samples": n}}

or {"ok": false, "error": "<exception type>: <message>"} when rosbags cannot open the bag.
Used by the Rust tests (tests/system/tests/, nodes/ros_nodes/bag_recorder/tests/), which run
it with the venv that tests/python/setup.sh makes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("bag")
    ap.add_argument("--odom-topic", default="/odom")
    args = ap.parse_args()

    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    try:
        reader = Reader(Path(args.bag))
        reader.open()
    except Exception as e:  # rosbags raises its own ReaderError on a damaged bag
        print(json.dumps({"ok": False, "error": f"{type(e).__name__}: {e}"}))
        return 0

    typestore = get_typestore(Stores.EMPTY)
    types = {}
    for c in reader.connections:
        if c.msgdef.data:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
    typestore.register(types)

    topics = {}
    for c in reader.connections:
        topics[c.topic] = {
            "type": c.msgtype,
            "count": 0,
            "count_meta": c.msgcount,
            "qos": [
                {"reliability": q.reliability.name.lower(), "durability": q.durability.name.lower()}
                for q in getattr(c.ext, "offered_qos_profiles", [])
            ],
            "first_ns": None,
            "last_ns": None,
            "header_monotonic": None,
            "first_stamp_s": None,
            "last_stamp_s": None,
        }

    log_monotonic = True
    last_t = None
    odom = {"x0": None, "x1": None, "samples": 0}
    for conn, t, raw in reader.messages():
        if last_t is not None and t < last_t:
            log_monotonic = False
        last_t = t
        msg = typestore.deserialize_cdr(raw, conn.msgtype)
        d = topics[conn.topic]
        d["count"] += 1
        if d["first_ns"] is None:
            d["first_ns"] = t
        d["last_ns"] = t
        header = getattr(msg, "header", None)
        if header is not None:
            s = header.stamp.sec + header.stamp.nanosec * 1e-9
            if d["last_stamp_s"] is None:
                d["first_stamp_s"] = s
                d["header_monotonic"] = True
            elif s < d["last_stamp_s"]:
                d["header_monotonic"] = False
            d["last_stamp_s"] = s
        if conn.topic == args.odom_topic:
            x = msg.pose.pose.position.x
            if odom["x0"] is None:
                odom["x0"] = x
            odom["x1"] = x
            odom["samples"] += 1

    odom["distance_m"] = (
        None if odom["x0"] is None else odom["x1"] - odom["x0"]
    )
    print(
        json.dumps(
            {
                "ok": True,
                "ros_distro": reader.ros_distro,
                "message_count": reader.message_count,
                "start_ns": reader.start_time,
                "end_ns": reader.end_time,
                "log_monotonic": log_monotonic,
                "topics": topics,
                "odom": odom,
            }
        )
    )
    reader.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
