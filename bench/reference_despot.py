#!/usr/bin/env python3
"""Side-by-side DESPOT: this crate's and the reference C++ (AdaCompNUS/despot), on one machine.

Usage:
    python3 bench/reference_despot.py SRC [--size 7,8] [--ms 100] [--episodes 200]
        [--rounds 10] [--out bench/results/reference_despot-7-8-100ms.json]

SRC is a source tree of AdaCompNUS/despot (a folder holding src/solver/despot.cpp and
examples/cpp_models/rock_sample). The script ships none of its code: it copies SRC into a
temporary folder and builds it there with its own Makefiles (g++ and make), then the crate with
`cargo build --release`.

Workload (issue 24): Rock Sample RS(m, n) on the reference's fixed layouts (7,8 and 11,11,
which Silver's POMCP uses too), K = 500 scenarios, depth 90, gamma 0.95, xi 0.95, lambda 0
(the reference's defaults), its default bounds (the MDP upper bound, the east lower bound;
the crate's Rock Sample hooks are the same bounds), `--ms` of search per step, episodes of at
most 90 steps, one thread each.

Each round runs the reference for episodes/rounds episodes, then the crate for as many, so
both see the same machine state; rounds alternate and use seeds 1, 2, .... After each round
the per-episode returns and per-step trial counts go to --out (rewritten atomically), and a
rerun with the same --out skips the rounds it holds, so a long run can be resumed. Prints,
per program: episodes, mean discounted return ± SE, trials per step, and trials per second
of search (the reference's search time is its own `Time (CPU s) ... total`; the crate's its
`planning_seconds`), then the difference of the means with its combined SE, and the ratio
of trials per second.
"""
import argparse
import json
import math
import os
import pathlib
import platform
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(2)


def build_reference(src, work):
    if not (src / "src" / "solver" / "despot.cpp").is_file():
        fail(f"reference source '{src}' has no src/solver/despot.cpp: allowed a source tree of AdaCompNUS/despot")
    for tool in ("g++", "make"):
        if shutil.which(tool) is None:
            fail(f"{tool} not found: allowed a machine with g++ and make")
    tree = work / "despot"
    shutil.copytree(src, tree, ignore=shutil.ignore_patterns("build", ".git"))
    ex = tree / "examples" / "cpp_models" / "rock_sample"
    r = subprocess.run(["make", "RS_BIN"], cwd=ex, capture_output=True, text=True)
    if r.returncode != 0:
        first = next((l for l in r.stderr.splitlines() if "error" in l), r.stderr.strip()[:200])
        fail(f"reference source '{src}' does not build with make: {first.strip()}")
    return ex / "rock_sample"


def build_crate():
    r = subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        fail("cargo build --release failed: " + r.stderr.strip().splitlines()[-1])
    return ROOT / "target" / "release" / "rademacher"


def run_reference(exe, size, rocks, ms, episodes, seed):
    cmd = [str(exe), "--size", str(size), "--number", str(rocks), "--runs", str(episodes),
           "-t", str(ms / 1000.0), "-r", str(seed), "-v", "3"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"the reference failed: {r.stderr.strip()[-200:]}")
    text = r.stdout + r.stderr
    returns = [float(x) for x in re.findall(r"Total discounted reward = (-?[\d.e+-]+)", text)]
    trials = [int(x) for x in re.findall(r"Trials: no\. / max length = (\d+) /", text)]
    search = [float(x) for x in re.findall(r"Time \(CPU s\): path / expansion / backup / total = [^/]+/[^/]+/[^/]+/ *([\d.e+-]+)", text)]
    if len(returns) != episodes or not trials or len(search) != len(trials):
        fail(f"could not read the reference's output ({len(returns)} returns, {len(trials)} trial counts, {len(search)} times)")
    return {"returns": returns, "trials": trials, "search_seconds": sum(search)}


