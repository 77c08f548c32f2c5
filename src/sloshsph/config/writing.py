"""The resolved configuration as TOML: every key with its unit, ``[derived]`` appended.

This is what a run folder's config.toml holds (README, The run folder) and what
``sloshsph show`` prints; :func:`sloshsph.config.load_config` reads it back.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import tomli_w

from .derived import DERIVED_DOCS, Derived
from .messages import model_at
from .schema import Config

__all__ = ["config_to_toml"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else tomli_w.dumps({"k": key})[4:].strip()


def _plain(value: Any) -> Any:
    """numpy scalars and arrays (from the solver's derived values) to TOML-able Python."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    return value


def _toml_value(value: Any) -> str:
    """One-line TOML for a value; arrays and tables stay inline (tomli_w would split them)."""
    value = _plain(value)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return tomli_w.dumps({"v": value})[len("v = "):].rstrip("\n")


def _section_lines(values: Mapping[str, Any], docs: Mapping[str, str]) -> list[str]:
    body = [(f"{_toml_key(k)} = {_toml_value(v)}", docs.get(k, "")) for k, v in values.items()]
    width = min(max((len(b) for b, _ in body), default=0), 44)
    return [f"{b:<{width}}  # {d}" if d else b for b, d in body]


def config_to_toml(cfg: Config, derived: Mapping[str, Any] | Derived | None = None) -> str:
    """The full resolved configuration as TOML (None fields omitted), each key with its unit.

    With ``derived`` (e.g. ``cfg.derived().as_dict()`` plus particle counts) a ``[derived]``
    table is appended; :func:`load_config` ignores it when the file is read back.
    """
    dumped = cfg.model_dump(exclude_none=True)
    lines = ["# sloshsph configuration, fully resolved (SI units)"]
    scalars = {k: v for k, v in dumped.items() if not isinstance(v, Mapping)}
    docs = {k: f.description or "" for k, f in Config.model_fields.items()}
    lines += _section_lines(scalars, docs)
    for name, values in dumped.items():
        if not isinstance(values, Mapping):
            continue
        model = model_at(Config, [name])
        section_docs = {k: f.description or "" for k, f in model.model_fields.items()} if model else {}
        lines += ["", f"[{name}]"] + _section_lines(values, section_docs)
    if derived is not None:
        values = derived.as_dict() if isinstance(derived, Derived) else dict(derived)
        lines += ["", "[derived]  # computed from the keys above; ignored when this file is loaded"]
        lines += _section_lines(values, DERIVED_DOCS)
    return "\n".join(lines) + "\n"
