"""Quickstart: an estimate, a bound and 10 episodes of POMCP and OO-POMCP at their defaults,
on Tiger (the shipped .pomdp file) and on a tabular model of your own (two light bulbs, from numpy arrays).

    pip install ./python      # from a clone of the repository
    python python/examples/quickstart.py
"""

import time
from pathlib import Path

import numpy as np

import rademacher as rad

ROOT = Path(__file__).resolve().parents[2]


def timed(what, f, **kw):
    t = time.perf_counter()
    r = f(**kw)
    print(f"  {what}: {time.perf_counter() - t:.2f} s")
    return r


def bulbs(n=2):
    """n bulbs, each working (0) or broken (1); inspect(j) costs 1 and reads bulb j right
    with probability 0.8; replace(j) earns 10 for a broken bulb, -5 for a working one."""
    acts = 2 * n
    transition, observation, reward = [], [], []
    for j in range(n):
        t = np.tile([[0.9, 0.1], [0.0, 1.0]], (acts, 1, 1))
        t[n + j] = [[1.0, 0.0], [1.0, 0.0]]
        o = np.tile([[1.0, 0.0], [1.0, 0.0]], (acts, 1, 1))
        o[j] = [[0.8, 0.2], [0.2, 0.8]]
        r = np.zeros((acts, 2))
        r[n + j] = [-5.0, 10.0]
        transition.append(t)
        observation.append(o)
        reward.append(r)
    shared = np.where(np.arange(acts) < n, -1.0, 0.0)
    names = [f"inspect{j}" for j in range(n)] + [f"replace{j}" for j in range(n)]
    return rad.TabularModel(
        [np.array([0.7, 0.3])] * n, transition, observation, reward, shared, actions=names
    )


def main():
    print(f"rademacher {rad.__version__}")
    for name, model in [("Tiger", str(ROOT / "models" / "tiger.pomdp")), ("two bulbs", bulbs())]:
        print(name)
        e = timed("estimate", rad.estimate, model=model, horizons=[1, 2], sup="exact", quiet=True)
        for row in e["summary"]:
            print(f"    |C| = {row['factors']}, H = {row['horizon']}: R_hat = {row['r_hat_max_mean']:.3f}")
        b = timed("bound", rad.bound, model=model, joint=True, n=[1000], horizon=2, sigma_draws=100)
        print(f"    {len(b['rows'])} bound row(s) at n = 1000")
        for planner in ("pomcp", "oo-pomcp"):
            # Every planner setting at its default for the model (a .pomdp file's defaults are
            # stated by `rademacher plan --help` and in the record's params).
            p = timed(f"10 episodes of {planner}", rad.plan, model=model, planner=planner,
                      trials=10, quiet=True)
            s, q = p["summary"], p["params"]["search"]
            print(f"    discounted return {s['discounted_return_mean']:.2f} ± {s['discounted_return_std_err']:.2f}, {s['sims_per_second_mean']:,.0f} sims/s")
            print(f"    defaults: {q['budget']['sims']} simulations, {p['params']['steps']} steps, "
                  f"UCB c {q['ucb']:.4g}, rollout {q['rollout']}, exact belief "
                  f"{'on' if q.get('exact_belief') else 'off'}")
            if name == "Tiger":
                print("    (the optimum at Tiger's start belief is 19.37: pomdp-solve, SARSOP)")

if __name__ == "__main__":
    main()
