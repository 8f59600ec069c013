#!/usr/bin/env python3
"""Runs a scene (default: the paper's parallel plates) with femplan's own runner over a range of
plate stiffness and prints one table row per Young's modulus: does the robot still get through,
how long it takes, how far the plates bend.

    /usr/bin/python3 demos/python/sweep_stiffness.py [--scene data/scenes/parallel_plates.json]
        [--stiffness 5e3 2e4 1e5 5e5] [--duration 8]
"""
import argparse
import copy
import json
import pathlib
import sys
import tempfile

import bulletfem as bf

DEFAULT_SCENE = pathlib.Path(__file__).resolve().parents[2] / "data" / "scenes" / "parallel_plates.json"


def variant(scene, youngs_modulus):
    """The scene with every non-robot body's Young's modulus replaced."""
    changed = copy.deepcopy(scene)
    for body in changed["bodies"]:
        if not body.get("robot", False):
            body["material"]["youngs_modulus"] = youngs_modulus
    changed["name"] = f"{scene['name']}_E{youngs_modulus:g}"
    return changed


def absolutise_mesh_files(scene, folder):
    """Mesh files are relative to the scene file; the variants live in a temp folder."""
    for body in scene["bodies"] + scene.get("rigid_bodies", []):
        for key in ("mesh", "shape"):
            part = body.get(key, {})
            if "file" in part and not part["file"].startswith("/"):
                part["file"] = str((folder / part["file"]).resolve())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default=str(DEFAULT_SCENE), help="scene JSON file")
    parser.add_argument("--stiffness", type=float, nargs="+", default=[5e3, 2e4, 1e5, 5e5], help="plate Young's moduli (Pa)")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds at most (default: the scene's)")
    args = parser.parse_args(argv)

    scene_path = pathlib.Path(args.scene)
    scene = json.loads(scene_path.read_text())
    absolutise_mesh_files(scene, scene_path.parent)
    robot = next(b["name"] for b in scene["bodies"] if b.get("robot", False))
    print(f"{'plate E (Pa)':>12} | {'path':>5} | {'goal':>4} | {'time (s)':>8} | {'peak plate energy (J)':>21} | "
          f"{'peak plate strain':>17} | {'max penetration (m)':>19} | passed")
    print("-" * 118)
    with tempfile.TemporaryDirectory() as folder:
        for youngs_modulus in args.stiffness:
            path = pathlib.Path(folder) / f"E{youngs_modulus:g}.json"
            path.write_text(json.dumps(variant(scene, youngs_modulus)))
            m = bf.run_scene(str(path), duration=args.duration)
            simulated = "simulation" in m
            print(f"{youngs_modulus:12.3g} | {'found' if m['planning']['found'] else 'none':>5} | "
                  f"{('yes' if m['outcome']['goal_reached'] else 'no') if simulated else '-':>4} | "
                  f"{m['simulation']['sim_time_s'] if simulated else 0:8.2f} | "
                  f"{peak_of_obstacles(m, 'energy', 'peak_elastic_J', robot):21.4g} | "
                  f"{peak_of_obstacles(m, 'deformation', 'peak_rms_strain', robot):17.4f} | "
                  f"{m['contact']['max_penetration_m'] if simulated else 0:19.2e} | {m['passed']}")
    return 0


def peak_of_obstacles(metrics, section, key, robot):
    """Largest per-body value of metrics[section][key] over the non-robot bodies (0 if not simulated)."""
    values = [v for name, v in metrics.get(section, {}).get(key, {}).items() if name != robot]
    return max(values) if values else 0.0


if __name__ == "__main__":
    sys.exit(main())
