#!/usr/bin/env python3
"""Side-by-side speed of this crate's POMCP and Silver's reference C++ POMCP, on one machine.

Usage:
    python3 bench/reference_pomcp.py SRC [--knowledge legal|smart|both] [--runs N] [--rounds R]

SRC is a source tree of Silver's POMCP, for example the OliverShao/POMCP copy (a folder
holding src/mcts.cpp). The script ships none of its code: it builds SRC/src/*.cpp with g++
-O3 -DNDEBUG (the reference's own CXXFLAGS, less -g and the warnings; on x86-64 also
-march=x86-64-v2, the instruction set the crate is built for) and Boost
program_options into a temporary folder, and builds this crate with `cargo build --release`.

Workload (issue 21): Rock Sample (11,11), 1024 simulations per step, depth and episode length
90 (accuracy 0.01 at gamma 0.95), UCB c = 20, a fresh tree every step, the reference's
particle budget and deprivation rule, one thread. Legal knowledge is
`--treeknowledge 1 --rolloutknowledge 1` against `--tree legal --rollout legal`; smart is
the reference's preferred rollouts, `--treeknowledge 1 --rolloutknowledge 2`, against
`--tree legal --rollout smart`.

Each round runs the reference for N episodes, then the crate for N episodes, so both see the
same machine state; R rounds alternate. A program's time is the wall-clock time of its whole
process; its simulations are 1024 per step played. The reference prints no step count, so its
steps are counted once from a `--verbose 1` replay (untimed; its episodes are the same, since
it seeds rand() the same way every run, which the script checks by the returns). The crate's
steps and simulations are read from its JSON record. Prints each round, each program's
simulations per second over all rounds, and their ratio.
"""
import argparse
import json
import os
import pathlib
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time

SIMS = 1024
# The crate builds for x86-64-v2 on x86-64 (.cargo/config.toml), so the reference gets the same.
MARCH = ["-march=x86-64-v2"] if platform.machine() in ("x86_64", "AMD64") else []
ROOT = pathlib.Path(__file__).resolve().parent.parent
KNOWLEDGE = {
    "legal": (["--treeknowledge", "1", "--rolloutknowledge", "1"],
              ["--tree", "legal", "--rollout", "legal"]),
    "smart": (["--treeknowledge", "1", "--rolloutknowledge", "2"],
              ["--tree", "legal", "--rollout", "smart"]),
}


def fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(2)


