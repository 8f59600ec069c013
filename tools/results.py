#!/usr/bin/python3
"""docs/results.md's generated tables: measure the figures, then write them into the page.

    tools/results.py measure [--build build] [--data docs/results-data] [--runs 5]
                             [--areas scenes,profile,bullet,sweep,stress] [--scenes a,b,...]
    tools/results.py render  [--data docs/results-data] [--doc docs/results.md]

`measure` runs the project's own commands (femplan run, bench_vs_bullet, femplan sweep,
femstress) and keeps what the tables need in DATA/AREA.json, each with the commit, date, machine
and load it was measured at. Time nothing while anything else runs on the machine: on the 2-core
VM a build beside a run makes it 3-10x slower.

`render` rewrites every block of the page between `<!-- generated:NAME -->` and
`<!-- /generated:NAME -->` from those files; the text around the blocks is the page's own. An
area that was not measured leaves its blocks as they are.

Standard library only, so that Debian's /usr/bin/python3 runs it as it is.
"""
import argparse
import csv
import datetime
import glob
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The paper's Table I (Rodriguez, Lien and Amato, section IV): tets, planning s, frames/s on a
# 2.0 GHz Core 2 Duo notebook.
PAPER_TABLE1 = [
    ("parallel_plates", "Parallel Plates", 376, 0.7, 8.1),
    ("parallel_plates_soft_robot", "Parallel Plates (soft robot)", 376, 0.7, 8.1),
    ("offset_plates", "Offset Plates", 376, 0.9, 8.0),
    ("spheres", "Spheres", 1753, 3.4, 1.1),
]

# femstress ranges the robustness table runs: (first seed, cases, extra arguments, what).
STRESS_RANGES = [
    (1, 1000, [], "FEM mix"),
    (5001, 1000, [], "FEM mix"),
    (20001, 500, ["--rigid-mix"], "rigid mix"),  # a rigid-mix case costs about twice an FEM one: two halves
    (20501, 500, ["--rigid-mix"], "rigid mix"),
]

# Scenes with more nodes than this are also timed on two threads (the solver's threads start
# there, btFemSolverSettings).
TWO_THREAD_NODES = 2000

# The profile table lists the scenes whose substep takes at least this long (ms): the others run
# over 60x real time and their split is noise.
PROFILE_MIN_MS = 0.5


# ---------------------------------------------------------------------------------------------
# measure


def machine_meta(command):
    """Commit, date, CPU, cores and load of a measurement, recorded beside its figures."""
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True).stdout.strip()
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "commit": commit + ("+local changes" if dirty else ""),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": cpu,
        "cores": os.cpu_count(),
        "loadavg_start": os.getloadavg()[0],
        "command": command,
    }


def finish_meta(meta):
    meta["loadavg_end"] = os.getloadavg()[0]
    return meta


def run_checked(arguments, **kwargs):
    result = subprocess.run(arguments, capture_output=True, text=True, **kwargs)
    return result.returncode, result.stdout, result.stderr


def scene_names(only):
    names = sorted(os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(ROOT, "data", "scenes", "*.json")))
    if only:
        unknown = [n for n in only if n not in names]
        if unknown:
            sys.exit("results.py: no shipped scene named " + ", ".join(unknown))
        names = [n for n in names if n in only]
    return names


def condense_metrics(m):
    """What the tables read from one run's metrics.json (outcomes are deterministic)."""
    out = {
        "tets": m.get("tets_total"),
        "nodes": m.get("nodes_total"),
        "passed": m.get("passed"),
        "warnings": m.get("warnings", []),
        "failures": m.get("failures", []),
        "max_penetration_m": m.get("contact", {}).get("max_penetration_m"),
        "penetration_limit_m": m.get("checks", {}).get("penetration_limit_m"),
        "deepest": m.get("contact", {}).get("deepest"),
        "robot_robot_max_penetration_m": m.get("contact", {}).get("robot_robot_max_penetration_m"),
        "max_volume_change": max(m.get("volume", {}).get("max_relative_change", {"": 0}).values(), default=0),
        "sim_time_s": m.get("simulation", {}).get("sim_time_s"),
    }
    if "planning" in m:
        p = m["planning"]
        out["planning"] = {
            "found": p.get("found"),
            "method": p.get("method"),
            "length_m": p.get("length_m"),
            "time_s": p.get("time_s", 0),
            "probe_time_s": p.get("probe_time_s", 0),
            "robots": {name: {"length_m": r.get("length_m"), "parking": r.get("parking")} for name, r in p.get("robots", {}).items()},
        }
    if "outcome" in m:
        o = m["outcome"]
        out["outcome"] = {
            "goal_reached": o.get("goal_reached"),
            "time_to_goal_s": o.get("time_to_goal_s"),
            "replans": o.get("replans", 0),
            "robots": {name: {"goal_reached": r.get("goal_reached"), "time_to_goal_s": r.get("time_to_goal_s"), "peak_force_N": r.get("peak_force_N")}
                       for name, r in o.get("robots", {}).items()},
        }
    if "motion" in m:
        out["final_max_node_speed_m_s"] = max(m["motion"].get("final_max_node_speed_m_s", {"": 0}).values(), default=0)
    return out


