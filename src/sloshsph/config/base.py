"""What every section model of the schema shares: strict, frozen, and the mutually
exclusive keys of its table resolved before pydantic checks it.

A section's unknown key is an error, its values keep their TOML types, and the member of an
exclusive group (config/layers.py, EXCLUSIVE_GROUPS) that is given wins over the default
one. The sections themselves are in ``schema``, ``numerics`` and ``recording``.
"""

from __future__ import annotations

import types
from collections.abc import Mapping
from typing import Any, ClassVar, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, model_validator

from ..errors import ConfigError
from .layers import EXCLUSIVE_GROUPS, alternatives_message

_MODEL_CONFIG = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)
"""Unknown keys are errors; a config never changes after validation (it is what was run).
Strict types: TOML says what type a value is, so ``length = true``, ``length = "1.5"`` or
``vtk = 1`` are wrong types, not values to convert (an integer is still a float)."""


class _Section(BaseModel):
    model_config = _MODEL_CONFIG
    _section: ClassVar[str] = ""  # this model's table name, for its EXCLUSIVE_GROUPS

    @model_validator(mode="before")
    @classmethod
    def _choose_alternatives(cls, data: Any) -> Any:
        """Within each group the given member wins; the default member applies if none is."""
        if not isinstance(data, Mapping):
            return data  # a type error, reported by pydantic
        data = dict(data)
        for name, value in data.items():  # numpy values from Python callers: plain types
            if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
                data[name] = value.tolist()
        for name, info in cls.model_fields.items():  # TOML arrays are lists; strict wants tuples
            if isinstance(data.get(name), list) and _is_tuple(info.annotation):
                data[name] = tuple(data[name])
        for group in EXCLUSIVE_GROUPS:
            section, _ = group[0].split(".")
            if section != cls._section:
                continue
            names = [k.split(".")[1] for k in group]
            given = [n for n in names if data.get(n) is not None]
            if len(given) > 1:
                raise ConfigError(alternatives_message(group, given, ""), key=f"{section}.{given[0]}")
            for n in names:
                if given and n not in given:
                    data[n] = None
                elif not given:
                    data.pop(n, None)  # explicit None everywhere: fall back to the default
        return data


def _is_tuple(annotation: Any) -> bool:
    if get_origin(annotation) is tuple:
        return True
    return (get_origin(annotation) in (Union, types.UnionType)
            and any(_is_tuple(a) for a in get_args(annotation)))