def build_reference(src, out_dir):
    files = sorted(p for p in (src / "src").glob("*.cpp") if not p.name.startswith("._"))
    if not (src / "src" / "mcts.cpp").is_file():
        fail(f"reference source '{src}' has no src/mcts.cpp: allowed a source tree of Silver's POMCP (the OliverShao/POMCP copy)")
    if shutil.which("g++") is None:
        fail("g++ not found: allowed a machine with g++ and libboost-program-options-dev")
    exe = out_dir / "pomcp"
    cmd = ["g++", "-O3", "-DNDEBUG"] + MARCH + ["-o", str(exe)] + [str(f) for f in files] + ["-lboost_program_options"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        first = next((l for l in r.stderr.splitlines() if "error" in l), r.stderr.strip()[:200])
        fail(f"reference source '{src}' does not build with g++ and Boost program_options: {first.strip()}")
    return exe


def build_crate():
    r = subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        fail("cargo build --release failed: " + r.stderr.strip().splitlines()[-1])
    return ROOT / "target" / "release" / "rademacher"


def reference_args(exe, knowledge, runs, verbose, out):
    return [str(exe), "--problem", "rocksample", "--size", "11", "--number", "11",
            "--mindoubles", "10", "--maxdoubles", "10", "--runs", str(runs),
            "--verbose", str(verbose), "--outputfile", str(out)] + KNOWLEDGE[knowledge][0]


def reference_returns(stdout):
    return [float(m) for m in re.findall(r"^Discounted return = (-?[\d.e+-]+), average", stdout, re.M)]


def run_reference(exe, knowledge, runs, tmp):
    t0 = time.perf_counter()
    r = subprocess.run(reference_args(exe, knowledge, runs, 0, tmp / "ref.txt"), capture_output=True, text=True, cwd=tmp)
    secs = time.perf_counter() - t0
    if r.returncode != 0:
        fail(f"the reference exited with {r.returncode}: {r.stderr.strip()[:200]}")
    return secs, reference_returns(r.stdout)


def reference_steps(exe, knowledge, runs, tmp, returns):
    r = subprocess.run(reference_args(exe, knowledge, runs, 1, tmp / "ref.txt"), capture_output=True, text=True, cwd=tmp)
    if reference_returns(r.stdout) != returns:
        fail("the reference's verbose replay played other episodes; its step count is unknown")
    stranded = len(re.findall(r"^Out of particles", r.stdout, re.M))
    return len(re.findall(r"^Reward ", r.stdout, re.M)), stranded


def run_crate(exe, knowledge, runs, seed, tmp):
    out = tmp / f"crate-{seed}.json"
    cmd = [str(exe), "plan", "--domain", "rocksample", "--size", "11,11", "--planner", "pomcp",
           "--sims", str(SIMS), "--ucb", "20", "--no-reuse", "--trials", str(runs), "--seed", str(seed),
           "--json", str(out), "--quiet"] + KNOWLEDGE[knowledge][1]
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    secs = time.perf_counter() - t0
    if r.returncode != 0:
        fail("rademacher plan failed: " + r.stderr.strip())
    rec = json.loads(out.read_text())
    trials = rec["trials"]
    return secs, sum(t["sims"] for t in trials), sum(t["steps"] for t in trials), [t["discounted_return"] for t in trials]


def mean_se(xs):
    n = len(xs)
    m = sum(xs) / n
    v = sum((x - m) ** 2 for x in xs) / (n - 1) if n > 1 else 0.0
    return m, (v / n) ** 0.5


def bench(ref, crate, knowledge, runs, rounds, tmp):
    print(f"\n## {knowledge} knowledge: RS(11,11), {SIMS} simulations, depth 90, c = 20, fresh tree, one thread, {runs} episodes per program per round")
    ref_secs, crate_secs, crate_sims, ref_rets, crate_rets = 0.0, 0.0, 0, [], []
    ref_steps = None
    for k in range(rounds):
        rs, rr = run_reference(ref, knowledge, runs, tmp)
        if ref_steps is None:
            ref_steps, stranded = reference_steps(ref, knowledge, runs, tmp, rr)
            if stranded:
                print(f"note: {stranded} reference episodes ran out of particles")
        cs, csims, csteps, cr = run_crate(crate, knowledge, runs, k + 1, tmp)
        ref_secs += rs
        crate_secs += cs
        crate_sims += csims
        ref_rets += rr
        crate_rets += cr
        print(f"round {k + 1}: reference {SIMS * ref_steps / rs:,.0f} sims/s ({ref_steps} steps in {rs:.2f} s); "
              f"rademacher {csims / cs:,.0f} sims/s ({csteps} steps in {cs:.2f} s)")
    ref_sims = SIMS * ref_steps * rounds
    a, b = ref_sims / ref_secs, crate_sims / crate_secs
    rm, rse = mean_se(ref_rets)
    cm, cse = mean_se(crate_rets)
    print(f"reference:  {ref_sims:,} simulations in {ref_secs:.2f} s = {a:,.0f} sims/s; discounted return {rm:.2f} ± {rse:.2f} "
          f"(its {runs} episodes, the same every round)")
    print(f"rademacher: {crate_sims:,} simulations in {crate_secs:.2f} s = {b:,.0f} sims/s; discounted return {cm:.2f} ± {cse:.2f} "
          f"({runs * rounds} episodes, seeds 1 to {rounds})")
    print(f"ratio (rademacher / reference): {b / a:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", help="source tree of Silver's POMCP (holding src/mcts.cpp)")
    ap.add_argument("--knowledge", choices=["legal", "smart", "both"], default="both")
    ap.add_argument("--runs", type=int, default=20, help="episodes per program per round (default 20)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    a = ap.parse_args()
    if a.runs < 2:
        fail(f"--runs {a.runs} is out of range: allowed at least 2")
    if a.rounds < 1:
        fail(f"--rounds {a.rounds} is out of range: allowed at least 1")
    src = pathlib.Path(a.src)
    if not src.is_dir():
        fail(f"reference source '{src}' is not a folder: allowed a source tree of Silver's POMCP (the OliverShao/POMCP copy)")
    with tempfile.TemporaryDirectory() as t:
        tmp = pathlib.Path(t)
        ref = build_reference(src.resolve(), tmp)
        crate = build_crate()
        cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "unknown CPU")
        print(f"# reference_pomcp.py, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {cpu}, {os.cpu_count()} cores")
        print(f"# reference built from {src.resolve()} with g++ -O3 -DNDEBUG {' '.join(MARCH)}; rademacher {crate}")
        for k in (["legal", "smart"] if a.knowledge == "both" else [a.knowledge]):
            bench(ref, crate, k, a.runs, a.rounds, tmp)


if __name__ == "__main__":
    main()
