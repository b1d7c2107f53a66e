#!/usr/bin/env python3
"""Side-by-side DESPOT: this crate's and the reference C++ (AdaCompNUS/despot), on one machine.

Usage:
    python3 bench/reference_despot.py SRC [--size 7,8] [--ms 100] [--episodes 200]
        [--rounds 10] [--lambda 0] [--shard I/N] [--out bench/results/reference_despot-7-8-100ms.json]

SRC is a source tree of AdaCompNUS/despot (a folder holding src/solver/despot.cpp and
examples/cpp_models/rock_sample). The script ships none of its code: it copies SRC into a
temporary folder and builds it there with its own Makefiles (g++ and make) and `CXX="g++
-march=x86-64-v2"` on x86-64, the instruction set `.cargo/config.toml` builds the crate for
(recorded as `setup.reference_cxx`; records made before 2026-12-25 built the reference for the
baseline x86-64), then the crate with `cargo build --release`.

Workload (issue 24): Rock Sample RS(m, n), K = 500 scenarios, depth 90, gamma 0.95, xi 0.95,
lambda 0 (the reference's defaults; `--lambda L` gives AR-DESPOT, the reference's `-p L`), its
default bounds (the MDP upper bound, the east lower bound; the crate's Rock Sample hooks are
the same bounds), `--ms` of search per step, episodes of at most 90 steps, one thread each.

Layouts: 7,8 and 11,11 have the fixed layouts both programs share (Silver's POMCP uses them
too). Any other size is laid out at random by the reference, from its seed: each round then
reads the layout the reference printed for its seed (its first state, at -v 3) and hands the
same cells to the crate (`plan --rock-cells`), so both programs play the same layouts. The
layouts go into --out with the round.

Start states: each round also keeps, per reference episode, the rocks its start grid shows
good and the rocks it shows at all (`start_good`, `start_seen`; a rock under the robot is
hidden), so that bench/start_state_adjust.py can adjust both programs' returns for their luck
in good rocks. Records made before 2026-12-18 lack them.

Each round runs the reference for episodes/rounds episodes, then the crate for as many, so
both see the same machine state; rounds alternate and use seeds 1, 2, .... After each round
the per-episode returns and per-step trial counts go to --out (rewritten atomically), and a
rerun with the same --out skips the rounds it holds, so a long run can be resumed. Prints,
per program: episodes, mean discounted return ± SE, trials per step, and trials per second
of search (the reference's search time is its own `Time (CPU s) ... total`; the crate's its
`planning_seconds`), then the difference of the means with its combined SE, and the ratio
of trials per second.

Shards: `--shard I/N` (0 <= I < N) runs only the rounds r (counted from 0) with r % N == I, so N
workers, on N cores or N machines, can share one --out. Each worker re-reads --out under a lock
before each round and before each write, so none overwrites another's rounds; the rounds are kept
sorted by seed. Any worker's last table covers every round --out holds by then.
"""
import argparse
import fcntl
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


MARCH = ["-march=x86-64-v2"] if platform.machine() in ("x86_64", "AMD64") else []
REFERENCE_CXX = " ".join(["g++"] + MARCH)


def build_reference(src, work):
    if not (src / "src" / "solver" / "despot.cpp").is_file():
        fail(f"reference source '{src}' has no src/solver/despot.cpp: allowed a source tree of AdaCompNUS/despot")
    for tool in ("g++", "make"):
        if shutil.which(tool) is None:
            fail(f"{tool} not found: allowed a machine with g++ and make")
    tree = work / "despot"
    shutil.copytree(src, tree, ignore=shutil.ignore_patterns("build", ".git"))
    ex = tree / "examples" / "cpp_models" / "rock_sample"
    # The same instruction set as the crate's build (.cargo/config.toml): CXX on make's command
    # line reaches the library's Makefile too, so every object and the link get -march.
    r = subprocess.run(["make", "RS_BIN", f"CXX={REFERENCE_CXX}"], cwd=ex, capture_output=True,
                       text=True)
    if r.returncode != 0:
        first = next((l for l in r.stderr.splitlines() if "error" in l), r.stderr.strip()[:200])
        fail(f"reference source '{src}' does not build with make: {first.strip()}")
    return ex / "rock_sample"


def build_crate():
    r = subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        fail("cargo build --release failed: " + r.stderr.strip().splitlines()[-1])
    return ROOT / "target" / "release" / "rademacher"