def outcome_key(condensed):
    """The part of a run that must be the same in every run (same input, same output): all but wall times."""
    key = {k: v for k, v in condensed.items() if k != "warnings"}
    if "planning" in key:
        key["planning"] = {k: v for k, v in key["planning"].items() if k not in ("time_s", "probe_time_s")}
    return json.dumps(key, sort_keys=True)


def run_scene(femplan, name, threads, out, entry):
    """One femplan run of a shipped scene: its frames/s into entry, its outcome checked against the first run's."""
    code, _, err = run_checked([femplan, "run", os.path.join(ROOT, "data", "scenes", name + ".json"), "--out", out, "--no-render", "--quiet",
                                "--threads", threads])
    metrics_file = os.path.join(out, "metrics.json")
    if not os.path.exists(metrics_file):
        sys.exit("results.py: femplan run %s wrote no metrics.json (exit %d): %s" % (name, code, err.strip()[-400:]))
    m = json.load(open(metrics_file))
    condensed = condense_metrics(m)
    if "result" not in entry:
        entry.update(result=condensed, exit_code=code, nodes=condensed["nodes"] or 0)
    elif outcome_key(entry["result"]) != outcome_key(condensed):
        entry["runs_agree"] = False  # same input, other output: the table says so
    fps = m.get("simulation", {}).get("frames_per_s")
    if fps is not None:
        entry["fps"].setdefault(threads, []).append(fps)


def measure_scenes(args, femplan):
    names = scene_names(args.scenes.split(",") if args.scenes else [])
    meta = machine_meta("femplan run data/scenes/NAME.json --out DIR --no-render --quiet --threads T "
                        "(T = 1; also 2 for scenes over %d nodes), %d runs each, scenes interleaved" % (TWO_THREAD_NODES, args.runs))
    scenes = {n: {"fps": {"1": []}, "runs_agree": True} for n in names}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.runs):
            for name in names:
                run_scene(femplan, name, "1", os.path.join(tmp, name), scenes[name])
                if scenes[name]["nodes"] > TWO_THREAD_NODES:
                    run_scene(femplan, name, "2", os.path.join(tmp, name), scenes[name])
            print("results.py: scenes, run %d of %d done" % (run + 1, args.runs), flush=True)
    return {"meta": finish_meta(meta), "scenes": scenes}


def measure_profile(args, femplan):
    """One --profile run of every shipped scene, one thread: where each scene's physics time goes."""
    names = scene_names(args.scenes.split(",") if args.scenes else [])
    meta = machine_meta("femplan run data/scenes/NAME.json --out DIR --no-render --quiet --threads 1 --profile")
    profiles = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            out = os.path.join(tmp, name)
            run_checked([femplan, "run", os.path.join(ROOT, "data", "scenes", name + ".json"), "--out", out, "--no-render", "--quiet", "--threads", "1",
                         "--profile"])
            m = json.load(open(os.path.join(out, "metrics.json")))
            if "stages" in m.get("simulation", {}):
                profiles[name] = m["simulation"]["stages"]
    return {"meta": finish_meta(meta), "profiles": profiles}


def measure_bullet(args):
    binary = os.path.join(args.build, "tests", "bench", "bench_vs_bullet")
    meta = machine_meta("build/tests/bench/bench_vs_bullet --out DIR --threads 1,2")
    with tempfile.TemporaryDirectory() as tmp:
        code, out, err = run_checked([binary, "--out", tmp, "--threads", "1,2"])
        if code != 0:
            sys.exit("results.py: bench_vs_bullet failed (exit %d): %s" % (code, (err or out).strip()[-400:]))
        data = json.load(open(os.path.join(tmp, "bench_vs_bullet.json")))
    data.pop("runs", None)  # every step of every run: the summary is what the tables read
    return {"meta": finish_meta(meta), "bench": data}


