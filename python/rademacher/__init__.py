"""Belief factorisation and the sample complexity of online POMDP planning, from Python.

Every function here runs the ``rademacher`` command line's own code in this process and
returns the record the CLI writes with ``--json -``: a dict, with its numeric lists as numpy
arrays (``to_json`` turns one back into the CLI's JSON). Keyword arguments are the CLI's flags
with ``_`` for ``-``: ``estimate(horizons=[0, 1, 2], samples=20, sup="exact")`` is
``rademacher estimate --horizons 0,1,2 --samples 20 --sup exact --json -``. ``True`` gives a
bare flag, and ``None`` or ``False`` leaves a flag out. A flag the command does not have raises
``TypeError``; a value it refuses raises ``ValueError`` with the CLI's own message.

A model of your own is a ``TabularModel`` (numpy arrays, checked on construction), a path to a
``.pomdp`` file, or a path to a ``--model`` JSON file, passed as ``model=``.

Long calls release the interpreter, and Ctrl-C interrupts them within a second. A progress bar
is drawn on standard error where the CLI draws one; ``quiet=True`` hides it.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

__all__ = [
    "TabularModel",
    "bound",
    "count_trees",
    "estimate",
    "figure",
    "instance",
    "plan",
    "run",
    "to_json",
    "validate",
    "__version__",
]

__version__: str = _native.crate_version()

ModelLike = Union["TabularModel", str, os.PathLike]

_INT64 = (-(2**63), 2**63 - 1)


class TabularModel:
    """An object-factored model of your own from arrays (the crate's ``domains::tabular``).

    With ``n`` objects, ``A`` actions, object ``j``'s ``d_j`` values and ``z_j`` readings:

    - ``prior[j]``: shape ``(d_j,)``, object ``j``'s prior (the objects are independent);
    - ``transition[j]``: shape ``(A, d_j, d_j)``, ``T_j(v' | v, a)``;
    - ``observation[j]``: shape ``(A, d_j, z_j)``, ``O_j(z | v', a)`` given the value after ``a``;
    - ``reward[j]``: shape ``(A, d_j)``, what object ``j`` earns for ``a`` at its value before ``a``;
    - ``shared_reward``: shape ``(A,)``, the reward that the factors of ``M_C`` split evenly;
    - ``discount`` in ``[0, 1)``; ``actions``: optional names.

    The known part is absent (a fixed known part is the same model). Every object gives its own
    reading after every action; an object an action does not inform gets a row with all its
    mass on one reading. The arrays are checked here: shapes, probabilities in ``[0, 1]`` whose
    rows sum to 1 within 1e-6, finite rewards. A bad array raises ``ValueError`` naming it, the
    index and the sum, as the CLI's ``--model`` does.
    """

    def __init__(
        self,
        prior: Sequence[Any],
        transition: Sequence[Any],
        observation: Sequence[Any],
        reward: Sequence[Any],
        shared_reward: Any,
        discount: float = 0.95,
        actions: Optional[Sequence[str]] = None,
    ) -> None:
        def per_object(name: str, arrays: Sequence[Any], ndim: int) -> list:
            if isinstance(arrays, np.ndarray) and arrays.ndim == ndim + 1:
                arrays = list(arrays)
            if not isinstance(arrays, (list, tuple)):
                raise TypeError(f"{name} must be a list of arrays, one per object")
            out = []
            for j, a in enumerate(arrays):
                arr = np.asarray(a, dtype=float)
                if arr.ndim != ndim:
                    raise ValueError(
                        f"{name}[{j}] has {arr.ndim} dimensions; {ndim} expected"
                    )
                _finite(f"{name}[{j}]", arr)
                out.append(arr.tolist())
            return out

        shared = np.asarray(shared_reward, dtype=float)
        if shared.ndim != 1:
            raise ValueError(f"shared_reward has {shared.ndim} dimensions; 1 expected")
        _finite("shared_reward", shared)
        self._spec = {
            "discount": float(discount),
            "shared_reward": shared.tolist(),
            "prior": per_object("prior", prior, 1),
            "transition": per_object("transition", transition, 3),
            "observation": per_object("observation", observation, 3),
            "reward": per_object("reward", reward, 2),
        }
        if actions is not None:
            self._spec["actions"] = [str(a) for a in actions]
        self._json = json.dumps(self._spec)
        self.objects, self.actions = _native.check_model(self._json)

    @classmethod
    def from_json(cls, path: Union[str, os.PathLike]) -> "TabularModel":
        """The model in a ``--model`` JSON file (such as ``models/light_bulbs.json``)."""
        with open(path) as f:
            d = json.load(f)
        return cls(
            d["prior"],
            d["transition"],
            d["observation"],
            d["reward"],
            d["shared_reward"],
            d["discount"],
            d.get("actions"),
        )

    def to_dict(self) -> dict:
        """The arrays in the ``--model`` JSON layout (nested lists)."""
        return json.loads(self._json)

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Write the model as a ``--model`` JSON file, for the command line."""
        with open(path, "w") as f:
            json.dump(self._spec, f, indent=1)

    def __repr__(self) -> str:
        return f"TabularModel(objects={self.objects}, actions={self.actions}, discount={self._spec['discount']})"


def _finite(name: str, arr: np.ndarray) -> None:
    """JSON has no NaN or infinity, so they are refused here, in the crate's words."""
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        idx = tuple(int(i) for i in bad[0])
        v = float(arr[idx])
        shown = "NaN" if v != v else ("inf" if v > 0 else "-inf")
        where = f"[{', '.join(map(str, idx))}]" if idx else ""
        raise ValueError(f"{name}{where} = {shown} is out of range: allowed a finite number")


def _flag_value(key: str, v: Any) -> Optional[str]:
    if isinstance(v, bool):
        raise AssertionError("handled by the caller")
    if isinstance(v, (list, tuple, np.ndarray)):
        return ",".join(_flag_value(key, x) for x in v)  # type: ignore[misc]
    if isinstance(v, (os.PathLike,)):
        return os.fspath(v)
    if isinstance(v, (int, float, str, np.integer, np.floating)):
        return str(v)
    raise TypeError(f"{key}={v!r}: a flag takes a number, a string, a bool or a list of them")


def _argv(command: str, model: Optional[ModelLike], kwargs: Mapping[str, Any]) -> list:
    argv = [command]
    if model is not None:
        if isinstance(model, TabularModel):
            argv += ["--model-json", model._json]
        elif isinstance(model, (str, os.PathLike)):
            path = os.fspath(model)
            argv += ["--pomdp" if path.endswith(".pomdp") else "--model", path]
        else:
            raise TypeError(
                "model must be a TabularModel, or the path of a .pomdp or --model JSON file"
            )
    for key, v in kwargs.items():
        flag = "--" + key.replace("_", "-")
        if v is None or v is False:
            continue
        if v is True:
            argv.append(flag)
        elif key == "partition" and isinstance(v, (list, tuple)):
            for p in v:
                argv += [flag, str(p)]
        else:
            argv += [flag, _flag_value(key, v)]
    return argv


def _arrays(x: Any) -> Any:
    """Lists of numbers of one kind become numpy arrays (float64, or int64 where they fit)."""
    if isinstance(x, dict):
        return {k: _arrays(v) for k, v in x.items()}
    if isinstance(x, list):
        if len(x) >= 2:
            if all(type(v) is float for v in x):
                return np.asarray(x, dtype=np.float64)
            if all(type(v) is int for v in x) and all(_INT64[0] <= v <= _INT64[1] for v in x):
                return np.asarray(x, dtype=np.int64)
        return [_arrays(v) for v in x]
    return x


def to_json(record: Any) -> Any:
    """A record with its numpy arrays turned back into lists: ``json.dumps(to_json(r))`` is
    the CLI's JSON (after a JSON round trip of both)."""
    if isinstance(record, dict):
        return {k: to_json(v) for k, v in record.items()}
    if isinstance(record, (list, tuple)):
        return [to_json(v) for v in record]
    if isinstance(record, np.ndarray):
        return record.tolist()
    if isinstance(record, np.generic):
        return record.item()
    return record


_FLAG = re.compile(r"--([a-z][a-z0-9-]*)(?: <[^>]*>)?")
_MODEL_FLAGS = {"pomdp", "model", "model-json"}


def _keyword(m: "re.Match[str]") -> str:
    name = m.group(1)
    return "model" if name in _MODEL_FLAGS else name.replace("-", "_")


def _call(argv: list) -> str:
    """The CLI run on ``argv``; a refusal's message names the keyword arguments (``sims``),
    not the flags they became (``--sims``)."""
    try:
        return _native.run_cli(argv)
    except (TypeError, ValueError) as e:
        msg = _FLAG.sub(_keyword, str(e)).replace("unexpected argument", "unexpected keyword")
        raise type(e)(msg) from None


def run(command: str, model: Optional[ModelLike] = None, **kwargs: Any) -> dict:
    """Run any subcommand that writes a record with ``--json -`` and return that record."""
    argv = _argv(command, model, kwargs) + ["--json", "-"]
    return _arrays(json.loads(_call(argv)))


def estimate(model: Optional[ModelLike] = None, **kwargs: Any) -> dict:
    """``rademacher estimate``: the empirical Rademacher complexity of each factor's
    policy-tree class (sampled or exact supremum), on the toy, Rock Sample or ``model``."""
    return run("estimate", model, **kwargs)


def bound(model: Optional[ModelLike] = None, **kwargs: Any) -> dict:
    """``rademacher bound``: Theorem 1's forms (Eq. 7 and the per-factor form, neither valid
    for M_C's class; with ``joint=True`` the valid joint-class forms) and their inversion."""
    return run("bound", model, **kwargs)


def validate(model: Optional[ModelLike] = None, **kwargs: Any) -> dict:
    """``rademacher validate``: each bound against the exact uniform deviation over trials."""
    return run("validate", model, **kwargs)


def plan(model: Optional[ModelLike] = None, **kwargs: Any) -> dict:
    """``rademacher plan``: episodes of POMCP, OO-POMCP, DESPOT, OO-DESPOT or FV-POMCP
    (``planner=``) on a built-in domain (``domain=``) or ``model``."""
    return run("plan", model, **kwargs)


def count_trees(model: Optional[ModelLike] = None, **kwargs: Any) -> dict:
    """``rademacher trees``: the number of policy trees of each factor of M_C, per root action
    and horizon, exactly (``exact``, ``None`` above 2^128) and as ``log10``."""
    return run("trees", model, **kwargs)


def instance(**kwargs: Any) -> dict:
    """``rademacher instance``: one Appendix B toy instance (its tables), from ``seed`` and
    ``index``. ``pomdp_out=PATH`` writes it in the ``.pomdp`` format instead and returns ``{}``."""
    if kwargs.get("pomdp_out") is not None:
        _call(_argv("instance", None, kwargs))
        return {}
    return _arrays(json.loads(_call(_argv("instance", None, kwargs) + ["--out", "-"])))


def figure(
    name: str,
    quick: bool = True,
    analysis: Union[str, os.PathLike] = "analysis",
    figures: Union[str, os.PathLike] = "figures",
    **kwargs: Any,
) -> dict:
    """``rademacher figure NAME``: run a figure's definition (``analysis/NAME.json``, from a
    clone of the repository) and draw it. Returns ``{"results": {file: record}, "figures":
    [paths]}``: the result records this call wrote or found up to date, and the drawings.
    ``quick=True`` (the default here) runs the definition's reduced scale into ``quick/``
    subfolders, so a preview never overwrites the full-scale results."""
    argv = _argv("figure", None, dict(quick=quick, analysis=analysis, figures=figures, **kwargs))
    argv.insert(1, name)
    start = time.time()
    _call(argv)
    sub = "quick" if quick else ""
    res_dir = Path(analysis) / "results" / sub
    fig_dir = Path(figures) / sub
    results = {}
    for p in sorted(res_dir.glob(f"{name}*.json")):
        stem = p.name[: -len(".json")]
        if stem == name or stem.startswith(name + "-"):
            with open(p) as f:
                results[p.name] = _arrays(json.load(f))
    drawn = [str(p) for p in sorted(fig_dir.glob(f"{name}.*")) if p.stat().st_mtime >= start - 1]
    return {"results": results, "figures": drawn}
