#!/usr/bin/env python3
"""Runs every shipped graph briefly and checks that no run wrote into the source tree.

    run_every_graph.py TOPSPIN SOURCE_DIR WORK_DIR [--duration S]

Each graph in SOURCE_DIR/graphs runs for a short run-clock time from WORK_DIR (a scratch
folder) without --out, so it gets the default run folder WORK_DIR/runs/<graph>-<UTC>/. Before and
after, the source tree is snapshotted (every file's size and modification time, outside the
build folders, .git, node_modules and runs/): any file created, changed or removed is a failure
that names the graph. So is a run that does not finish with exit code 0 and run.status finished
or a run folder without its summary and effective graph.

Not every .yaml in graphs/ is a graph that runs alone: bases (*_common.yaml) run through the
graphs that extend them, fragments through the graphs that include them (checked: some graph
includes each), overlays on top of the graph their header names (OVERLAYS), and the camera rig
file (`format: topspin-camera-rig`) is data.
"""
import json
import os
import subprocess
import sys
import time

SKIP_DIRS = {".git", "node_modules", "runs"}


def snapshot(root):
    files = {}
    for dirpath, dirnames, filenames in os.walk(root):
        rel = os.path.relpath(dirpath, root)
        dirnames[:] = [d for d in dirnames
                       if d not in SKIP_DIRS and not (rel == "." and d.startswith("build"))]
        for f in filenames:
            p = os.path.join(dirpath, f)
            try:
                st = os.lstat(p)
            except FileNotFoundError:
                continue
            files[os.path.relpath(p, root)] = (st.st_size, st.st_mtime_ns)
    return files


# Overlays applied with --set @graphs/FILE onto another graph, and the graph they are run on.
OVERLAYS = {"spin_camera.yaml": "drill_v_play.yaml", "truth_spin_after_lead.yaml": "drill_v_play.yaml",
            "eki.yaml": "sim_rally.yaml"}


def top_level_keys(path):
    keys = set()
    with open(path) as f:
        for line in f:
            if line[:1].isalpha() and ":" in line:
                keys.add(line.split(":", 1)[0])
    return keys


def included_files(graphs_dir, graphs):
    """Every file some graph names in its include: line (flow list or a single name)."""
    names = set()
    for g in graphs:
        with open(os.path.join(graphs_dir, g)) as f:
            for line in f:
                if line.startswith("include:"):
                    value = line.split(":", 1)[1].split("#", 1)[0].strip().strip("[]")
                    names.update(v.strip() for v in value.split(",") if v.strip())
    return names


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    topspin, source, work = sys.argv[1:4]
    duration = "0.5"
    if "--duration" in sys.argv:
        duration = sys.argv[sys.argv.index("--duration") + 1]
    os.makedirs(work, exist_ok=True)
    graphs_dir = os.path.join(source, "graphs")
    graphs = sorted(g for g in os.listdir(graphs_dir) if g.endswith(".yaml"))
    before = snapshot(source)
    failures = []
    fragments = included_files(graphs_dir, graphs)
    ran = 0
    for g in graphs:
        path = os.path.join(graphs_dir, g)
        keys = top_level_keys(path)
        if g.endswith("_common.yaml") or g in fragments or "format" in keys:
            continue
        if "nodes" not in keys and g not in OVERLAYS:
            failures.append(f"{g}: neither a graph (no nodes:), a base, a fragment some graph includes, "
                            f"an overlay in OVERLAYS nor a rig file")
            continue
        args = [topspin, "run", path]
        stem = os.path.splitext(g)[0]
        if g in OVERLAYS:
            args = [topspin, "run", os.path.join(graphs_dir, OVERLAYS[g]), "--set", "@" + path]
            stem = os.path.splitext(OVERLAYS[g])[0]
        t0 = time.monotonic()
        runs = os.path.join(work, "runs")
        existing = set(os.listdir(runs)) if os.path.isdir(runs) else set()
        p = subprocess.run(args + ["--duration", duration, "--quiet", "--log-level", "error"],
                           cwd=work, capture_output=True, text=True, timeout=600)
        wall = time.monotonic() - t0
        ran += 1
        new = sorted(set(os.listdir(runs)) - existing) if os.path.isdir(runs) else []
        if p.returncode != 0:
            failures.append(f"{g}: exit code {p.returncode}\n{p.stderr[-2000:]}")
            continue
        if len(new) != 1 or not new[0].startswith(stem + "-"):
            failures.append(f"{g}: expected one new run folder runs/{stem}-<UTC>/, found {new}")
            continue
        folder = os.path.join(runs, new[0])
        for f in ("summary.json", "graph.yaml", "manifest.json", "stats.json"):
            if not os.path.isfile(os.path.join(folder, f)):
                failures.append(f"{g}: the run folder has no {f}")
        with open(os.path.join(folder, "summary.json")) as f:
            status = json.load(f)["run"]["status"]
        if status != "finished":
            failures.append(f"{g}: run.status {status}")
        print(f"{g}: ok ({wall:.1f} s wall), outputs: "
              f"{sorted(os.listdir(folder))}", flush=True)
        after = snapshot(source)
        if after != before:
            changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
            failures.append(f"{g}: wrote into the source tree: {changed[:20]}")
            before = after
    for f in failures:
        print("FAIL " + f, file=sys.stderr)
    print(f"{len(graphs)} files in graphs/, {ran} runs, {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