def measure_sweep(args, femplan):
    meta = machine_meta("femplan sweep data/sweeps/squeeze_grid.json --out DIR --jobs 2")
    with tempfile.TemporaryDirectory() as tmp:
        code, out, err = run_checked([femplan, "sweep", os.path.join(ROOT, "data", "sweeps", "squeeze_grid.json"), "--out", tmp, "--jobs", "2", "--quiet"])
        summary_csv = os.path.join(tmp, "summary.csv")
        if not os.path.exists(summary_csv):
            sys.exit("results.py: femplan sweep wrote no summary.csv (exit %d): %s" % (code, (err or out).strip()[-400:]))
        rows = list(csv.DictReader(open(summary_csv)))
        summary = json.load(open(os.path.join(tmp, "summary.json")))
    return {"meta": finish_meta(meta), "rows": rows, "overall": summary["overall"], "parameters": summary["parameters"]}


STRESS_LINE = re.compile(r"femstress: seeds (\d+)\.\.(\d+): (\d+) cases, (\d+) failed, (\d+) known skipped, (\d+) steps, ([\d.]+) s")
WORST_LINE = re.compile(r"worst energy excess (\S+) .*penetration (\S+) of the smallest body size .*volume error (\S+),")


def measure_stress(args):
    binary = os.path.join(args.build, "tests", "stress", "femstress")
    meta = machine_meta("build/tests/stress/femstress --seed S --cases N [--rigid-mix], no known list, two ranges at a time")
    processes = []
    for first, cases, extra, what in STRESS_RANGES:
        while sum(p[3].poll() is None for p in processes) >= 2:  # two at a time: the machine's cores
            time.sleep(1)
        arguments = [binary, "--seed", str(first), "--cases", str(cases)] + extra
        log = tempfile.TemporaryFile(mode="w+")  # a file, not a pipe: a full pipe would stall the child while we wait
        processes.append((first, cases, what, subprocess.Popen(arguments, stdout=log, text=True), log))
    ranges = []
    for first, cases, what, process, log in processes:
        process.wait()
        log.seek(0)
        out = log.read()
        summary, worst = STRESS_LINE.search(out), WORST_LINE.search(out)
        if not summary or not worst:
            sys.exit("results.py: femstress --seed %d printed no summary (exit %d)" % (first, process.returncode))
        failed_seeds = [int(s) for s in re.findall(r"^FAIL seed (\d+):", out, re.M)]
        ranges.append({"first": first, "last": int(summary.group(2)), "what": what, "cases": int(summary.group(3)), "failed": int(summary.group(4)),
                       "failed_seeds": failed_seeds, "steps": int(summary.group(6)), "seconds": float(summary.group(7)),
                       "worst_energy_excess": float(worst.group(1)), "worst_penetration": float(worst.group(2)), "worst_volume_error": float(worst.group(3))})
    return {"meta": finish_meta(meta), "ranges": ranges}


def measure(args):
    femplan = os.path.join(args.build, "demos", "femplan")
    os.makedirs(args.data, exist_ok=True)
    for area in args.areas.split(","):
        if area == "scenes":
            data = measure_scenes(args, femplan)
        elif area == "profile":
            data = measure_profile(args, femplan)
        elif area == "bullet":
            data = measure_bullet(args)
        elif area == "sweep":
            data = measure_sweep(args, femplan)
        elif area == "stress":
            data = measure_stress(args)
        else:
            sys.exit("results.py: unknown area '%s' (expected scenes, profile, bullet, sweep, stress)" % area)
        with open(os.path.join(args.data, area + ".json"), "w") as f:
            json.dump(data, f, indent=1, sort_keys=True)
            f.write("\n")
        print("results.py: wrote %s" % os.path.join(args.data, area + ".json"), flush=True)


# ---------------------------------------------------------------------------------------------
# render


def when(meta):
    return "%s, commit %s, %s (%d cores), load %.2f -> %.2f" % (meta["date"], meta["commit"], meta["machine"], meta["cores"],
                                                                 meta["loadavg_start"], meta["loadavg_end"])


def median_range(values):
    if not values:
        return "-"
    med = statistics.median(values)
    return "%s (%s-%s)" % (number(med), number(min(values)), number(max(values))) if len(values) > 1 else number(med)


def number(v):
    if v is None:
        return "-"
    if v >= 100:
        return "%.0f" % v
    if v >= 10:
        return "%.1f" % v
    return "%.2f" % v


