#!/usr/bin/python3
"""Issue 14: how often data/scenes/staggered_plates.json reaches its goal with re-planning, per
PRM seed (docs/results.md, "Issue 14: replanning" and "the three parts together"). A quick loop
that prints one line a seed; `femplan sweep` can vary planner.seed too since whole values of
integer keys stay integers.

    tools/staggered_seeds.py build/demos/femplan [first_seed last_seed [KEY=VALUE ...]]

KEY is a dotted key of the scene (planner.replan.stall_time=1.5); VALUE is parsed as JSON."""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

femplan = sys.argv[1]
first, last = (int(sys.argv[2]), int(sys.argv[3])) if len(sys.argv) > 3 else (1, 8)
scene = json.loads((Path(__file__).resolve().parent.parent / "data/scenes/staggered_plates.json").read_text())
for setting in sys.argv[4:]:
    key, value = setting.split("=", 1)
    *parents, leaf = key.split(".")
    node = scene
    for p in parents:
        node = node[p]
    node[leaf] = json.loads(value)
reached = 0
with tempfile.TemporaryDirectory() as tmp:
    for seed in range(first, last + 1):
        scene["planner"]["seed"] = seed
        path = Path(tmp) / f"seed{seed}.json"
        path.write_text(json.dumps(scene))
        out = Path(tmp) / f"out{seed}"
        subprocess.run([femplan, "run", str(path), "--out", str(out), "--no-render", "--quiet"], capture_output=True)
        o = json.loads((out / "metrics.json").read_text())["outcome"]
        reached += bool(o["goal_reached"])
        print(f"seed {seed}: goal {o['goal_reached']}, time {o['time_to_goal_s']}, re-plans {o['replans']}, "
              f"final distance {o['final_distance_m']:.3f} m", flush=True)
print(f"{reached} of {last - first + 1} reached the goal")
