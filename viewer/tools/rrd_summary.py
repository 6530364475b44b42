#!/usr/bin/env python3
"""Summarise an .rrd recording with Rerun's own reader (the pinned rerun-sdk), as JSON.

    python3 viewer/tools/rrd_summary.py FILE.rrd

Prints {"recordings": [...], "blueprints": N, "entities": {PATH: {...}}} where each entity has
its row count, component columns, the time of every row on each timeline, and the values of
its scalars, state changes and text logs. The end-to-end tests compare this with the run's own
trace; it is also a quick way to see what a recording holds.
"""

import json
import os
import sys

os.environ.setdefault("RERUN_ANALYTICS", "false")
# The reader warns about every entity whose `step` restarts (one execution per episode).
os.environ.setdefault("RUST_LOG", "error")

try:
    import rerun as rr
except ImportError:
    sys.exit("rrd_summary: the rerun-sdk Python package is missing; run ./setup "
             "(pip install -r viewer/requirements.txt)")

# Columns whose values the summary carries, by the name Rerun gives them.
VALUE_COLUMNS = {
    "Scalars:scalars": "scalars",
    "StateChange:state": "states",
    "TextLog:text": "texts",
    "GraphNodes:node_ids": "node_ids",
    "GraphNodes:colors": "colors",
}


def flatten(value):
    """A cell is a list (a batch of instances); scalars and texts are batches of one."""
    if isinstance(value, list) and len(value) == 1 and not isinstance(value[0], list):
        return value[0]
    return value


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: rrd_summary.py FILE.rrd")
    reader = rr.experimental.RrdReader(sys.argv[1])
    recordings = reader.recordings()
    out = {
        "rerun_version": rr.__version__,
        "recordings": [r.application_id for r in recordings],
        "blueprints": len(reader.blueprints()),
        "entities": {},
    }
    for recording in recordings:
        rows = []
        # A recording streamed to a viewer and saved by it (`rerun --save`) has no footer;
        # its chunks are read in one pass then.
        try:
            chunks = reader.store(store=recording).stream()
        except RuntimeError:
            chunks = reader.stream(store=recording)
        for chunk in chunks:
            batch = chunk.to_record_batch()
            names = batch.schema.names
            timelines = [t for t in chunk.timeline_names if t != "log_time"]
            for i in range(batch.num_rows):
                row = {"times": {}, "values": {}, "components": []}
                for t in timelines:
                    row["times"][t] = batch.column(t)[i].as_py()
                for name in names:
                    if ":" not in name:
                        continue
                    row["components"].append(name)
                    if name in VALUE_COLUMNS:
                        row["values"][VALUE_COLUMNS[name]] = flatten(batch.column(name)[i].as_py())
                rows.append((chunk.entity_path, row))
        for path, row in rows:
            e = out["entities"].setdefault(
                path, {"rows": 0, "components": [], "times": {}, "values": {}})
            e["rows"] += 1
            for c in row["components"]:
                if c not in e["components"]:
                    e["components"].append(c)
            for t, v in row["times"].items():
                e["times"].setdefault(t, []).append(v)
            for k, v in row["values"].items():
                e["values"].setdefault(k, []).append(v)
    # Rows of one entity in time order (chunks need not be).
    for e in out["entities"].values():
        order = None
        for t in ("episode", "step"):
            if t in e["times"] and len(e["times"][t]) == e["rows"]:
                order = t
        if order and all(len(v) == e["rows"] for v in e["values"].values()):
            keys = list(zip(e["times"].get("episode", [0] * e["rows"]), e["times"].get("step", [0] * e["rows"])))
            idx = sorted(range(e["rows"]), key=lambda i: keys[i])
            e["times"] = {t: [v[i] for i in idx] for t, v in e["times"].items() if len(v) == e["rows"]}
            e["values"] = {k: [v[i] for i in idx] for k, v in e["values"].items()}
    json.dump(out, sys.stdout, indent=1, sort_keys=True)
    print()


if __name__ == "__main__":
    main()
