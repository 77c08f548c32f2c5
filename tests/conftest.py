"""The test pyramid (README, "Tests"): unit/ (kernel, neighbour, MLS, ghost, config and
file properties), conservation/ (momentum and energy budgets), validation/ (analytic
solutions and the dam-break experiment, all marked slow), smoke/ (every built-in case,
the command line, checkpoints, kills and sweeps end to end).

``pytest -m "not slow"`` runs the fast layers only; ``make test`` runs everything.
"""

from pathlib import Path

import pytest

_VALIDATION = Path(__file__).parent / "validation"


def pytest_collection_modifyitems(items):
    for item in items:
        if _VALIDATION in Path(item.path).parents:
            item.add_marker(pytest.mark.slow)