def run_crate(exe, size, rocks, ms, episodes, seed, work):
    out = work / f"crate-{seed}.json"
    cmd = [str(exe), "plan", "--domain", "rocksample", "--size", f"{size},{rocks}",
           "--planner", "despot", "--time-ms", str(ms), "--trials", str(episodes),
           "--steps", "90", "--seed", str(seed), "--json", str(out), "--quiet"]
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        fail(f"the crate failed: {r.stderr.strip()}")
    rec = json.loads(out.read_text())
    t = rec["trials"]
    return {
        "returns": [x["discounted_return"] for x in t],
        "trials": [x["despot"]["trials_per_step"] * x["steps"] for x in t],
        "steps": sum(x["steps"] for x in t),
        "search_seconds": sum(x["planning_seconds"] for x in t),
    }


def mean_se(xs):
    n = len(xs)
    m = sum(xs) / n
    var = sum((x - m) ** 2 for x in xs) / (n - 1) if n > 1 else 0.0
    return m, math.sqrt(var / n)


def write_atomic(path, data):
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("src", type=pathlib.Path)
    ap.add_argument("--size", default="7,8")
    ap.add_argument("--ms", type=int, default=100)
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--out", type=pathlib.Path)
    a = ap.parse_args()
    try:
        size, rocks = (int(x) for x in a.size.split(","))
    except ValueError:
        fail(f"--size '{a.size}' is not M,N: allowed two whole numbers, like 7,8")
    if (size, rocks) not in ((7, 8), (11, 11)):
        fail(f"--size {a.size} has no fixed layout in both programs: allowed 7,8 or 11,11")
    if a.ms < 1:
        fail(f"--ms {a.ms} is out of range: allowed at least 1")
    if a.rounds < 1 or a.episodes < a.rounds or a.episodes % a.rounds:
        fail(f"--episodes {a.episodes} is not a multiple of --rounds {a.rounds} (both at least 1)")
    out = a.out or ROOT / "bench" / "results" / f"reference_despot-{size}-{rocks}-{a.ms}ms.json"
    per = a.episodes // a.rounds
    setup = {"size": size, "rocks": rocks, "ms": a.ms, "episodes_per_round": per}
    done = json.loads(out.read_text()) if out.exists() else {"setup": setup, "rounds": []}
    if done.get("setup") != setup:
        fail(f"{out} holds another workload ({done.get('setup')}): give another --out")
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        ref = build_reference(a.src.resolve(), work)
        crate = build_crate()
        for r in range(len(done["rounds"]), a.rounds):
            seed = r + 1
            row = {"seed": seed,
                   "reference": run_reference(ref, size, rocks, a.ms, per, seed),
                   "crate": run_crate(crate, size, rocks, a.ms, per, seed, work)}
            done["rounds"].append(row)
            done["machine"] = f"{platform.machine()}, {os.cpu_count()} cores, {platform.platform()}"
            write_atomic(out, done)
            print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)
    print(f"RS({size},{rocks}), K = 500, depth 90, {a.ms} ms/step, {len(done['rounds']) * per} episodes each, one thread")
    print(f"{'program':<10} {'episodes':>8} {'discounted return':>20} {'trials/step':>12} {'trials/s':>10}")
    stats = {}
    for prog in ("reference", "crate"):
        rows = [x[prog] for x in done["rounds"]]
        rets = [v for x in rows for v in x["returns"]]
        trials = [v for x in rows for v in x["trials"]]
        if prog == "crate":
            steps = sum(x["steps"] for x in rows)
            total = sum(trials)
        else:
            steps = len(trials)
            total = sum(trials)
        secs = sum(x["search_seconds"] for x in rows)
        m, se = mean_se(rets)
        stats[prog] = (m, se, total / secs)
        print(f"{prog:<10} {len(rets):>8} {m:>12.3f} ± {se:<5.3f} {total / steps:>12.1f} {total / secs:>10.0f}")
    (mr, sr, tr), (mc, sc, tc) = stats["reference"], stats["crate"]
    comb = math.sqrt(sr ** 2 + sc ** 2)
    print(f"crate - reference: {mc - mr:+.3f} (combined SE {comb:.3f}, z = {(mc - mr) / comb if comb else 0:+.2f}); trials/s ratio {tc / tr:.2f}x")


if __name__ == "__main__":
    main()
