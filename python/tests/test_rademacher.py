"""The Python package against the command line: the same records for the same arguments, a
tabular model equal to the shipped light_bulbs tables, and the CLI's messages as exceptions.

The CLI binary is ``$RADEMACHER_BIN``, else ``target/release/rademacher`` of this checkout
(``cargo test --release`` builds it), else ``rademacher`` on the PATH.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rademacher as rad

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"

# A plan record's wall-clock fields: they differ between any two runs.
VOLATILE = {
    "seconds_per_step_mean",
    "sims_per_second_mean",
    "update_seconds_per_step_mean",
    "planning_seconds",
    "seconds_per_step",
    "sims_per_second",
    "update_seconds",
}


def cli() -> str:
    env = os.environ.get("RADEMACHER_BIN")
    if env:
        return env
    built = ROOT / "target" / "release" / "rademacher"
    if built.exists():
        return str(built)
    found = shutil.which("rademacher")
    if found is None:
        pytest.skip("no rademacher binary: run `cargo build --release` or set RADEMACHER_BIN")
    return found


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([cli(), *args], capture_output=True, text=True, cwd=ROOT)


def cli_record(*args: str) -> dict:
    r = run_cli(*args, "--json", "-")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def plain(record: dict) -> str:
    """JSON text of a record after a round trip, its wall-clock fields dropped."""

    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in VOLATILE}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return json.dumps(strip(json.loads(json.dumps(rad.to_json(record)))), sort_keys=True)


def cli_error(*args: str) -> str:
    r = run_cli(*args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0].removeprefix("error: ")


@pytest.mark.parametrize(
    "command, kwargs, argv",
    [
        (
            "estimate",
            dict(horizons=[0, 1, 2], samples=10, sigma_draws=40, trees=30, instances=2, seed=3),
            ["--horizons", "0,1,2", "--samples", "10", "--sigma-draws", "40", "--trees", "30",
             "--instances", "2", "--seed", "3"],
        ),
        (
            "estimate",
            dict(domain="rocksample", size=[4, 3], horizons=[1], sup="exact", factors=[1, 3]),
            ["--domain", "rocksample", "--size", "4,3", "--horizons", "1", "--sup", "exact",
             "--factors", "1,3"],
        ),
        (
            "bound",
            dict(joint=True, n=[100, 1000], horizon=2, sigma_draws=30),
            ["--joint", "--n", "100,1000", "--horizon", "2", "--sigma-draws", "30"],
        ),
        (
            "validate",
            dict(n=[100], trials=3, horizon=1, sigma_draws=20, objects=2, locations=4),
            ["--n", "100", "--trials", "3", "--horizon", "1", "--sigma-draws", "20",
             "--objects", "2", "--locations", "4"],
        ),
        (
            "plan",
            dict(domain="tiger", planner="pomcp", trials=4, sims=300, seed=2),
            ["--domain", "tiger", "--planner", "pomcp", "--trials", "4", "--sims", "300",
             "--seed", "2"],
        ),
        (
            "plan",
            dict(domain="rocksample", size="5,3", planner="oo-pomcp", trials=2, sims=100, steps=20),
            ["--domain", "rocksample", "--size", "5,3", "--planner", "oo-pomcp", "--trials", "2",
             "--sims", "100", "--steps", "20"],
        ),
        (
            "trees",
            dict(partition=["0,1/2,3", "0/1/2/3"], horizons=[1, 2, 3]),
            ["--partition", "0,1/2,3", "--partition", "0/1/2/3", "--horizons", "1,2,3"],
        ),
    ],
)
def test_records_equal_the_clis(command, kwargs, argv):
    fn = {"trees": rad.count_trees}.get(command) or getattr(rad, command)
    quiet = command not in ("trees", "bound")  # those two draw no progress bar
    mine = fn(quiet=quiet, **kwargs)
    theirs = cli_record(command, *argv, *(["--quiet"] if quiet else []))
    assert plain(mine) == plain(theirs)


def test_large_lists_are_numpy_arrays():
    rec = rad.plan(domain="tiger", planner="pomcp", trials=3, sims=50, quiet=True)
    assert isinstance(rec["summary"], dict)
    rec = rad.estimate(horizons=[0, 1, 2], samples=8, sigma_draws=20, trees=20, instances=2, quiet=True)
    arrays = [v for v in rec["params"].values() if isinstance(v, np.ndarray)]
    assert any(a.dtype == np.int64 for a in arrays)


def test_instance_equals_the_clis():
    mine = rad.instance(seed=4, index=2, objects=3)
    theirs = json.loads(run_cli("instance", "--seed", "4", "--index", "2", "--objects", "3").stdout)
    assert plain(mine) == plain(theirs)


def light_bulbs(n: int = 4) -> rad.TabularModel:
    """The light_bulbs example's tables as numpy arrays (examples/light_bulbs.rs), built by
    the quickstart's own `bulbs`, so the test also holds the quickstart to the shipped file."""
    spec = importlib.util.spec_from_file_location("quickstart", ROOT / "python" / "examples" / "quickstart.py")
    quickstart = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(quickstart)
    return quickstart.bulbs(n)


