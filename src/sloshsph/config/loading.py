"""Reading a case: a built-in name, a TOML file or a run folder, then overrides.

A case is data (a TOML file) so that a sweep can vary any key and the resolved
configuration saved with a run reproduces it. The file is one layer, the overrides the
next (sloshsph.config.layers); the merged dict is validated once (schema.validate).
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .layers import apply_overrides, check_layer
from .schema import Config, validate

__all__ = ["BUILTIN_CASES", "builtin_case_path", "load_config"]

BUILTIN_CASES: tuple[str, ...] = ("C54", "C47", "C48", "Ccc", "bouscasse2013", "spheric10", "still",
                                 "dambreak")
"""Names of the case files shipped in ``sloshsph/cases`` (Table 1 of the seed, then checks)."""

_CASES_DIR = Path(__file__).resolve().parent.parent / "cases"


def builtin_case_path(name: str) -> Path:
    """Path of the TOML file of a built-in case."""
    if name not in BUILTIN_CASES:
        raise ConfigError(f"unknown built-in case {name!r}; built-in cases: {', '.join(BUILTIN_CASES)}")
    return _CASES_DIR / f"{name}.toml"


def load_config(case: str | os.PathLike = "C47", overrides: Mapping[str, Any] | None = None) -> Config:
    """Read a case (built-in name, TOML file, or run folder), apply overrides, validate once.

    A ``[derived]`` table (as in a run folder's config.toml) is ignored, so a saved
    configuration can be rerun. A file without ``name`` is named after its stem, so that
    its default run folder is not the shared ``runs/custom``.
    """
    path = _resolve_case(case)
    data = _read_toml(path)
    if data.pop("derived", None) is not None:
        keep_older_numerics(data)
    check_layer(data, where=f" (both set in {path})")
    data.setdefault("name", path.stem if path.name != "config.toml" else path.parent.name)
    _anchor_motion_file(data, path.parent)
    if overrides:
        data = apply_overrides(data, overrides)
        _anchor_motion_file(data, Path.cwd())  # a --set file is relative to where it was typed
    return validate(data)


# keys whose default changed the scheme, with the value a run saved before the key existed
# ran with: a run folder (config.toml with [derived]) or checkpoint of that version resumes
# or reruns as it was run
KEYS_ADDED_LATER = {
    ("numerics", "volume_relaxation"): 0.0,
    # saved before the key existed: most such runs held the contact at the step's end only
    ("numerics", "wall_contact_stages"): "none",
}


def keep_older_numerics(data: dict[str, Any]) -> None:
    """Fill the keys a saved configuration of an earlier version lacks with what it ran."""
    for (section, key), value in KEYS_ADDED_LATER.items():
        table = data.setdefault(section, {})
        if isinstance(table, dict):
            table.setdefault(key, value)


def _anchor_motion_file(data: dict[str, Any], base: Path) -> None:
    """A relative ``motion.file`` made absolute from ``base`` (the case file's folder), so
    that the configuration saved in a run folder names the same table wherever it is read."""
    motion = data.get("motion")
    if isinstance(motion, dict) and isinstance(motion.get("file"), str) and motion["file"]:
        motion["file"] = os.path.abspath(base / motion["file"])


def _resolve_case(case: str | os.PathLike) -> Path:
    if isinstance(case, str) and case in BUILTIN_CASES:
        return builtin_case_path(case)
    path = Path(case)
    if path.is_dir() and (path / "config.toml").is_file():
        return path / "config.toml"
    if path.is_file():
        return path
    if isinstance(case, str):
        folded = [c for c in BUILTIN_CASES if c.lower() == case.lower()]
        if folded:
            return builtin_case_path(folded[0])
    raise ConfigError(
        f"unknown case {str(case)!r}: not a built-in case ({', '.join(BUILTIN_CASES)}) "
        "nor an existing TOML file"
    )


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:  # its message carries line and column
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    except UnicodeDecodeError as e:  # tomllib reads UTF-8 only
        line = e.object[:e.start].count(b"\n") + 1
        raise ConfigError(f"{path}: invalid TOML: not UTF-8 text (byte {e.start}, line {line})") from None
    except OSError as e:
        raise ConfigError(f"cannot read {path}: {e.strerror or e}") from None