def metres(v):
    return "-" if v is None else ("0" if v == 0 else "%.2g" % v)


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def render_table1(scenes):
    rows = []
    for name, paper_name, paper_tets, paper_planning, paper_fps in PAPER_TABLE1:
        s = scenes["scenes"].get(name)
        if not s:
            continue
        r, fps = s["result"], statistics.median(s["fps"]["1"])
        p = r.get("planning", {})
        rows.append([paper_name, paper_tets, r["tets"], paper_planning, "%.2f" % (1000 * (p.get("time_s", 0) + p.get("probe_time_s", 0))),
                     paper_fps, number(fps), "%.0fx" % (fps / paper_fps), "%.2f s" % r["outcome"]["time_to_goal_s"] if r["outcome"]["goal_reached"] else "NOT reached",
                     metres(r["max_penetration_m"])])
    return ["Measured " + when(scenes["meta"]) + "; frames/s is the median of the runs.", ""] + table(
        ["scene", "tets (paper)", "tets", "planning s (paper)", "planning ms", "fps (paper)", "fps", "speed-up", "goal at", "max penetration m"], rows)


def render_scenes(scenes):
    rows = []
    for name, s in sorted(scenes["scenes"].items()):
        r = s["result"]
        if "outcome" in r:
            verdict = ("goal %.2f s" % r["outcome"]["time_to_goal_s"]) if r["outcome"]["goal_reached"] else "goal NOT reached"
            if r["outcome"].get("replans"):
                verdict += ", %d re-plans" % r["outcome"]["replans"]
        else:
            verdict = "no robot; fastest node %.1g m/s at the end" % r.get("final_max_node_speed_m_s", 0)
        flags = []
        if not s["runs_agree"]:
            flags.append("runs DIFFER")
        if r["warnings"]:
            flags.append("%d warnings" % len(r["warnings"]))
        if not r["passed"]:
            flags.append("FAILED: " + "; ".join(r["failures"])[:120])
        rows.append(["`%s`" % name, r["tets"], verdict, "%s / %s" % (metres(r["max_penetration_m"]), metres(r["penetration_limit_m"])),
                     "%.1g" % r["max_volume_change"], median_range(s["fps"]["1"]), median_range(s["fps"].get("2", [])),
                     ", ".join(flags) or "passes"])
    return ["Measured " + when(scenes["meta"]) + ". fps: frames of 1/30 s simulated per wall second, physics only, median (min-max) "
            "of the runs; 2 threads only for scenes over %d nodes." % TWO_THREAD_NODES, ""] + table(
        ["scene", "tets", "outcome", "max penetration / limit m", "max volume change", "fps, 1 thread", "fps, 2 threads", "verdict"], rows)


def render_planner(scenes):
    rows = []
    for name, s in sorted(scenes["scenes"].items()):
        p = s["result"].get("planning")
        if not p:
            continue
        total_ms = 1000 * (p["time_s"] + p["probe_time_s"])
        rows.append(["`%s`" % name, p["method"] or "-", "%.3f" % p["length_m"] if p["length_m"] else "-", "%.1f" % total_ms,
                     "%.1f" % (1000 * p["probe_time_s"])])
    return ["Measured " + when(scenes["meta"]) + " (the scene runs above: a new process each, so the probes are computed every time)."
            " Planning ms is `planning.time_s + planning.probe_time_s`.", ""] + table(
        ["scene", "method", "path m", "planning ms", "of which probes ms"], rows)


def render_robots(scenes):
    rows = []
    for name, s in sorted(scenes["scenes"].items()):
        r = s["result"]
        robots = r.get("outcome", {}).get("robots", {})
        if len(robots) < 2:
            continue
        arrivals = ", ".join("%s %s" % (robot, "%.2f s" % o["time_to_goal_s"] if o["goal_reached"] else "NOT reached") for robot, o in sorted(robots.items()))
        parked = [robot for robot in sorted(robots) if r["planning"]["robots"].get(robot, {}).get("parking")]
        forces = sorted({o["peak_force_N"] for o in robots.values() if o.get("peak_force_N") is not None})
        rows.append(["`%s`" % name, len(robots), arrivals, ", ".join(parked) or "-", " / ".join("%.1f" % f for f in forces) or "-",
                     metres(r["robot_robot_max_penetration_m"])])
    return ["Measured " + when(scenes["meta"]) + " (the scene runs above).", ""] + table(
        ["scene", "robots", "arrivals", "steps aside", "peak forces N", "robot-robot penetration m"], rows)


