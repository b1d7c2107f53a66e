#!/usr/bin/env python3
"""Classic `.pomdp` files: read by the crate and by pomdp-solve, planned by POMCP and DESPOT.

Usage:
    python3 bench/classic_pomdp.py DIR [DIR ...] [--pomdp-solve BIN] [--trials N]
        [--seed S] [--timeout SECONDS] [--out bench/results/classic_pomdp.json]

The project ships none of these files. Fetch a public collection first, for example:

    git clone --depth 1 https://github.com/cassandra/pomdp-solve
    git clone --depth 1 https://github.com/abaisero/gym-pomdps
    git clone --depth 1 https://github.com/JuliaPOMDP/POMDPFiles.jl
    git clone --depth 1 https://github.com/AdaCompNUS/sarsop

and pass the folders. Every `*.pomdp` or `*.POMDP` file under them is a candidate; files with
the same bytes are one entry (every path is kept). `--pomdp-solve BIN` is a pomdp-solve binary
built from its source (`./configure && make` in the pomdp-solve folder gives
`src/pomdp-solve`): a file is "accepted by pomdp-solve" when `BIN -pomdp F -horizon 1` exits 0.

Per distinct file, with the crate's defaults for a file (`rademacher plan --help`):
- `parse`: whether the crate reads it, else its one-line refusal;
- `pomcp`: `plan --pomdp F --planner pomcp` (1000 simulations a step, the default),
  `--trials N` episodes: the mean discounted return ± SE, the wall time of the run, the
  planning time a step, and the settings line the crate printed;
- `despot`: the same with `--planner despot --sims 100` (100 trials a step).

A run refused by the crate's ceilings (`--max-hours`, here 1/12 h a run) or past `--timeout`
(default 600 s) is recorded as such. The JSON is rewritten atomically after each file, and a
rerun with the same settings skips the files it holds, so an interrupted run resumes. A
Markdown table goes beside it (`.md`). `--retry-timeouts pomcp,despot` reruns those planners'
runs recorded as past `--timeout` (after a speed-up of the crate), keeping the rest.
"""
import argparse
import hashlib
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

SCHEMA = 1
ROOT = pathlib.Path(__file__).resolve().parent.parent


def fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(2)


def atomic_write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def candidates(dirs):
    """Distinct files by content: {sha256: [paths]}, the smallest first."""
    found = {}
    paths = []
    for d in dirs:
        if not d.is_dir():
            fail(f"{d} is not a folder: pass the folders holding the .pomdp files")
        paths += [p for p in sorted(d.rglob("*")) if p.is_file()]
    # The smallest first, so that an interrupted run has the most files.
    for p in sorted(paths, key=lambda p: (p.stat().st_size, str(p))):
        if p.suffix.lower() == ".pomdp":
            data = p.read_bytes()
            if not data.strip():
                continue  # an empty file or a Git LFS placeholder fetched without its data
            found.setdefault(hashlib.sha256(data).hexdigest(), []).append(str(p))
    return found


def pomdp_solve_accepts(binary, path, timeout):
    if binary is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        try:
            r = subprocess.run([binary, "-pomdp", path, "-horizon", "1", "-o", f"{tmp}/out"],
                               capture_output=True, timeout=timeout, cwd=tmp)
        except subprocess.TimeoutExpired:
            return "timeout"
    return r.returncode == 0


def crate_run(binary, path, planner, extra, trials, seed, timeout):
    """One `plan` run: its record's summary, the wall time and the settings line, or why not."""
    with tempfile.TemporaryDirectory() as tmp:
        out = f"{tmp}/plan.json"
        cmd = [binary, "--max-hours", str(1 / 12), "plan", "--pomdp", path, "--planner", planner,
               "--trials", str(trials), "--seed", str(seed), "--json", out] + extra
        t0 = time.monotonic()
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"status": "timeout", "seconds": timeout}
        seconds = time.monotonic() - t0
        if r.returncode != 0:
            line = (r.stderr.strip().splitlines() or ["(no message)"])[-1]
            return {"status": "refused", "message": line, "seconds": seconds}
        rec = json.load(open(out))
    s = rec["summary"]
    settings = next((l for l in r.stdout.splitlines() if l.startswith("settings:")), "")
    return {
        "status": "ran",
        "seconds": seconds,
        "mean": s["discounted_return_mean"],
        "std_err": s["discounted_return_std_err"],
        "steps_mean": s["steps_mean"],
        "seconds_per_step": s["seconds_per_step_mean"],
        "settings": settings.removeprefix("settings: "),
    }


def parse_check(binary, path, timeout):
    """Whether the crate reads the file: a 1-trial, 1-step, 1-simulation plan."""
    r = crate_run(binary, path, "pomcp", ["--sims", "1", "--steps", "1", "--max-depth", "1"],
                  1, 1, timeout)
    if r["status"] == "ran":
        return {"read": True}
    return {"read": False, "message": r.get("message", r["status"])}


def cell(run):
    if run is None:
        return "-"
    if run["status"] != "ran":
        return run["status"]
    return f"{run['mean']:.3f} ± {run['std_err']:.3f} ({run['seconds']:.1f} s)"


