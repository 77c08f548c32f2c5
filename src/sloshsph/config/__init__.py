"""Configuration of a run (README, Configuration), in rooms:

* ``schema``: the pydantic sections, their keys, defaults and checks; ``validate``;
* ``numerics``: the ``[numerics]`` section (re-exported by ``schema``);
* ``recording``: the probes, pressure, output, checkpoint and watchdog sections (likewise);
* ``base``: what every section model shares (strict, frozen, exclusive keys resolved);
* ``layers``: dotted-key overrides, ``--set`` options, the exclusive groups;
* ``loading``: built-in cases, TOML files and run folders read as a Config;
* ``formats``: the run folder's format version and the migration of older ones;
* ``messages``: pydantic's errors as one line naming the dotted key;
* ``sections``: the keys the derived quantities read, as structural types;
* ``derived``: the quantities computed from a Config (omega1 from sloshsph.theory);
* ``writing``: the resolved configuration as TOML (a run folder's config.toml);
* ``compare``: whether two configurations are the same run, up to the free keys.

The names used elsewhere are re-exported here: ``from sloshsph.config import Config``.
"""

from __future__ import annotations

from .compare import (MACHINE_FREE, RESUME_FREE, check_same_config, comparable,
                      config_difference)
from .derived import Derived
from .layers import EXCLUSIVE_GROUPS, apply_overrides, check_layer, parse_set_options
from .formats import FORMAT_VERSION
from .loading import (BUILTIN_CASES, builtin_case_path, load_config, read_saved_config,
                      saved_config_from_text)
from .schema import Config, validate
from .writing import config_to_toml, saved_config_to_toml

__all__ = [
    "BUILTIN_CASES",
    "EXCLUSIVE_GROUPS",
    "FORMAT_VERSION",
    "MACHINE_FREE",
    "RESUME_FREE",
    "Config",
    "Derived",
    "apply_overrides",
    "builtin_case_path",
    "check_layer",
    "check_same_config",
    "comparable",
    "config_difference",
    "config_to_toml",
    "load_config",
    "parse_set_options",
    "read_saved_config",
    "saved_config_from_text",
    "saved_config_to_toml",
    "validate",
]
