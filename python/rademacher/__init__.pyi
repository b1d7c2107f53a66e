"""Type stubs of the `rademacher` package (see `__init__.py` for the full docs)."""

import os
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.ArrayLike, Sequence[Any]]

class TabularModel:
    """An object-factored model of your own from arrays, checked on construction."""

    objects: int
    actions: int
    def __init__(
        self,
        prior: Sequence[ArrayLike],
        transition: Sequence[ArrayLike],
        observation: Sequence[ArrayLike],
        reward: Sequence[ArrayLike],
        shared_reward: ArrayLike,
        discount: float = ...,
        actions: Optional[Sequence[str]] = ...,
    ) -> None: ...
    @classmethod
    def from_json(cls, path: Union[str, os.PathLike[str]]) -> "TabularModel":
        """The model in a `--model` JSON file."""
    def to_dict(self) -> dict:
        """The arrays in the `--model` JSON layout."""
    def save(self, path: Union[str, os.PathLike[str]]) -> None:
        """Write the model as a `--model` JSON file."""

ModelLike = Union[TabularModel, str, os.PathLike[str]]

def to_json(record: Any) -> Any:
    """A record with its numpy arrays turned back into lists (the CLI's JSON)."""

def run(command: str, model: Optional[ModelLike] = ..., **kwargs: Any) -> dict:
    """Any subcommand that writes a record with `--json -`; its record."""

def estimate(model: Optional[ModelLike] = ..., **kwargs: Any) -> dict:
    """`rademacher estimate`: the empirical Rademacher complexity per factor."""

def bound(model: Optional[ModelLike] = ..., **kwargs: Any) -> dict:
    """`rademacher bound`: Theorem 1's forms and their inversion."""

def validate(model: Optional[ModelLike] = ..., **kwargs: Any) -> dict:
    """`rademacher validate`: the bounds against the exact uniform deviation."""

def plan(model: Optional[ModelLike] = ..., **kwargs: Any) -> dict:
    """`rademacher plan`: planner episodes on a built-in domain or `model`."""

def count_trees(model: Optional[ModelLike] = ..., **kwargs: Any) -> dict:
    """`rademacher trees`: policy-tree counts per factor, root action and horizon."""

def instance(**kwargs: Any) -> dict:
    """`rademacher instance`: one Appendix B toy instance."""

def figure(
    name: str,
    quick: bool = ...,
    analysis: Union[str, os.PathLike[str]] = ...,
    figures: Union[str, os.PathLike[str]] = ...,
    **kwargs: Any,
) -> dict:
    """`rademacher figure NAME`: run and draw a figure; its result records and drawings."""