def bullet_accuracy(s):
    """Each world's error on a case: tip deflection against solveStatic, or the resting gap above the ground."""
    if "static_tip_deflection" in s:
        ours, theirs = s.get("bulletfem_tip_error"), s.get("bullet_tip_error")
        return "tip error %s / %s" % ("-" if ours is None else "%.2f %%" % (100 * ours), "-" if theirs is None else "%.2f %%" % (100 * theirs))
    ours, theirs = s.get("bulletfem_lowest_node_above_ground"), s.get("bullet_lowest_node_above_ground")
    return "gap %s / %s m" % ("-" if ours is None else "%.4g" % ours, "-" if theirs is None else "%.4g" % theirs)


def bullet_failed(s):
    """Bullet's body fell through the ground or blew up: its later steps are cheap and mean nothing."""
    gap = s.get("bullet_lowest_node_above_ground")
    return "bullet_ms" in s and gap is not None and gap < -0.01


def render_profile(profile):
    rows = []
    quick = []
    for name, p in sorted(profile["profiles"].items()):
        s, c, n = p["seconds"], p["counts"], max(p["substeps"], 1)
        if 1e3 * s["physics"] / n < PROFILE_MIN_MS:
            quick.append(name)
            continue

        def ms(key):
            return "%.2f" % (1e3 * s[key] / n)

        its = max(c["newton_iterations"], 1)
        rows.append(["`%s`" % name, n, ms("physics"), ms("own_solves"), ms("pairs"), ms("newton_candidates"), ms("newton_evaluate"),
                     ms("newton_preconditioner"), ms("newton_pcg"), ms("newton_line_search"), ms("newton_relinearize"), ms("newton_other"),
                     ms("constraints"), ms("fem_other"), ms("bullet_and_world"), "%.1f" % (c["newton_iterations"] / n),
                     "%.1f" % (c["newton_pcg_iterations"] / its), "%.1f" % (c["line_search_trials"] / its), "%.2f" % (c["factorizations"] / n),
                     "%.2f" % (c["factor_updates"] / n), "%.1f" % (c["candidate_searches"] / n)])
    return ["Measured " + when(profile["meta"]) + "; one run each, so single figures carry the VM's noise (about +-30 %%). Under %.1f ms a "
            "substep, left out: %s." % (PROFILE_MIN_MS, ", ".join(quick) or "none"), ""] + table(
        ["scene", "substeps", "ms / substep", "own solves", "pairs", "Newton: candidates", "evaluate", "precond.", "PCG", "line search", "relin.",
         "other", "constraints", "FEM other", "Bullet + world", "Newton its / substep", "PCG its / Newton it", "trials / Newton it",
         "factorisations / substep", "updates / substep", "searches / substep"], rows)


def render_bullet(bullet):
    rows = []
    for s in bullet["bench"]["summary"]:
        ours, theirs = s["bulletfem_ms"], s.get("bullet_ms")
        ratio = "Bullet failed" if bullet_failed(s) else ("%.1fx" % (theirs / ours) if theirs and ours else "-")
        rows.append([s["case"], s["tets"], "%.2f" % ours, "%.2f" % s.get("bulletfem_ms_threads", ours), "%.1f" % theirs if theirs else "-", ratio,
                     bullet_accuracy(s), "%.0f / %.0f" % (s.get("bulletfem_bytes_per_tet", 0), s.get("bullet_bytes_per_tet", 0))])
    return ["Measured " + when(bullet["meta"]) + ". Median step ms; Bullet 3.24's `btDeformableMultiBodyDynamicsWorld` (Debian, float) on the same "
            "mesh, material and step (method: docs/benchmarks.md). \"Bullet failed\": its body fell more than 1 cm through the ground.", ""] + table(
        ["case", "tets", "BulletFEM ms, 1 thread", "BulletFEM ms, 2 threads", "Bullet ms", "Bullet / BulletFEM", "error, BulletFEM / Bullet",
         "bytes/tet, BulletFEM / Bullet"], rows)


def render_scaling(bullet):
    b = bullet["bench"]
    exponents = dict(b.get("fitted_exponents") or {})
    if any(bullet_failed(s) for s in b["summary"] if s["case"].startswith("ground:")):
        exponents = {k: v for k, v in exponents.items() if not (k.startswith("Bullet deformable") and "free body" in k)}  # its runs fell through: no curve
    triad = b.get("triad_bytes_per_second") or {}
    return ["Measured " + when(bullet["meta"]) + " (the run above). Fitted exponents, step time ~ tets^k from 400 to 100k tets: " +
            ", ".join("%s %.2f" % (k, v) for k, v in sorted(exponents.items())) + ". Memory bandwidth (triad): " +
            ", ".join("%s thread(s) %.1f GB/s" % (k, v / 1e9) for k, v in sorted(triad.items())) + "."]


