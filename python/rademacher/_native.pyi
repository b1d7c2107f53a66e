"""The compiled half of the package (PyO3). Use the functions of `rademacher` instead."""

from typing import List, Tuple

def run_cli(args: List[str]) -> str:
    """Run the command line `args` (no program name) and return what it prints with
    `--json -`. Raises TypeError for an unknown flag, ValueError for a refused value (the
    CLI's message), KeyboardInterrupt on Ctrl-C."""

def check_model(json: str) -> Tuple[int, int]:
    """Check a tabular model in the `--model` JSON layout; return (objects, actions) or raise
    ValueError with the CLI's message."""

def crate_version() -> str:
    """The crate version every record carries."""
