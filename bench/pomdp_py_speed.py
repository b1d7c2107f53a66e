"""POMCP simulations per second from Python: the crate's package against pomdp_py 1.3.5.1's
POMCP, on pomdp_py's own Tiger and Rock Sample, at the same settings, alternating in one
process on one core.

Usage (from a clone, after `pip install ./python` and `pip install pomdp-py==1.3.5.1`):

    taskset -c 0 python bench/pomdp_py_speed.py [--rounds 5] [--out bench/results/pomdp_py_speed]

Settings, both programs: POMCP, UCB c as given, discount 0.95, search depth as given, uniform
random rollouts over the legal actions (pomdp_py's `policy_model.rollout`, the crate's
`--rollout legal`), the subtree under the real step kept between steps by both (pomdp_py's
`update`, the crate's default), one thread.
A round plans `steps` real steps of one episode with each program, pomdp_py first, then the
crate; the rate is simulations over planning seconds, each program's own clock
(`planner.last_planning_time`, and the record's `planning_seconds`). The crate's rate through
Python is also given over the whole call's wall time (planning, belief updates, the episode
loop and the record's JSON), so nothing the binding costs is hidden.

pomdp_py's Rock Sample layout is drawn by its own `create_instance` from Python's `random`
(seeded here); the crate runs the standard RS(7,8) layout. The rate compared is planning speed
at equal size, not returns on one layout.
"""

import argparse
import json
import platform
import random
import statistics
import sys
import time

import pomdp_py
import rademacher as rad
from pomdp_py.problems.rocksample import rocksample_problem as rsp
from pomdp_py.problems.tiger import tiger_problem as tp


def pomdp_py_tiger(sims, depth, c, steps, particles):
    init = random.choice(["tiger-left", "tiger-right"])
    tiger = tp.make_tiger(init_state=init)
    belief = tiger.agent.belief
    tiger.agent.set_belief(
        pomdp_py.Particles.from_histogram(belief, num_particles=particles), prior=True
    )
    planner = pomdp_py.POMCP(max_depth=depth, discount_factor=0.95, num_sims=sims,
                             exploration_const=c, rollout_policy=tiger.agent.policy_model)
    done, seconds = 0, 0.0
    for _ in range(steps):
        action = planner.plan(tiger.agent)
        done += planner.last_num_sims
        seconds += planner.last_planning_time
        obs = tiger.agent.observation_model.sample(tiger.env.state, action)
        tiger.agent.update_history(action, obs)
        planner.update(tiger.agent, action, obs)
    return done, seconds


def pomdp_py_rocksample(sims, depth, c, steps, n, k):
    problem = rsp.create_instance(n, k)
    planner = pomdp_py.POMCP(max_depth=depth, discount_factor=0.95, num_sims=sims,
                             exploration_const=c, rollout_policy=problem.agent.policy_model,
                             num_visits_init=1)
    done, seconds = 0, 0.0
    for _ in range(steps):
        action = planner.plan(problem.agent)
        done += planner.last_num_sims
        seconds += planner.last_planning_time
        problem.env.state_transition(action, execute=True)
        obs = problem.env.provide_observation(problem.agent.observation_model, action)
        problem.agent.update_history(action, obs)
        planner.update(problem.agent, action, obs)
        if problem.in_exit_area(problem.env.state.position):
            break
    return done, seconds


def crate(domain, sims, depth, c, steps, seed, **extra):
    t0 = time.perf_counter()
    rec = rad.plan(domain=domain, planner="pomcp", trials=1, sims=sims, steps=steps,
                   max_depth=depth, ucb=c, rollout="legal", seed=seed, quiet=True, **extra)
    wall = time.perf_counter() - t0
    t = rec["trials"][0]
    return int(t["sims"]), float(t["planning_seconds"]), wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=None, help="write OUT.json and OUT.txt")
    a = ap.parse_args()
    random.seed(a.seed)
    setups = [
        # name, pomdp_py runner, crate domain args, sims, depth, c, steps
        ("Tiger", lambda s, d, c, n: pomdp_py_tiger(s, d, c, n, 1000), dict(domain="tiger"),
         4096, 20, 110.0, 10),
        ("RockSample(7,8)", lambda s, d, c, n: pomdp_py_rocksample(s, d, c, n, 7, 8),
         dict(domain="rocksample", size="7,8"), 2000, 30, 20.0, 10),
    ]
    rows = []
    for name, ref, dom, sims, depth, c, steps in setups:
        ref_rates, mine_rates, mine_wall = [], [], []
        for r in range(a.rounds):
            s, secs = ref(sims, depth, c, steps)
            ref_rates.append(s / secs)
            s2, secs2, wall = crate(sims=sims, depth=depth, c=c, steps=steps, seed=a.seed + r, **dom)
            mine_rates.append(s2 / secs2)
            mine_wall.append(s2 / wall)
            print(f"{name} round {r + 1}: pomdp_py {ref_rates[-1]:,.0f} sims/s, "
                  f"rademacher {mine_rates[-1]:,.0f} sims/s ({mine_wall[-1]:,.0f} over the call)",
                  file=sys.stderr, flush=True)
        row = dict(
            domain=name, sims=sims, depth=depth, ucb=c, steps=steps, rounds=a.rounds,
            pomdp_py_sims_per_s=statistics.median(ref_rates),
            rademacher_sims_per_s=statistics.median(mine_rates),
            rademacher_call_sims_per_s=statistics.median(mine_wall),
            pomdp_py_all=ref_rates, rademacher_all=mine_rates, rademacher_call_all=mine_wall,
        )
        row["ratio"] = row["rademacher_sims_per_s"] / row["pomdp_py_sims_per_s"]
        row["ratio_call"] = row["rademacher_call_sims_per_s"] / row["pomdp_py_sims_per_s"]
        rows.append(row)
    head = ("| domain | sims/step | depth | pomdp_py sims/s | rademacher sims/s | ratio "
            "| rademacher, whole call | ratio, whole call |\n|---|---|---|---|---|---|---|---|")
    lines = [head] + [
        f"| {r['domain']} | {r['sims']} | {r['depth']} | {r['pomdp_py_sims_per_s']:,.0f} | "
        f"{r['rademacher_sims_per_s']:,.0f} | {r['ratio']:.0f}x | "
        f"{r['rademacher_call_sims_per_s']:,.0f} | {r['ratio_call']:.0f}x |"
        for r in rows
    ]
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    machine = f"{cpu} ({platform.machine()}), Python {platform.python_version()}"
    text = "\n".join(lines) + f"\n\nMedians over {a.rounds} alternating rounds; {machine}; rademacher {rad.__version__}, pomdp_py 1.3.5.1.\n"
    print(text)
    if a.out:
        with open(a.out + ".json", "w") as f:
            json.dump(dict(rows=rows, machine=machine, seed=a.seed, crate_version=rad.__version__,
                           pomdp_py="1.3.5.1"), f, indent=1)
        with open(a.out + ".txt", "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
