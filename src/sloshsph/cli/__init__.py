"""The ``sloshsph`` command: run a case, list the built-in cases, show a resolved configuration,
report, sweep, rao, converge and ensemble.

Bad input never ends in a traceback: configuration errors print one line naming the key
and exit with status 2 (argparse's status for usage errors), and so do an output location
that cannot hold a run folder and a ``--resume`` of a folder that cannot be resumed; a run
that goes unstable or cannot write its files (a full disk) exits with 1, an interrupted
one with 130. The solver is imported only inside ``run``, so ``--help``, ``cases`` and
``show`` answer at once, without compiling anything; so does ``--dry-run`` (``run``,
``sweep``, ``rao``, ``converge``, ``ensemble``), which prints the cost model's estimate (sloshsph.cost)
and runs nothing, unless ``--calibrate`` asks it to measure this machine first.

In modules: ``parser`` (the subcommands and their options, :func:`build_parser`),
``runs`` (run, resume, cases, show, report), ``sweeping`` (sweep, rao, converge,
ensemble) and ``common`` (what they share); :func:`main`, the console script
``sloshsph``, is here, and ``python -m sloshsph.cli`` runs it too.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from sloshsph.errors import ConfigError

from .common import PROG, _error
from .parser import build_parser
from .runs import LONG_RUN_S, cmd_cases, cmd_report, cmd_run, cmd_show
from .sweeping import cmd_converge, cmd_ensemble, cmd_rao, cmd_sweep

__all__ = ["LONG_RUN_S", "PROG", "build_parser", "cmd_cases", "cmd_converge", "cmd_ensemble",
           "cmd_rao", "cmd_report", "cmd_run", "cmd_show", "cmd_sweep", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status instead of exiting."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # usage errors (2), --help and --version (0)
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    try:
        return args.func(args)
    except ConfigError as e:
        _error(str(e))
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
