"""Physical constants with one definition for the whole package.

The configuration's ``fluid.gravity`` defaults to ``GRAVITY``; code that has a
configuration reads g from it, and only functions used without one (theory, analysis of a
run folder that predates the attribute) fall back to this value.

``STEADY_RTOL`` and ``STEADY_MIN_PERIODS`` are the steady-state rule's defaults
(``analysis.periods.steady_state_start``): the report's metrics.json uses them, and so do
``run.steady_rtol`` and ``run.steady_periods`` (a run that stops once steady), so the
run's stop and its report agree by default.
"""

from __future__ import annotations

#: m/s^2, standard gravity (the default of ``fluid.gravity``)
GRAVITY = 9.81

#: 1, the steady band's width over the median crest-to-trough range (analysis.periods)
STEADY_RTOL = 0.1

#: periods, how many consecutive periods in that band make a steady state
STEADY_MIN_PERIODS = 3