def test_the_tabular_model_is_the_shipped_light_bulbs_model():
    """The Rust test `tests/tabular.rs` shows models/light_bulbs.json behaves as the example's
    own domain (bit-equal estimates, bounds, validation and planner returns); here the numpy
    arrays give that file's model, and every part of the crate runs on it."""
    tab = light_bulbs()
    with open(MODELS / "light_bulbs.json") as f:
        assert tab.to_dict() == json.load(f)
    path = str(MODELS / "light_bulbs.json")
    for fn, kw in [
        (rad.estimate, dict(horizons=[1, 2], samples=8, sigma_draws=20, sup="exact", factors=[1, 2, 4])),
        (rad.bound, dict(joint=True, n=[200], horizon=1, sigma_draws=20)),
        (rad.validate, dict(n=[100], trials=2, horizon=1, sigma_draws=20, factors=[1, 4])),
        (rad.plan, dict(planner="pomcp", trials=2, sims=100, steps=10)),
        (rad.plan, dict(planner="oo-pomcp", trials=2, sims=100, steps=10)),
    ]:
        quiet = fn is not rad.bound
        a = json.loads(plain(fn(tab, quiet=quiet, **kw)))
        b = json.loads(plain(fn(path, quiet=quiet, **kw)))
        # The analysis records name their source: the inline arrays, or the file.
        for r in (a, b):
            r.get("params", {}).pop("instance_file", None)
        assert a == b, fn.__name__


@pytest.mark.parametrize(
    "edit, fragment",
    [
        (lambda m: m["transition"][2][5].__setitem__(0, [0.5, 0.4]), "transition[2][5, 0, :]"),
        (lambda m: m["observation"][0][0].__setitem__(1, [0.7, 0.7]), "observation[0][0, 1, :]"),
        (lambda m: m["reward"][1][3].__setitem__(0, float("nan")), "reward[1][3, 0]"),
        (lambda m: m["prior"].__setitem__(3, [0.5, 0.6]), "prior[3][:]"),
        (lambda m: m["reward"][1].pop(), "reward[1]"),
    ],
)
def test_a_bad_table_raises_the_clis_message(tmp_path, edit, fragment):
    with open(MODELS / "light_bulbs.json") as f:
        spec = json.load(f)
    edit(spec)
    with pytest.raises(ValueError) as e:
        rad.TabularModel(
            spec["prior"], spec["transition"], spec["observation"], spec["reward"],
            spec["shared_reward"], spec["discount"], spec["actions"],
        )
    assert fragment in str(e.value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(spec))
    if fragment != "reward[1][3, 0]":  # JSON has no NaN: the CLI cannot be given one
        assert str(e.value) == keywords(cli_error("estimate", "--model", str(bad), "--horizons", "1"))


@pytest.mark.parametrize(
    "command, kwargs, argv",
    [
        ("estimate", dict(samples=0), ["--samples", "0"]),
        ("estimate", dict(horizons=[1], sup="everything"), ["--horizons", "1", "--sup", "everything"]),
        ("plan", dict(domain="tiger", planner="pomcp", trials=1, ucb=-1.0), ["--domain", "tiger", "--planner", "pomcp", "--trials", "1", "--ucb", "-1.0"]),
        ("validate", dict(delta=1.5), ["--delta", "1.5"]),
        ("bound", dict(n=[0]), ["--n", "0"]),
    ],
)
def test_bad_input_raises_value_error_with_the_clis_message(command, kwargs, argv):
    with pytest.raises(ValueError) as e:
        getattr(rad, command)(**kwargs)
    assert str(e.value) == keywords(cli_error(command, *argv))


def keywords(message):
    """The CLI's message as the package words it: flags named by their keywords."""
    return rad._FLAG.sub(rad._keyword, message).replace("unexpected argument", "unexpected keyword")


def test_an_unknown_flag_is_a_type_error():
    with pytest.raises(TypeError) as e:
        rad.estimate(no_such_flag=3)
    assert "'no_such_flag'" in str(e.value) and "--" not in str(e.value)
    with pytest.raises(TypeError) as e:
        rad.plan(domain="tiger", planner="pomcp", simz=10)
    assert "'simz'" in str(e.value) and "--simz" not in str(e.value)
    with pytest.raises(TypeError):
        rad.estimate(model=42)


def test_zero_and_negative_counts_name_one_range():
    for sims in (0, -5):
        with pytest.raises(ValueError) as e:
            rad.plan(domain="tiger", planner="pomcp", sims=sims, trials=1)
        assert "'sims'" in str(e.value) and "allowed a whole number >= 1" in str(e.value), e.value


def test_ctrl_c_interrupts_a_long_call():
    """SIGINT during a long plan raises KeyboardInterrupt in the caller (the crate's run stops
    at its next check). The timeout only keeps a broken build from hanging the suite.

    The child installs Python's own SIGINT handler: a shell starts a background job with
    SIGINT ignored, Python then installs none, and the signal would be lost (this once hung a
    `.ci/run` started with `&`)."""
    code = (
        "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "import rademacher, sys\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    rademacher.plan(domain='rocksample', size='11,11', planner='pomcp', trials=500, sims=100000, quiet=True)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True); sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=60)
    finally:
        # A child that outlives a failure would hold a core for the rest of the suite and after.
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 3 and "interrupted" in out


def test_figure_quick_runs_from_python(tmp_path):
    shutil.copytree(ROOT / "analysis", tmp_path / "analysis", ignore=shutil.ignore_patterns("results"))
    got = rad.figure("bound", quick=True, analysis=tmp_path / "analysis", figures=tmp_path / "figures", quiet=True)
    assert "bound.json" in got["results"]
    assert any(p.endswith(".png") for p in got["figures"])
