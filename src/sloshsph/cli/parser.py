"""The argument parser of the ``sloshsph`` command: every subcommand and its options,
the options several share as parent parsers. docs/hooks/cli_reference.py generates the
command-line reference from :func:`build_parser`."""

from __future__ import annotations

import argparse

from sloshsph.config import BUILTIN_CASES
from sloshsph.version import __version__

from .common import PROG
from .runs import cmd_cases, cmd_report, cmd_run, cmd_show
from .sweeping import cmd_converge, cmd_ensemble, cmd_rao, cmd_sweep


def _parent(*arguments: tuple[tuple[str, ...], dict]) -> argparse.ArgumentParser:
    """A parent parser holding ``arguments`` ((flags, add_argument keywords) each)."""
    parent = argparse.ArgumentParser(add_help=False)
    for flags, kwargs in arguments:
        parent.add_argument(*flags, **kwargs)
    return parent


def _shared_options() -> dict[str, argparse.ArgumentParser]:
    """The options several commands share, one parent parser each."""
    case_help = f"built-in case ({', '.join(BUILTIN_CASES)}) or path to a TOML file (default: C47)"
    set_help = ("override a configuration key, e.g. --set motion.amplitude=0.01 (repeatable; "
                "VALUE is TOML, a bare word a string)")
    return dict(
        case=_parent((("case",), dict(nargs="?", default="C47", metavar="CASE", help=case_help))),
        # run: no default here, so that --resume can tell a CASE given from none
        run_case=_parent((("case",), dict(nargs="?", default=None, metavar="CASE",
                                          help=case_help))),
        set=_parent((("--set",), dict(action="append", default=[], metavar="KEY=VALUE",
                                      help=set_help))),
        quiet=_parent((("--quiet",), dict(action="store_true", help="no progress display"))),
        scheduler=_parent((("--scheduler",), dict(
            metavar="ADDRESS",
            help="address of a running dask scheduler, e.g. tcp://host:8786 (default: a local cluster)"))),
        dry_run=_parent((("--dry-run",), dict(
            action="store_true",
            help="print the estimated cost (particles, steps, wall time, memory) and stop: "
                 "nothing is run or written")),
                        (("--calibrate",), dict(
            action="store_true",
            help="with --dry-run: first measure this machine's cost constant (a few seconds; "
                 "cached for later dry runs)"))),
    )


