"""The commands of one run: ``run`` (and ``--resume``, ``--dry-run``), ``cases``, ``show``
and ``report``.

The solver is imported only inside ``run``, so ``cases``, ``show`` and a dry run answer at
once; an output location that cannot hold a run folder, or a run folder that cannot be
resumed, exits with 2 before anything runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sloshsph.config import BUILTIN_CASES, config_to_toml, load_config, parse_set_options
from sloshsph.errors import ExperimentError, OutputError, RunFolderError, SimulationError

from .common import PROG, _calibrate_alone, _constants, _error, _load

#: s: a run estimated longer than this prints its estimate when it starts
LONG_RUN_S = 600.0


def _is_nonempty(path: Path) -> bool:
    return path.is_file() or (path.is_dir() and any(path.iterdir()))


def _refuse_existing(out: Path) -> int:
    if out.is_file():
        _error(f"output path {out} is a file, not a folder; choose another --out")
    else:
        _error(f"output folder {out} exists and is not empty; pass --overwrite to replace it, "
               "or --out DIR to write elsewhere")
    return 2


def _guarded_run(start, folder: Path, refuse_existing: bool = False) -> int:
    """Call ``start()`` (a run or a resume writing into ``folder``) and turn its errors
    into a message and an exit status: 2 where nothing ran (an existing folder, a folder
    that cannot be a run folder), 1 for a failed run or a failed write, 130 for an
    interrupt; 0 and the results' folder otherwise."""
    try:
        handle = start()
    except FileExistsError:  # sloshsph.errors.RunFolderExists
        if not refuse_existing:
            raise
        return _refuse_existing(folder)
    except SimulationError as e:
        _error(f"run failed: {e} (run folder: {folder})")
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; partial results in {folder}; continue with "
              f"`{PROG} run --resume {folder}`", file=sys.stderr)
        return 130
    except OSError as e:  # RunFolderError (2): nothing ran; OutputError (1): a write failed
        _error(str(e) if isinstance(e, (RunFolderError, OutputError)) else f"run failed: {e}")
        return getattr(e, "exit_status", 1)
    print(f"{PROG}: results in {getattr(handle, 'path', None) or folder}")
    return 0


def _announce_long_run(cfg, quiet: bool) -> None:
    """A run estimated over LONG_RUN_S says so on stderr when it starts (not with --quiet)."""
    if quiet:
        return
    from sloshsph.cost import estimate, format_duration

    est = estimate(cfg)
    if est.wall_time > LONG_RUN_S:
        print(f"{PROG}: estimated wall time {format_duration(est.wall_time)} "
              f"({est.particles or est.cells} {'particles' if est.particles else 'cells'}, "
              f"{est.steps} steps; `{PROG} run --dry-run` for the estimate)", file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    if args.resume is not None:
        return _resume(args)
    if args.calibrate and not args.dry_run:
        return _calibrate_alone()
    cfg = _load(args)
    if args.dry_run:
        return _dry_run_one(cfg, args)
    out = Path(args.out) if args.out else Path("runs") / cfg.name
    # Refuse before importing (and compiling) the solver; it checks again itself.
    if not args.overwrite and _is_nonempty(out):
        return _refuse_existing(out)
    _announce_long_run(cfg, args.quiet)
    from sloshsph.api import run

    return _guarded_run(lambda: run(cfg, out, overwrite=args.overwrite, quiet=args.quiet), out,
                        refuse_existing=True)


def _resume(args: argparse.Namespace) -> int:
    """``run --resume RUN``: continue RUN from its checkpoint (ResumeError: exit 2)."""
    given = [name for name, value in (("CASE", args.case), ("--out", args.out),
                                      ("--overwrite", args.overwrite),
                                      ("--dry-run", args.dry_run)) if value]
    if given:
        _error(f"--resume RUN continues the run in RUN with its own configuration; "
               f"{', '.join(given)} cannot be given with it")
        return 2
    overrides = parse_set_options(args.set)
    from sloshsph.api import resume

    folder = Path(args.resume)
    return _guarded_run(lambda: resume(folder, overrides=overrides, quiet=args.quiet), folder)


def _dry_run_one(cfg, args: argparse.Namespace) -> int:
    """``run CASE --dry-run``: the cost estimate; runs nothing, writes no folder."""
    from sloshsph.cost import estimate

    est = estimate(cfg, _constants(args, cfg.run.device))
    print(f"{PROG}: dry run of {cfg.name} (nothing run, nothing written)")
    for line in est.lines():
        print(f"  {line}")
    return 0


def cmd_cases(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from sloshsph.cost import estimate, format_duration, load_constants

    constants = load_constants()
    # the numbers in a table that fits 80 columns; the descriptions below it, whole
    table = Table(title="built-in cases (sloshsph run NAME)",
                  caption=f"est. wall: the default configuration's estimate ({constants.source})")
    for column in ("name", "H/L", "ω/ω1", "A/L", "particles", "steps", "est. wall"):
        table.add_column(column, justify="left" if column == "name" else "right", no_wrap=True)
    for name in BUILTIN_CASES:
        cfg = load_config(name)
        d = cfg.derived()
        length = cfg.tank.length
        swaying = cfg.motion.kind == "sway"
        est = estimate(cfg, constants)
        table.add_row(
            name,
            f"{d.fill_depth / length:.3f}",
            f"{d.frequency_ratio:.3f}" if d.omega > 0 else "-",
            f"{cfg.motion.amplitude / length:.3f}" if swaying else "-",
            str(est.particles) if est.particles else f"{est.cells} cells",
            f"{est.steps:,}",
            format_duration(est.wall_time),
        )
    console = Console(file=sys.stdout)
    console.print(table)
    for name in BUILTIN_CASES:
        console.print(f"[bold]{name}[/bold]: {load_config(name).description}", highlight=False)
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """A case: every key of the schema (a template, keys without a value commented). A run
    folder: what the run ran, its configuration migrated to the current format with
    format_version and the [derived] table it wrote (recomputed under --set)."""
    from sloshsph.config import read_saved_config, saved_config_to_toml

    case = args.case or "C47"
    if case not in BUILTIN_CASES and Path(case).is_dir():  # a built-in name wins, as in run
        cfg, derived = read_saved_config(case)
        if args.set:
            cfg = _load(args)
            derived = cfg.derived().as_dict()
        sys.stdout.write(saved_config_to_toml(cfg, derived))
        return 0
    cfg = _load(args)
    sys.stdout.write(config_to_toml(cfg, cfg.derived().as_dict()))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from sloshsph.report import write_report

    try:
        folder = write_report(args.run, args.experiment)
    except (FileNotFoundError, ExperimentError) as e:  # not a run folder, bad CSV: exit 2
        _error(str(e))
        return 2
    print(f"{PROG}: report in {folder / 'index.html'}")
    return 0
