"""The paper's parallel-plates scene as the tests build it: demos/python/squeeze.py's own builder
(so the example's scene is tested too)."""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "demos" / "python"))

from squeeze import BOUNDS_MAX, BOUNDS_MIN, GOAL, build_scene  # noqa: E402


def build(plate_youngs_modulus=2e4):
    return build_scene(plate_youngs_modulus)
