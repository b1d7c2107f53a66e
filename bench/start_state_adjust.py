#!/usr/bin/env python3
"""The crate's side of a DESPOT bench record, adjusted for how many rocks its start states had good.

Usage:
    python3 bench/start_state_adjust.py RECORD.json [RECORD.json ...]

RECORD is a record of bench/reference_despot.py. The two programs draw their own start states,
and on Rock Sample the number of good rocks moves the return by far more than the search does
(about 2 to 4 a rock at these sizes). The crate's start states are known: trial t of seed s
draws its world from the planner stream [t, 0] (`cargo run --release --example
rs_start_states`, which this script runs; it obeys CARGO_TARGET_DIR). Each rock is good with
probability 1/2, so the expected count is n/2 for n rocks.

Per record, the script fits the crate's returns on its good-rock counts by least squares and
reads the fit at the expected count: the regression estimate of the crate's mean return over
the true start-state distribution. Its standard error is s * sqrt(1/N + (gbar - n/2)^2 / Sxx),
s the residual standard deviation, N the episodes, gbar their mean count and Sxx the counts'
sum of squared deviations. Where the record keeps the reference's start states for every
round (`start_good`, `start_seen`, from the grids it prints; records made before 2026-12-18
lack them), the reference's returns are adjusted in the same way, a rock hidden under the robot
counting a half; otherwise its mean is left as it is, with its own luck in its SE. Prints, per
record: the crate's mean count against n/2 (with the SE of a mean of N counts, sqrt(n/4/N)),
the fitted slopes, the raw and adjusted means, and z for both.
"""
import math
import pathlib
import subprocess
import sys

from reference_despot import ROOT, fail, mean_se, read_record


def good_counts(size, rocks, seeds, trials):
    """{(seed, trial): good rocks} for seeds in [min, max] and trials 0..trials."""
    cmd = ["cargo", "run", "--release", "--quiet", "--example", "rs_start_states", "--",
           str(size), str(rocks), str(min(seeds)), str(max(seeds)), str(trials)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        fail("the rs_start_states example failed: " + (r.stderr.strip().splitlines() or ["?"])[-1])
    out = {}
    for line in r.stdout.splitlines():
        s, t, g, _ = line.split()
        out[(int(s), int(t))] = int(g)
    return out


def adjust(path):
    setup, rounds = read_record(path)
    size, rocks, per = setup["size"], setup["rocks"], setup["episodes_per_round"]
    if len(rounds) < 2:
        fail(f"{path} holds {len(rounds)} rounds: allowed at least 2")
    counts = good_counts(size, rocks, [r["seed"] for r in rounds], per)
    y, g = [], []
    for r in rounds:
        for t, v in enumerate(r["crate"]["returns"]):
            y.append(v)
            g.append(counts[(r["seed"], t)])
    n, mu = len(y), rocks / 2
    adj, adj_se, mg, b = regression(y, g, mu, path)
    cm, cs = mean_se(y)
    ref_y = [v for r in rounds for v in r["reference"]["returns"]]
    rm, rs = mean_se(ref_y)
    lam = f", lambda {setup['lambda']:g}" if "lambda" in setup else ""
    print(f"{path.name}: RS({size},{rocks}), {setup['ms']} ms{lam}, {n} crate episodes")
    print(f"  crate's good rocks a start state: {mg:.2f} (expected {mu:g}, SE of a mean of {n}: {math.sqrt(rocks / 4 / n):.2f}); slope {b:.2f} a rock")
    crate = f"  crate raw {cm:.2f} ± {cs:.2f}, adjusted {adj:.2f} ± {adj_se:.2f}"
    # The reference's start states, where the record keeps them for every round (a rock the
    # robot hides counts a half); otherwise its raw mean stands in for its adjusted one.
    if all("start_good" in r["reference"] for r in rounds):
        ref_g = [gd + (rocks - sn) / 2 for r in rounds
                 for gd, sn in zip(r["reference"]["start_good"], r["reference"]["start_seen"])]
        ra, ra_se, rg, rb = regression(ref_y, ref_g, mu, path)
        print(f"  reference's good rocks a start state: {rg:.2f}; slope {rb:.2f} a rock")
        print(f"{crate}; reference raw {rm:.2f} ± {rs:.2f}, adjusted {ra:.2f} ± {ra_se:.2f}")
    else:
        ra, ra_se = rm, rs
        kept = sum("start_good" in r["reference"] for r in rounds)
        print(f"{crate}; reference {rm:.2f} ± {rs:.2f} (its start states kept in {kept} of {len(rounds)} rounds)")
    print(f"  z raw {(cm - rm) / math.hypot(cs, rs):+.2f}, z adjusted {(adj - ra) / math.hypot(adj_se, ra_se):+.2f}")


def regression(y, g, mu, path):
    """The least-squares fit of returns `y` on good-rock counts `g`, read at the expected count
    `mu`: (estimate, its SE, the mean count, the slope)."""
    n = len(y)
    my, mg = sum(y) / n, sum(g) / n
    sxx = sum((a - mg) ** 2 for a in g)
    if sxx == 0:
        fail(f"{path}: every start state has {g[0]} good rocks, so no slope can be fitted")
    b = sum((a - mg) * (c - my) for a, c in zip(g, y)) / sxx
    s2 = sum((c - my - b * (a - mg)) ** 2 for a, c in zip(g, y)) / (n - 2)
    return my - b * (mg - mu), math.sqrt(s2 * (1 / n + (mg - mu) ** 2 / sxx)), mg, b


def main():
    if len(sys.argv) < 2:
        fail("no record given: allowed one or more records of bench/reference_despot.py")
    for p in sys.argv[1:]:
        adjust(pathlib.Path(p))


if __name__ == "__main__":
    main()
