"""``sloshsph report RUN``: figures, bore metrics and one self-contained HTML page per run.

``report`` writes ``RUN/report/`` (``write_report``; ``load_experiment`` reads an
experiment's probe record to overlay); ``plots`` draws figures straight from run-folder
files (``sloshsph.report.plots.plot_probes``, ``plot_snapshots``). The metrics themselves
are ``sloshsph.analysis``.
"""

from __future__ import annotations

from .report import load_experiment, write_report

__all__ = ["load_experiment", "write_report"]
