"""The commands that run sweeps: ``sweep``, ``rao`` (a curve, a grid of depths, error
bars), ``converge`` and ``ensemble``, with their dry runs and the estimate printed before
a sweep starts. Each validates its whole sweep first (ConfigError: exit 2, nothing run)."""

from __future__ import annotations

import argparse
import sys

from sloshsph.config import parse_set_options
from sloshsph.errors import SweepSchedulerError

from .common import PROG, _calibrate_alone, _constants, _error


def _dry_run_sweep(sweep, args: argparse.Namespace) -> int:
    """``sweep/rao/converge --dry-run``: each member's estimate and the sweep's, on the
    workers a local cluster would start (one per core, at most one per member)."""
    from sloshsph.cost import batched_wall_time, estimate, format_bytes, format_duration
    from sloshsph.sweeps.execution import _host_cores

    members = sweep.members
    cores = _host_cores()[1]
    workers = max(1, min(cores, len(members)))
    threads = max(1, cores // workers)  # run_sweep's numba threads per member
    devices = {m.config.run.device for m in members}
    constants = _constants(args, "cuda" if "cuda" in devices else "cpu")
    print(f"{PROG}: dry run of {len(members)} members into {sweep.out} on {workers} local "
          f"worker{'s' if workers != 1 else ''} of {threads} thread{'s' if threads != 1 else ''} "
          "(nothing run, nothing written)")
    walls, on_device = [], []
    for m in members:
        est = estimate(m.config, constants, threads=m.config.run.threads or threads)
        (on_device if est.device == "cuda" else walls).append(est)
        size = f"{est.particles} particles" if est.particles else f"{est.cells} cells"
        print(f"  {m.name}: {size}, {est.steps} steps, estimated wall time "
              f"{format_duration(est.wall_time)}"
              + (" alone on the GPU" if est.device == "cuda" else "")
              + f", peak memory {format_bytes(est.memory)}")
    if on_device:  # batched in one pool (docs/gpu.md), before the CPU members
        print(f"  the {len(on_device)} GPU member{'s' if len(on_device) != 1 else ''} batched: "
              f"estimated wall time {format_duration(batched_wall_time(on_device, constants))}"
              f" ({on_device[0].constant_source.split(':')[0]})")
    if walls:
        times = [e.wall_time for e in walls]
        # members taken in turn by the workers: at least the longest, at least the share
        total = max(max(times), sum(times) / workers)
        print(f"  total: estimated wall time {format_duration(total)} on {workers} "
              f"worker{'s' if workers != 1 else ''} ({format_duration(sum(times))} of member "
              f"time; {constants.source})")
    return 0


def _run_sweep(sweep, args: argparse.Namespace, only=None):
    """Run a validated sweep; returns (exit status, SweepResult or None)."""
    from sloshsph.sweeps import run_sweep

    try:
        result = run_sweep(sweep, scheduler=args.scheduler, quiet=args.quiet, only=only)
    except SweepSchedulerError as e:
        _error(str(e))
        return 1, None
    except KeyboardInterrupt:
        print(f"{PROG}: sweep interrupted; run the same command again to resume "
              f"(completed members are skipped, interrupted ones resume from their "
              f"checkpoints)", file=sys.stderr)
        return 130, None
    total, failed = len(result.rows), result.failed
    if only:
        print(f"{PROG}: ran {', '.join(result.ran) or 'nothing'} of {', '.join(only)} "
              f"({len(result.skipped)} already done); table in {result.summary_csv}")
    else:
        print(f"{PROG}: {total - len(failed)} of {total} members completed "
              f"({len(result.skipped)} already done, {len(result.resumed)} resumed); "
              f"table in {result.summary_csv}")
    if failed:
        _error(f"{len(failed)} member(s) failed: {', '.join(failed)} "
               f"(errors in {result.summary_csv})")
        return 1, result
    return 0, result


def _announce_sweep(sweep, args: argparse.Namespace) -> None:
    """The sweep's estimated wall time on stderr before it starts (not with --quiet)."""
    if args.quiet:
        return
    from sloshsph.cost import estimate, format_duration
    from sloshsph.sweeps.execution import _host_cores

    cores = _host_cores()[1]
    workers = max(1, min(cores, len(sweep.members)))
    threads = max(1, cores // workers)
    walls = [estimate(m.config, threads=m.config.run.threads or threads).wall_time
             for m in sweep.members]
    total = max(max(walls, default=0.0), sum(walls) / workers)
    print(f"{PROG}: {len(walls)} members, estimated wall time {format_duration(total)} on "
          f"{workers} local worker{'s' if workers != 1 else ''} (members already done are "
          f"skipped; `--dry-run` lists each)", file=sys.stderr)


def _sweep_or_dry_run(sweep, args: argparse.Namespace, only=None):
    """(exit status, SweepResult or None): the dry run's report, or the sweep run."""
    if args.calibrate and not args.dry_run:
        return _calibrate_alone(), None
    if args.dry_run:
        return _dry_run_sweep(sweep, args), None
    if not args.scheduler:
        _announce_sweep(sweep, args)
    return _run_sweep(sweep, args, only=only)


def cmd_sweep(args: argparse.Namespace) -> int:
    from sloshsph.sweeps import load_sweep

    sweep = load_sweep(args.sweep_file, out=args.out)  # ConfigError: exit 2, nothing run
    only = [name.strip() for item in args.only for name in item.split(",") if name.strip()]
    return _sweep_or_dry_run(sweep, args, only=only or None)[0]


def _rao_grid(args: argparse.Namespace) -> int:
    """``rao --depth-ratios``: one sweep over fill depth x frequency ratio (sweeps.rao_grid)."""
    from sloshsph.sweeps.rao import model_label, parse_ratios, plot_occurrence
    from sloshsph.sweeps.rao_grid import grid_marker_size, plot_rao_grid, rao_grid_sweep

    if getattr(args, "ppd", None) is not None:
        _error("--ppd (error bars from several resolutions) is not available with "
               "--depth-ratios; run the grid at one resolution")
        return 2
    if getattr(args, "ensemble", None) is not None:
        _error("--ensemble (members at each point) is not available with --depth-ratios; run "
               "the curve at one depth")
        return 2
    depths = parse_ratios(args.depth_ratios, key="--depth-ratios")
    ratios = parse_ratios(args.ratios) if args.ratios is not None else None  # None: RAO_RATIOS
    overrides = parse_set_options(args.set)
    sweep = rao_grid_sweep(depths, args.amplitude_ratio, ratios, overrides, out=args.out)
    status, result = _sweep_or_dry_run(sweep, args)
    if result is not None:
        model = model_label(overrides)
        rao_png = plot_rao_grid(result.rows, result.out / "rao.png", model=model)
        occurrence_png = plot_occurrence(result.rows, result.out / "occurrence.png", model=model,
                                         marker_size=grid_marker_size(result.rows))
        print(f"{PROG}: plots {rao_png} and {occurrence_png}")
    return status


def cmd_rao(args: argparse.Namespace) -> int:
    if args.perturb and args.ensemble is None:
        _error("--perturb perturbs the members of --ensemble N; give --ensemble too")
        return 2
    if args.depth_ratios is not None:  # a grid of depths: the occurrence diagram
        return _rao_grid(args)
    from sloshsph.sweeps.rao import (model_label, parse_ratios, plot_occurrence, plot_rao,
                                     rao_sweep)

    ratios = parse_ratios(args.ratios) if args.ratios is not None else None  # None: RAO_RATIOS
    overrides = parse_set_options(args.set)
    sweep = rao_sweep(args.depth_ratio, args.amplitude_ratio, ratios, overrides, out=args.out)
    if args.ppd is not None or args.ensemble is not None:  # error bars (issues 12.3, 28)
        return _rao_uncertainty(sweep, args, overrides)
    status, result = _sweep_or_dry_run(sweep, args)
    if result is not None:
        model = model_label(overrides)
        rao_png = plot_rao(result.rows, result.out / "rao.png", model=model)
        occurrence_png = plot_occurrence(result.rows, result.out / "occurrence.png", model=model)
        print(f"{PROG}: plots {rao_png} and {occurrence_png}")
    return status


def _rao_uncertainty(sweep, args: argparse.Namespace, overrides) -> int:
    """``rao --ppd`` and/or ``--ensemble``: the rao sweep at each resolution, N perturbed
    members at each point; error bars (U, the ensemble's spread, or both) and agreed
    regimes."""
    from sloshsph.sweeps.converge import parse_ppd
    from sloshsph.sweeps.rao import model_label
    from sloshsph.sweeps.rao_uncertainty import (ensemble_spreads, seed_ensembles,
                                                 with_ensembles, with_ppd_column,
                                                 with_resolutions, write_rao_uncertainty)

    if args.ppd is not None:
        sweep = with_resolutions(sweep, parse_ppd(args.ppd), overrides)  # ConfigError: exit 2
    ensembles = None
    if args.ensemble is not None:
        from sloshsph.sweeps.ensemble import parse_perturb

        ensembles = with_ensembles(sweep, args.ensemble,
                                   parse_perturb(args.perturb) or None)  # ConfigError: exit 2
        if args.dry_run:
            print(f"{PROG}: rao --ensemble {args.ensemble}: {args.ensemble} x "
                  f"{len(ensembles.plans)} points = {args.ensemble * len(ensembles.plans)} "
                  "runs at the finest resolution; member 0 of each point is the curve's own "
                  "run, so the ensembles below add the other "
                  f"{len(ensembles.runs.members)}")
    status, result = _sweep_or_dry_run(sweep, args)
    spreads = None
    if ensembles is not None and (result is not None or args.dry_run):
        if result is not None:
            seed_ensembles(ensembles, sweep)
        ensemble_status, runs = _sweep_or_dry_run(ensembles.runs, args)
        status = max(status, ensemble_status)
        if result is not None and runs is not None:
            from sloshsph.sweeps.ensemble_tables import write_ensemble

            for plan in ensembles.plans.values():
                write_ensemble(plan)
            spreads = ensemble_spreads(ensembles, result.rows, runs.rows)
    if result is not None:
        rows = with_ppd_column(result.rows, sweep)
        files = write_rao_uncertainty(rows, result.out, model=model_label(overrides),
                                      ensembles=spreads)
        print(f"{PROG}: table {files['csv']}, plots {files['rao']} and {files['occurrence']}")
    return status


def cmd_converge(args: argparse.Namespace) -> int:
    from sloshsph.sweeps.converge import converge_sweep, measure_convergence, parse_ppd

    overrides = parse_set_options(args.set)
    sweep = converge_sweep(args.case, parse_ppd(args.ppd), overrides,
                           out=args.out)  # ConfigError: exit 2, nothing run
    plan = None
    if args.ensemble is not None:
        from sloshsph.sweeps.converge import converge_ensemble

        plan = converge_ensemble(sweep, args.ensemble)  # ConfigError: exit 2
    status, result = _sweep_or_dry_run(sweep, args)
    noise = None
    if plan is not None and (result is not None or args.dry_run):
        if result is not None:  # member 0 is the finest rung's run: copied, not rerun
            from sloshsph.sweeps.converge import finest_member
            from sloshsph.sweeps.ensemble import seed_member_zero

            seed_member_zero(plan, finest_member(sweep))
        ensemble_status, ensemble_result = _sweep_or_dry_run(plan.sweep, args)
        status = max(status, ensemble_status)
        if ensemble_result is not None:
            from sloshsph.sweeps.converge import ensemble_noise
            from sloshsph.sweeps.ensemble_tables import write_ensemble

            write_ensemble(plan)
            noise = ensemble_noise(plan.sweep)
    if result is not None:
        measured = measure_convergence(sweep, noise=noise)
        verdicts = ", ".join(f"{name}: {g.verdict}" for name, g in measured.metrics.items())
        print(f"{PROG}: convergence of {len(measured.metrics)} metrics in {measured.csv} "
              f"({verdicts})")
    return status


def cmd_ensemble(args: argparse.Namespace) -> int:
    from sloshsph.sweeps.ensemble import ensemble_sweep, parse_perturb

    plan = ensemble_sweep(args.case, args.members, parse_perturb(args.perturb) or None,
                          parse_set_options(args.set), out=args.out)  # ConfigError: exit 2
    status, result = _sweep_or_dry_run(plan.sweep, args)
    if result is not None:
        from sloshsph.sweeps.ensemble_tables import write_ensemble

        measured = write_ensemble(plan, impact_threshold=args.impact_threshold)
        print(f"{PROG}: ensemble of {len(plan.sweep.members)} members in {measured.nc} and "
              f"{measured.json}; `{PROG} report {plan.sweep.out}` draws it")
    return status
