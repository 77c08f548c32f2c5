"""What the commands share: the program's name, the one form of an error message, the
case a command names, and the cost constants of a dry run."""

from __future__ import annotations

import argparse
import sys

from sloshsph.config import load_config, parse_set_options

PROG = "sloshsph"


def _error(message: str) -> None:
    print(f"{PROG}: error: {message}", file=sys.stderr)


def _load(args: argparse.Namespace):
    return load_config(args.case or "C47", parse_set_options(args.set))


def _constants(args: argparse.Namespace, device: str = "cpu"):
    """The cost constants: measured now with --calibrate (and cached; the GPU's for
    ``device`` "cuda"), else cached or stated."""
    from sloshsph import cost

    if getattr(args, "calibrate", False):
        if device == "cuda":
            print(f"{PROG}: calibrating the GPU (C47 at {' and '.join(map(str, cost.DEVICE_SIZES))}"
                  " per depth for a few seconds each; the first time also compiles the "
                  "kernels)", file=sys.stderr)
            return cost.calibrate_device()
        print(f"{PROG}: calibrating (a short run of C47 at 6 per depth on one thread; the "
              f"first time on a machine also compiles the kernels)", file=sys.stderr)
        return cost.calibrate()
    return cost.load_constants()


def _calibrate_alone() -> int:
    _error("--calibrate measures the cost constant for a dry run; give it with --dry-run")
    return 2