def start_grids(text, size):
    """The rows, top down, of the grid the reference prints after each `Initial state:` (at
    -v 3): one grid an episode."""
    border = "# " * (size + 1) + "#"
    grids = []
    for part in text.split("Initial state:")[1:]:
        lines = part.splitlines()
        top = next((k for k, l in enumerate(lines) if l.strip() == border), None)
        if top is None or top + size >= len(lines):
            fail("could not find a start grid in the reference's output")
        grids.append(lines[top + 1 : top + 1 + size])
    return grids


def read_layout(grid, size, rocks):
    """The rock cells of a start grid (rows top down, `R` the robot, `.` an empty cell, `i$` or
    `iX` rock i, good or bad); a rock hidden under the robot is on the start cell
    (0, size // 2)."""
    cells = {}
    for row, line in enumerate(grid):
        y, x, k = size - 1 - row, 0, 2
        while x < size:
            if line[k] in "R.":
                k += 2
            else:
                j = k
                while line[j].isdigit():
                    j += 1
                if j == k or line[j] not in "$X":
                    fail(f"could not read the reference's grid at row {y}: '{line}'")
                cells[int(line[k:j])] = (x, y)
                k = j + 1
            x += 1
    hidden = [i for i in range(rocks) if i not in cells]
    if len(hidden) > 1:
        fail(f"the reference's grid shows {len(cells)} of {rocks} rocks")
    for i in hidden:
        cells[i] = (0, size // 2)
    return [cells[i] for i in range(rocks)]


def start_rocks(grids):
    """Per start grid: the rocks it shows good (`$`), and the rocks it shows at all (`$` or `X`;
    a rock under the robot is hidden)."""
    good = [sum(l.count("$") for l in g) for g in grids]
    seen = [sum(l.count("$") + l.count("X") for l in g) for g in grids]
    return good, seen


def run_reference(exe, size, rocks, ms, episodes, seed, lam):
    cmd = [str(exe), "--size", str(size), "--number", str(rocks), "--runs", str(episodes),
           "-t", str(ms / 1000.0), "-r", str(seed), "-v", "3"]
    if lam > 0:
        cmd += ["-p", str(lam)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"the reference failed: {r.stderr.strip()[-200:]}")
    text = r.stdout + r.stderr
    returns = [float(x) for x in re.findall(r"Total discounted reward = (-?[\d.e+-]+)", text)]
    trials = [int(x) for x in re.findall(r"Trials: no\. / max length = (\d+) /", text)]
    search = [float(x) for x in re.findall(r"Time \(CPU s\): path / expansion / backup / total = [^/]+/[^/]+/[^/]+/ *([\d.e+-]+)", text)]
    if len(returns) != episodes or not trials or len(search) != len(trials):
        fail(f"could not read the reference's output ({len(returns)} returns, {len(trials)} trial counts, {len(search)} times)")
    grids = start_grids(text, size)
    if len(grids) != episodes:
        fail(f"could not read the reference's start states ({len(grids)} for {episodes} episodes)")
    good, seen = start_rocks(grids)
    row = {"returns": returns, "trials": trials, "search_seconds": sum(search),
           "start_good": good, "start_seen": seen}
    if (size, rocks) not in FIXED:
        row["layout"] = read_layout(grids[0], size, rocks)
    return row


FIXED = ((7, 8), (11, 11))


def run_crate(exe, size, rocks, budget, episodes, seed, work, lam, layout):
    """The crate's episodes of one round; budget is the search budget's flags, like
    ["--time-ms", "100"] or ["--sims", "100"]."""
    out = work / f"crate-{seed}.json"
    cmd = [str(exe), "plan", "--domain", "rocksample", "--size", f"{size},{rocks}",
           "--planner", "despot", *budget, "--trials", str(episodes),
           "--steps", "90", "--seed", str(seed), "--json", str(out), "--quiet"]
    if lam > 0:
        cmd += ["--lambda", str(lam)]
    if layout is not None:
        cmd += ["--rock-cells", ";".join(f"{x},{y}" for x, y in layout)]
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


def read_record(path):
    """The setup and rounds of a record of this script; one line and exit 2 if it is not one."""
    try:
        d = json.loads(path.read_text())
        setup, rounds = d["setup"], d["rounds"]
        setup["size"], setup["rocks"], setup["episodes_per_round"]
    except (OSError, ValueError, KeyError, TypeError):
        fail(f"{path} is not a record of bench/reference_despot.py")
    return setup, rounds


def mean_se(xs):
    n = len(xs)
    m = sum(xs) / n
    var = sum((x - m) ** 2 for x in xs) / (n - 1) if n > 1 else 0.0
    return m, math.sqrt(var / n)


def write_atomic(path, data):
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(tmp, path)


class Record:
    """The --out file shared by the workers of a sharded run: each read and write holds an
    exclusive lock on a sibling `.lock` file."""

    def __init__(self, path, setup):
        self.path, self.setup = path, setup
        self.lock = path.with_suffix(path.suffix + ".lock")
        if path.is_dir():
            fail(f"--out {path} is a folder: allowed a file name")
        path.parent.mkdir(parents=True, exist_ok=True)

    def _locked(self, update):
        with open(self.lock, "w") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            done = {"setup": self.setup, "rounds": []}
            if self.path.exists():
                try:
                    done = json.loads(self.path.read_text())
                except (ValueError, UnicodeDecodeError):
                    fail(f"{self.path} is not a bench record: give another --out")
            if not isinstance(done, dict) or done.get("setup") != self.setup:
                fail(f"{self.path} holds another workload ({done.get('setup')}): give another --out")
            if update is not None:
                update(done)
                done["rounds"].sort(key=lambda x: x["seed"])
                write_atomic(self.path, done)
            return done

    def read(self):
        return self._locked(None)

    def add(self, row):
        def update(done):
            if all(x["seed"] != row["seed"] for x in done["rounds"]):
                done["rounds"].append(row)
            done["machine"] = f"{platform.machine()}, {os.cpu_count()} cores, {platform.platform()}"
        self._locked(update)


def parse_shard(text):
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        fail(f"--shard '{text}' is not I/N: allowed two whole numbers, like 0/2")
    if not (n >= 1 and 0 <= i < n):
        fail(f"--shard {text} is out of range: allowed I/N with N >= 1 and 0 <= I < N")
    return i, n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("src", type=pathlib.Path)
    ap.add_argument("--size", default="7,8")
    ap.add_argument("--ms", type=int, default=100)
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--lambda", dest="lam", type=float, default=0.0)
    ap.add_argument("--shard", default="0/1")
    ap.add_argument("--out", type=pathlib.Path)
    a = ap.parse_args()
    shard, shards = parse_shard(a.shard)
    try:
        size, rocks = (int(x) for x in a.size.split(","))
    except ValueError:
        fail(f"--size '{a.size}' is not M,N: allowed two whole numbers, like 7,8")
    if not (2 <= size <= 64 and 1 <= rocks <= min(16, size * size - 1)):
        fail(f"--size {a.size} is out of range: allowed a side in 2..=64 and 1..=16 rocks that fit")
    if not (a.lam >= 0 and math.isfinite(a.lam)):
        fail(f"--lambda {a.lam} is out of range: allowed a finite number >= 0")
    if a.ms < 1:
        fail(f"--ms {a.ms} is out of range: allowed at least 1")
    if a.rounds < 1 or a.episodes < a.rounds or a.episodes % a.rounds:
        fail(f"--episodes {a.episodes} is not a multiple of --rounds {a.rounds} (both at least 1)")
    lam_stem = f"-l{a.lam:g}" if a.lam > 0 else ""
    out = a.out or ROOT / "bench" / "results" / f"reference_despot-{size}-{rocks}-{a.ms}ms{lam_stem}.json"
    per = a.episodes // a.rounds
    setup = {"size": size, "rocks": rocks, "ms": a.ms, "episodes_per_round": per,
             "reference_cxx": REFERENCE_CXX}
    if a.lam > 0:
        setup["lambda"] = a.lam
    record = Record(out, setup)
    record.read()  # refuses an --out that holds another workload, before anything is built
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        ref = build_reference(a.src.resolve(), work)
        crate = build_crate()
        for r in range(shard, a.rounds, shards):
            seed = r + 1
            if any(x["seed"] == seed for x in record.read()["rounds"]):
                continue
            reference = run_reference(ref, size, rocks, a.ms, per, seed, a.lam)
            layout = reference.get("layout")
            row = {"seed": seed,
                   "reference": reference,
                   "crate": run_crate(crate, size, rocks, ["--time-ms", str(a.ms)], per, seed, work,
                                        a.lam, layout)}
            record.add(row)
            print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)
    done = record.read()
    name = f"AR-DESPOT (lambda = {a.lam:g})" if a.lam > 0 else "DESPOT"
    where = "" if (size, rocks) in FIXED else ", each round on the layout the reference drew from its seed"
    print(f"{name}, RS({size},{rocks}){where}, K = 500, depth 90, {a.ms} ms/step, {len(done['rounds']) * per} episodes each, one thread")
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