def render_sweep(sweep):
    gap, push = sweep["parameters"][0], sweep["parameters"][1]
    gaps = sorted({float(r[gap]) for r in sweep["rows"]}, reverse=True)
    pushes = sorted({float(r[push]) for r in sweep["rows"]})
    cell = {}
    for r in sweep["rows"]:
        ok = r["passed"] == "true"
        cell[(float(r[gap]), float(r[push]))] = ("%.2f s" % float(r["time_to_goal_s"])) if ok else ("stall" if r["goal_reached"] == "false" else "FAIL")
    rows = [["g = %g m" % g] + [cell.get((g, p), "-") for p in pushes] for g in gaps]
    o = sweep["overall"]
    return ["Measured " + when(sweep["meta"]) + ". Cells: time to goal, or stall (goal not reached in the scene's 8 s); "
            "overall %d of %d pass (95 %% Wilson %.2f-%.2f)." % (o["successes"], o["n"], o["wilson95"][0], o["wilson95"][1]), ""] + table(
        ["gap \\ push m/s^2"] + ["%g" % p for p in pushes], rows)


def render_stress(stress):
    rows = [["%d..%d" % (r["first"], r["last"]), r["what"], r["cases"], r["failed"], ", ".join(map(str, r["failed_seeds"][:12])) or "-",
             "%.2g" % r["worst_energy_excess"], "%.2g" % r["worst_penetration"], "%.2g" % r["worst_volume_error"], "%.0f" % r["seconds"]]
            for r in stress["ranges"]]
    return ["Measured " + when(stress["meta"]) + ", no known list. Limits: energy excess 0.05 of the energy in play, "
            "penetration 1e-3 of the smallest body's size (docs/robustness.md).", ""] + table(
        ["seeds", "mix", "cases", "failed", "failed seeds", "worst energy excess", "worst penetration / size", "worst volume error", "s"], rows)


RENDERERS = {
    "table1": ("scenes", render_table1),
    "scenes": ("scenes", render_scenes),
    "planner": ("scenes", render_planner),
    "robots": ("scenes", render_robots),
    "profile": ("profile", render_profile),
    "bullet": ("bullet", render_bullet),
    "scaling": ("bullet", render_scaling),
    "sweep": ("sweep", render_sweep),
    "stress": ("stress", render_stress),
}

BLOCK = re.compile(r"(<!-- generated:(\w+) -->\n)(.*?)(<!-- /generated:\2 -->)", re.S)


def render(args):
    text = open(args.doc).read()
    loaded = {}

    def replace(match):
        name = match.group(2)
        if name not in RENDERERS:
            sys.exit("results.py: %s has a block 'generated:%s' that no table fills (known: %s)" % (args.doc, name, ", ".join(RENDERERS)))
        area, renderer = RENDERERS[name]
        path = os.path.join(args.data, area + ".json")
        if not os.path.exists(path):
            return match.group(0)
        if area not in loaded:
            loaded[area] = json.load(open(path))
        return match.group(1) + "\n".join(renderer(loaded[area])) + "\n" + match.group(4)

    new_text = BLOCK.sub(replace, text)
    with open(args.doc, "w") as f:
        f.write(new_text)
    print("results.py: %s rendered from %s (%s)" % (args.doc, args.data, ", ".join(sorted(loaded)) or "no data"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser("measure", help="run the commands and write DATA/AREA.json")
    m.add_argument("--build", default=os.path.join(ROOT, "build"))
    m.add_argument("--data", default=os.path.join(ROOT, "docs", "results-data"))
    m.add_argument("--runs", type=int, default=5, help="runs of every scene (frames/s is their median)")
    m.add_argument("--areas", default="scenes,profile,bullet,sweep,stress")
    m.add_argument("--scenes", default="", help="comma-separated shipped scenes (default: all)")
    r = sub.add_parser("render", help="write the tables into the page")
    r.add_argument("--data", default=os.path.join(ROOT, "docs", "results-data"))
    r.add_argument("--doc", default=os.path.join(ROOT, "docs", "results.md"))
    args = parser.parse_args()
    measure(args) if args.command == "measure" else render(args)


if __name__ == "__main__":
    main()
