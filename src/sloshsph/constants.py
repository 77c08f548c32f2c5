"""Physical constants with one definition for the whole package.

The configuration's ``fluid.gravity`` defaults to ``GRAVITY``; code that has a
configuration reads g from it, and only functions used without one (theory, analysis of a
run folder that predates the attribute) fall back to this value.
"""

from __future__ import annotations

#: m/s^2, standard gravity (the default of ``fluid.gravity``)
GRAVITY = 9.81