def _out(help_text: str) -> argparse.ArgumentParser:
    return _parent((("--out",), dict(metavar="DIR", help=help_text)))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="2D corrected-SPH simulation of liquid sloshing in swaying tanks.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    o = _shared_options()
    sweep_options = [o["scheduler"], o["quiet"], o["dry_run"]]

    run_p = commands.add_parser(
        "run", help="run a case into a run folder, or resume one",
        parents=[o["run_case"], _out("run folder (default: runs/<case name>)"), o["set"],
                 o["quiet"], o["dry_run"]])
    run_p.add_argument("--resume", metavar="RUN",
                       help="continue the interrupted or killed run in folder RUN from its "
                            "checkpoint (--set may change run.threads, checkpoint.*, watchdog.*)")
    run_p.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    run_p.set_defaults(func=cmd_run)

    cases_p = commands.add_parser("cases", help="list the built-in cases and their default cost")
    cases_p.set_defaults(func=cmd_cases)

    show_p = commands.add_parser("show", help="print the resolved configuration as TOML: of a case "
                                 "every key (a template), of a run folder what it ran",
                                 parents=[o["case"], o["set"]])
    show_p.set_defaults(func=cmd_show)

    report_p = commands.add_parser("report", help="figures, bore metrics and index.html for a run folder")
    report_p.add_argument("run", metavar="RUN", help="run folder (written by sloshsph run)")
    report_p.add_argument("--experiment", metavar="FILE.csv", action="append",
                          help="experiment record to overlay: columns t (s) or t_over_T, and eta (m, "
                               "a wave record) or p (Pa, a pressure record: needs the run's "
                               "pressure sensors); once for each kind")
    report_p.set_defaults(func=cmd_report)

    sweep_p = commands.add_parser(
        "sweep", help="run every member of a sweep file (dask.distributed)",
        parents=[_out("sweep folder (default: the file's out, else sweeps/<file stem>)"),
                 *sweep_options])
    sweep_p.add_argument("sweep_file", metavar="SWEEP.toml", help="sweep file: base, out, [set], [vary]")
    sweep_p.add_argument("--only", action="append", default=[], metavar="NAME",
                         help="run only this member (its folder name; repeatable or "
                              "comma-separated); the table still lists every member")
    sweep_p.set_defaults(func=cmd_sweep)

    rao_p = commands.add_parser(
        "rao", help="sweep omega/omega1 on the C47 tank; plot rao.png and occurrence.png",
        parents=[o["set"], _out("sweep folder (default: sweeps/rao-h<H/L>-a<A/L>)"),
                 *sweep_options])
    depth_p = rao_p.add_mutually_exclusive_group()
    depth_p.add_argument("--depth-ratio", type=float, default=0.06, metavar="H/L", help="fill depth over tank length (default 0.06)")
    depth_p.add_argument("--depth-ratios", metavar="START:STOP:N|LIST",
                         help="a grid instead: these H/L values times the --ratios, one sweep "
                              "(members fill_depth-<H>_frequency_ratio-<r>); occurrence.png "
                              "shows every point, rao.png the curve at each depth")
    rao_p.add_argument("--amplitude-ratio", type=float, default=0.03, metavar="A/L", help="sway amplitude over tank length (default 0.03)")
    rao_p.add_argument("--ratios", metavar="START:STOP:N|LIST",
                       help="omega/omega1 values, START:STOP:COUNT or comma-separated (default 0.8:1.8:11)")
    rao_p.add_argument("--ppd", metavar="N,N[,N]",
                       help="run every ratio at each of these particles per depth (two or "
                            "three) and draw each point with its GCI band as in converge; "
                            "each value N costs about (N/6)^3 the default sweep")
    rao_p.add_argument("--ensemble", type=int, metavar="N",
                       help="run N members at each point (at the finest resolution): the "
                            "point's run and N-1 perturbed twins as `sloshsph ensemble` draws "
                            "them; the error bar becomes sqrt(U^2 + (2 sd)^2), U the --ppd "
                            "band (0 without), sd the members' standard deviation. Costs N "
                            "times the curve's runs at that resolution")
    rao_p.add_argument("--perturb", action="append", default=[], metavar="KIND=SIZE",
                       help="with --ensemble, as in `sloshsph ensemble` (default positions=1e-9 "
                            "dx; depth-averaged schemes: phase=SIZE or amplitude=SIZE)")
    rao_p.set_defaults(func=cmd_rao)

    converge_p = commands.add_parser(
        "converge", help="run a case at several resolutions (a sweep); per metric the observed "
                         "order, Richardson extrapolation, uncertainty (GCI) and a verdict",
        parents=[o["case"], o["set"], _out("folder (default: sweeps/converge-<case name>)"),
                 *sweep_options])
    converge_p.add_argument("--ppd", default="8,12,18", metavar="N,N,N",
                            help="particles per depth of the ladder, comma-separated (default "
                                 "8,12,18; three or more for an observed order)")
    converge_p.add_argument("--ensemble", type=int, metavar="N",
                            help="also run N members at the finest resolution (round-off "
                                 "perturbed initial positions, as `sloshsph ensemble`; costs "
                                 "N - 1 runs of the finest member, whose own run is member 0): "
                                 "a verdict whose differences lie "
                                 "within twice their standard error reads 'within noise'")
    converge_p.set_defaults(func=cmd_converge)

    ensemble_p = commands.add_parser(
        "ensemble", help="run a case N times, each member perturbed by a small random draw; "
                         "the distribution of the per-period maxima, phases and impacts",
        description="Run CASE N times (a sweep: members DIR/member-000 ..., member-000 "
                    "unperturbed, member k drawn with seed k) and write DIR/ensemble.nc and "
                    "DIR/ensemble.json: per probe, pressure sensor and wall load, every "
                    "member's maximum in each period and its phase, with mean, standard "
                    "deviation (ddof 1), standard error, 5/50/95 % quantiles and range; "
                    "per sensor every impact. Cost: N times one run (`sloshsph run CASE "
                    "--dry-run`), divided among the workers; the estimate is printed before "
                    "it starts. Rerunning the command skips completed members.",
        parents=[o["case"], o["set"], _out("ensemble folder (default: sweeps/ensemble-<case "
                                           "name>)"), *sweep_options])
    ensemble_p.add_argument("-n", "--members", type=int, required=True, metavar="N",
                            help="number of members (at least 2); costs N runs")
    ensemble_p.add_argument("--perturb", action="append", default=[], metavar="KIND=SIZE",
                            help="repeatable; each draw uniform in [-SIZE, SIZE]: positions "
                                 "(each particle's initial x and y, in dx), phase (rad, added "
                                 "to motion.phase), amplitude (relative), period (relative). "
                                 "Default positions=1e-9 (round-off); depth-averaged schemes "
                                 "have no particles: give phase or amplitude")
    ensemble_p.add_argument("--impact-threshold", type=float, default=None, metavar="PA",
                            help="gauge pressure (Pa) above which a pressure peak is an impact "
                                 "(default: the sensor's hydrostatic pressure plus rho g H)")
    ensemble_p.set_defaults(func=cmd_ensemble)
    return parser
