#!/usr/bin/env python3
"""The crate's DESPOT at a fixed trial count per step, on the rounds of a bench record.

Usage:
    python3 bench/despot_fixed_trials.py RECORD.json --trials N [--tree legal|pure]
        [--shard I/N] [--out OUT.json]

RECORD is a record of bench/reference_despot.py. For each of its rounds, the crate plays the
round's seed, episodes and layout (the reference's, where the record keeps one) again with the
same settings (K = 500, depth 90, the record's lambda), but with `plan --sims N`: N trials a
step in place of the record's time budget (fewer where the root's gap closes first, as in the
reference). The crate draws trial t's start state from its seed alone, whatever the budget, so
each episode here starts where the record's crate episode started, and the two pair episode by
episode.

`--tree pure` has each node offer every action, as the reference's does, in place of the
crate's default of the legal ones (`plan --tree`).

The question it answers: is a gap between the two programs in a record the crate's larger
trial count, or something else? At N near the reference's trials a step, the crate should
play as the reference does, if the two search alike.

After each round the returns go to --out (default: RECORD's name with -sims N, and -pure for
--tree pure), rewritten atomically; a rerun skips the rounds --out holds. `--shard I/N` runs the
rounds r with r % N == I, and N workers can share one --out, as in reference_despot.py. Prints
the crate at N trials against the reference (by round, each round one layout), against the
record's crate (by episode, the same start states) and, where the replay at the other --tree
sits beside --out under its default name, against that (by episode), each as the mean difference
± SE and z.
"""
import argparse
import json
import pathlib
import sys
import tempfile

from reference_despot import (Record, build_crate, fail, mean_se, parse_shard, read_record,
                              run_crate)


def default_out(record, trials, tree):
    """Where a replay at `trials` a step and `tree` knowledge goes unless --out says."""
    pure = "-pure" if tree == "pure" else ""
    return record.with_name(f"{record.stem}-sims{trials}{pure}.json")


def round_means(rows):
    return [sum(v) / len(v) for v in rows]


def paired(xs, ys):
    d = [x - y for x, y in zip(xs, ys)]
    m, se = mean_se(d)
    z = m / se if se else 0.0
    return f"{m:+.3f} ± {se:.3f} (z = {z:+.2f}, n = {len(d)}, ahead in {sum(1 for v in d if v > 0)})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("record", type=pathlib.Path)
    ap.add_argument("--trials", type=int, required=True)
    ap.add_argument("--tree", choices=("legal", "pure"), default="legal")
    ap.add_argument("--shard", default="0/1")
    ap.add_argument("--out", type=pathlib.Path)
    a = ap.parse_args()
    shard, shards = parse_shard(a.shard)
    if a.trials < 1:
        fail(f"--trials {a.trials} is out of range: allowed at least 1")
    setup, rounds = read_record(a.record)
    if not rounds:
        fail(f"{a.record} holds no rounds: allowed a record with at least one")
    size, rocks, per = setup["size"], setup["rocks"], setup["episodes_per_round"]
    lam = setup.get("lambda", 0.0)
    out = a.out or default_out(a.record, a.trials, a.tree)
    if out.resolve() == a.record.resolve():
        fail(f"--out {out} is the record itself: allowed another file")
    workload = {"record": a.record.name, "trials_per_step": a.trials, **setup}
    if a.tree == "pure":
        workload["tree"] = "pure"
    record = Record(out, workload)
    record.read()
    budget = ["--sims", str(a.trials), "--tree", a.tree]
    with tempfile.TemporaryDirectory() as tmp:
        crate = build_crate()
        for r in range(shard, len(rounds), shards):
            src = rounds[r]
            if any(x["seed"] == src["seed"] for x in record.read()["rounds"]):
                continue
            row = run_crate(crate, size, rocks, budget, per, src["seed"],
                            pathlib.Path(tmp), lam, src["reference"].get("layout"))
            record.add({"seed": src["seed"], "crate": row})
            print(f"round {r + 1}/{len(rounds)} done", file=sys.stderr)
    done = {x["seed"]: x["crate"] for x in record.read()["rounds"]}
    both = [x for x in rounds if x["seed"] in done]
    fixed = [v for x in both for v in done[x["seed"]]["returns"]]
    timed = [v for x in both for v in x["crate"]["returns"]]
    m, se = mean_se(fixed)
    name = f"AR-DESPOT (lambda = {lam:g})" if lam > 0 else "DESPOT"
    print(f"{name}, RS({size},{rocks}), the crate at {a.trials} trials a step ({a.tree} tree) on {len(both)} of "
          f"{len(rounds)} rounds of {a.record.name} ({len(fixed)} episodes)")
    print(f"crate at {a.trials} trials: {m:.3f} ± {se:.3f}")
    for prog in ("reference", "crate"):
        mm, ss = mean_se([v for x in both for v in x[prog]["returns"]])
        print(f"record's {prog}: {mm:.3f} ± {ss:.3f}")
    print("minus the reference, by round: " + paired(
        round_means([done[x["seed"]]["returns"] for x in both]),
        round_means([x["reference"]["returns"] for x in both])))
    print("minus the record's crate, by episode: " + paired(fixed, timed))
    # The replay at the other tree knowledge, where it sits beside this one under its default name.
    other = "legal" if a.tree == "pure" else "pure"
    twin = default_out(a.record, a.trials, other)
    if twin.exists() and twin.resolve() != out.resolve():
        rows = {x["seed"]: x["crate"]["returns"] for x in json.loads(twin.read_text())["rounds"]}
        seeds = [x["seed"] for x in both if x["seed"] in rows]
        print(f"minus the crate at {a.trials} trials with the {other} tree, by episode: " + paired(
            [v for sd in seeds for v in done[sd]["returns"]], [v for sd in seeds for v in rows[sd]]))


if __name__ == "__main__":
    main()