def markdown(record):
    rows = [
        f"# Classic .pomdp files: read, and planned at the crate's defaults for a file",
        "",
        f"{record['trials']} episodes a planner, seed {record['seed']}; POMCP at 1000 "
        f"simulations a step, DESPOT at 100 trials a step; the mean discounted return ± SE "
        f"(the wall time of the whole run). Crate {record['crate_version']}; "
        f"machine: {record['machine']}. Made by `bench/classic_pomdp.py`.",
        "",
        "| file | states | pomdp-solve reads | crate reads | POMCP | DESPOT |",
        "|---|---|---|---|---|---|",
    ]
    for f in record["files"]:
        ps = {True: "yes", False: "no", None: "-"}.get(f["pomdp_solve"], f["pomdp_solve"])
        ours = "yes" if f["parse"]["read"] else f"no: {f['parse']['message']}"
        first = pathlib.Path(f['paths'][0])
        rows.append(f"| {first.parent.name}/{first.name} | {f.get('states', '-')} | {ps} | "
                    f"{ours} | {cell(f.get('pomcp'))} | {cell(f.get('despot'))} |")
    accepted = [f for f in record["files"] if f["pomdp_solve"] is True]
    read = [f for f in accepted if f["parse"]["read"]]
    rows += ["", f"pomdp-solve reads {len(accepted)} of {len(record['files'])} distinct files; "
                 f"the crate reads {len(read)} of those."]
    return "\n".join(rows) + "\n"


def states_of(path):
    """The `states:` entry's count, or its names' number, which may run on over the next
    lines up to the next `keyword:` (for the table only)."""
    text = " ".join(line.split("#")[0] for line in open(path, errors="replace"))
    m = re.search(r"(?:^|\s)states\s*:(.*?)(?:\s\S+\s*:|$)", text, re.S)
    if m is None:
        return None
    words = m.group(1).split()
    return int(words[0]) if len(words) == 1 and words[0].isdigit() else len(words)


# The planners and their budget flags: POMCP at its default 1000 simulations a step, DESPOT at
# 100 trials a step.
PLANNERS = {"pomcp": [], "despot": ["--sims", "100"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", type=pathlib.Path)
    ap.add_argument("--pomdp-solve", dest="pomdp_solve", default=None)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--rademacher", default=str(ROOT / "target/release/rademacher"))
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "bench/results/classic_pomdp.json")
    ap.add_argument("--rerun", default="",
                    help="NAME,...: rerun both planners on the files of these base names, so the "
                         "two runs of a file come from one binary in one sitting")
    ap.add_argument("--retry-timeouts", dest="retry", default="",
                    help="pomcp, despot or pomcp,despot: rerun those planners' runs recorded as "
                         "past --timeout (after a speed-up)")
    a = ap.parse_args()
    if a.trials < 1:
        fail(f"--trials = {a.trials}: allowed a whole number >= 1")
    if not (a.timeout > 0):
        fail(f"--timeout = {a.timeout}: allowed a number of seconds > 0")
    if not os.access(a.rademacher, os.X_OK):
        fail(f"{a.rademacher} is not an executable: build it with cargo build --release")
    if a.pomdp_solve is not None and not os.access(a.pomdp_solve, os.X_OK):
        fail(f"--pomdp-solve {a.pomdp_solve} is not an executable")
    version = subprocess.run([a.rademacher, "--version"], capture_output=True,
                             text=True).stdout.split()[-1]
    settings = {"trials": a.trials, "seed": a.seed, "crate_version": version}
    files = candidates(a.dirs)
    record = {"schema_version": SCHEMA, "kind": "classic-pomdp", **settings,
              "machine": f"{os.cpu_count()} cores, {os.uname().machine}, {os.uname().release}",
              "files": []}
    done = {}
    if a.out.exists():
        old = json.load(open(a.out))
        if all(old.get(k) == v for k, v in settings.items()):
            done = {f["sha256"]: f for f in old["files"]}
    digests = list(files)

    def save(i, entry=None):
        """The record so far, then `entry` (a file under way), then the files after file `i`
        that an earlier run holds, so that an interrupted rerun loses none of them."""
        later = [done[d] for d in digests[i + 1:] if d in done]
        rec = {**record, "files": record["files"] + ([entry] if entry else []) + later}
        atomic_write(a.out, json.dumps(rec, indent=1) + "\n")
        atomic_write(a.out.with_suffix(".md"), markdown(rec))

    for i, (digest, paths) in enumerate(files.items()):
        path = paths[0]
        if digest in done:
            entry = done[digest]
            entry["paths"] = paths
            entry["states"] = states_of(path)
            rerun = any(pathlib.Path(q).name in a.rerun.split(",") for q in paths)
            again = [p for p in PLANNERS if entry["parse"]["read"] and (rerun or (
                p in a.retry.split(",") and entry.get(p, {}).get("status") == "timeout"))]
        else:
            print(f"[{i + 1}/{len(files)}] {path}", file=sys.stderr, flush=True)
            entry = {"sha256": digest, "paths": paths, "states": states_of(path),
                     "pomdp_solve": pomdp_solve_accepts(a.pomdp_solve, path, a.timeout),
                     "parse": parse_check(a.rademacher, path, a.timeout)}
            again = list(PLANNERS) if entry["parse"]["read"] else []
        for planner in again:
            if digest in done:
                print(f"[{i + 1}/{len(files)}] {path}: {planner} again", file=sys.stderr,
                      flush=True)
            entry[planner] = crate_run(a.rademacher, path, planner, PLANNERS[planner],
                                       a.trials, a.seed, a.timeout)
            save(i, entry)
        record["files"].append(entry)
        save(i)
    print(markdown(record))


if __name__ == "__main__":
    main()
