#!/usr/bin/env python3
"""Reads a glance MCAP recording with the PyPI `mcap` package (an independent reader) and
prints, as JSON, per topic: message count, schema name and encoding, message encoding,
channel metadata, whether log times never go backwards, whether every message is valid
JSON, the glance header sequence numbers' gaps, and the first and last publish times.

Usage: check_recording.py FILE.mcap
"""
import json
import sys

from mcap.reader import make_reader


def header_of(msg):
    if "glance" in msg and isinstance(msg["glance"], dict):
        return msg["glance"].get("header")
    return msg.get("header")


def main(path):
    topics = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            t = topics.setdefault(
                channel.topic,
                {
                    "count": 0,
                    "schema": schema.name if schema else None,
                    "schema_encoding": schema.encoding if schema else None,
                    "schema_is_json": False,
                    "message_encoding": channel.message_encoding,
                    "metadata": dict(channel.metadata),
                    "log_time_monotonic": True,
                    "all_json": True,
                    "seq_gaps": 0,
                    "first_publish_ns": None,
                    "last_publish_ns": None,
                    "last_log_ns": None,
                    "last_seq": None,
                },
            )
            if schema and t["count"] == 0:
                try:
                    s = json.loads(schema.data)
                    t["schema_is_json"] = isinstance(s, dict) and s.get("type") == "object"
                except ValueError:
                    t["schema_is_json"] = False
            t["count"] += 1
            if t["last_log_ns"] is not None and message.log_time < t["last_log_ns"]:
                t["log_time_monotonic"] = False
            t["last_log_ns"] = message.log_time
            if t["first_publish_ns"] is None:
                t["first_publish_ns"] = message.publish_time
            t["last_publish_ns"] = message.publish_time
            try:
                body = json.loads(message.data)
            except ValueError:
                t["all_json"] = False
                continue
            h = header_of(body)
            if h is not None:
                seq = h["seq"]
                if t["last_seq"] is not None and seq > t["last_seq"] + 1:
                    t["seq_gaps"] += seq - t["last_seq"] - 1
                t["last_seq"] = seq
                if h["stamp_ns"] != message.publish_time:
                    t["all_json"] = False
    stats = summary.statistics if summary else None
    out = {
        "topics": topics,
        "message_count": stats.message_count if stats else None,
        "chunk_compressions": sorted({c.compression for c in summary.chunk_indexes})
        if summary
        else [],
    }
    json.dump(out, sys.stdout, indent=1)


if __name__ == "__main__":
    main(sys.argv[1])
