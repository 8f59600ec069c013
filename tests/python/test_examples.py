"""Smoke runs of the Python examples (demos/python), short durations."""
import os
import subprocess
import sys

from conftest import REPO


def run_example(name, *args):
    environment = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, str(REPO / "demos" / "python" / name), *args], capture_output=True, text=True,
                          timeout=120, env=environment)


def test_squeeze_example(scratch):
    png = scratch / "squeeze.png"
    run = run_example("squeeze.py", "--out", str(png), "--duration", "0.5")
    assert "guide path:" in run.stdout, run.stdout + run.stderr
    assert "after 0.50 s simulated" in run.stdout, run.stdout + run.stderr
    assert png.exists() and png.stat().st_size > 10000


def test_sweep_stiffness_example():
    run = run_example("sweep_stiffness.py", "--stiffness", "2e4", "1e5", "--duration", "0.2")
    assert run.returncode == 0, run.stdout + run.stderr
    rows = [line for line in run.stdout.splitlines() if line.strip().startswith(("2e+04", "1e+05"))]
    assert len(rows) == 2, run.stdout
    assert all("found" in row for row in rows)
