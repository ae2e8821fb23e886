#!/usr/bin/env python3
"""What a recorded trace says at each event, computed independently of the viewer's Rust fold.

Usage: expect.py TRACE.jsonl OUT.json

Writes {"clock", "times", "leaf", "done", "total", "rooms", "dirt", "structure", "grid"}: for
every event i (0-based, header excluded) the state after it: the active leaf (the most recently
entered active state with no active state below it), rooms done (inspected or unreachable) and
in the plan, rooms the map can place (rooms of the latest room plan), dirt spots known. The
timeline is the robot's time (`sim_time`) when every event has it, else `t`.
"""
import json
import sys

trace, out = sys.argv[1], sys.argv[2]
header = None
events = []
with open(trace) as f:
    for line in f:
        if not line.strip():
            continue
        value = json.loads(line)
        if "event" not in value and "roomtour_trace" in value:
            header = value
            continue
        events.append(value)
assert header is not None, "the trace has no header line"
assert events, "the trace has no events"

use_sim = all(isinstance(e.get("sim_time"), (int, float)) for e in events)
times, latest = [], 0.0
for e in events:
    latest = max(latest, float(e["sim_time"] if use_sim else e.get("t", 0.0)))
    times.append(latest)

active = {}  # path -> entry number
entered = 0
room_status = {}  # id -> status
total = 0
plan_rooms = 0
dirt_ledger = 0
dirt_new = 0
table = {"leaf": [], "done": [], "total": [], "rooms": [], "dirt": []}
for e in events:
    kind, path = e["event"], e.get("path", "")
    if kind == "enter":
        entered += 1
        active[path] = entered
    elif kind == "exit":
        for p in [p for p in active if p == path or p.startswith(path + "/")]:
            del active[p]
    elif kind == "finished":
        active.clear()
    elif kind == "write":
        v = e.get("value")
        if isinstance(v, dict) and "rooms" in v and "labels" in v:  # the room plan
            plan_rooms = len(v["rooms"])
            total = max(total, plan_rooms)
            for r in v["rooms"]:
                room_status.setdefault(r["id"], "pending")
        elif isinstance(v, dict) and isinstance(v.get("rooms"), list):  # the room ledger
            for r in v["rooms"]:
                room_status[r["id"]] = r["status"]
        elif isinstance(v, dict) and isinstance(v.get("spots"), list):  # the dirt ledger
            dirt_ledger, dirt_new = len(v["spots"]), 0
    elif kind == "domain":
        d = e.get("data") or {}
        k = d.get("kind")
        if k == "rooms_planned":
            for r in d["order"]:
                room_status.setdefault(r, "pending")
        elif k == "room_inspected":
            room_status[d["room"]] = "inspected"
        elif k == "room_unreachable":
            room_status[d["room"]] = "unreachable"
        elif k == "dirt_found":
            dirt_new += 1
    total = len(room_status)
    leaves = [p for p in active if not any(q.startswith(p + "/") for q in active)]
    leaf = max(leaves, key=lambda p: active[p]) if leaves else "—"
    table["leaf"].append(leaf)
    table["done"].append(sum(s in ("inspected", "unreachable") for s in room_status.values()))
    table["total"].append(total)
    table["rooms"].append(plan_rooms)
    table["dirt"].append(dirt_ledger + dirt_new)

table["clock"] = "sim" if use_sim else "run"
table["times"] = times
table["structure"] = header.get("structure") is not None
table["grid"] = header.get("grid") is not None
table["mission"] = header.get("mission", "")
with open(out, "w") as f:
    json.dump(table, f)
print(
    f"viewer test: trace {len(events)} events, {times[-1]:.0f} s on the {table['clock']} clock, "
    f"{table['total'][-1]} rooms, {table['dirt'][-1]} dirt spots"
)
