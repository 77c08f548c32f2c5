"""Validation errors as one line naming the dotted key the user typed.

pydantic reports a location (``("numerics", "kernal")``) and a message; this turns the
first error into a ConfigError with the dotted key (``numerics.kernal``), a hint for a
misspelt key and the value given. The model tree is passed in (``root``) so that this
module needs nothing of the schema.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from ..errors import ConfigError

__all__ = ["from_validation_error", "model_at"]


def _dotted(loc: Sequence[str | int]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def model_at(root: type[BaseModel], loc: Sequence[str | int]) -> type[BaseModel] | None:
    """The model class whose fields live at ``loc`` below ``root`` (for listing allowed keys)."""
    model: type[BaseModel] = root
    for part in loc:
        if isinstance(part, int):
            continue
        info = model.model_fields.get(part)
        if info is None:
            return None
        nested = _find_model(info.annotation)
        if nested is None:
            return None
        model = nested
    return model


def _find_model(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if get_origin(annotation) in (list, tuple, Union) or get_args(annotation):
        for arg in get_args(annotation):
            found = _find_model(arg)
            if found is not None:
                return found
    return None


def from_validation_error(exc: ValidationError, root: type[BaseModel]) -> ConfigError:
    """Turn pydantic's first error in validating ``root`` into a ConfigError naming the
    dotted key.

    Unknown keys go first: a misspelt key usually explains a "field required" beside it.
    """
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    inner = (err.get("ctx") or {}).get("error")
    if isinstance(inner, ConfigError):
        return ConfigError(inner.message, key=inner.key or _dotted(err["loc"]) or None)
    loc = err["loc"]
    key = _dotted(loc) or None
    if err["type"] == "extra_forbidden":
        model = model_at(root, loc[:-1])
        allowed = list(model.model_fields) if model else []
        hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        parent = _dotted(loc[:-1])
        prefix = f"{parent}." if parent else ""
        message = "unknown key"
        if hint:
            message += f"; did you mean {prefix}{hint[0]}?"
        elif allowed:
            message += f" (allowed {'in [' + parent + ']' if parent else 'at top level'}: {', '.join(allowed)})"
        return ConfigError(message, key=key)
    message = err["msg"]
    if message.startswith("Value error, "):
        message = message[len("Value error, "):]
    message = message[:1].lower() + message[1:]
    value = err.get("input")
    if isinstance(value, (int, float, str, bool)) and err["type"] not in ("missing", "value_error"):
        message += f" (got {value!r})"
    return ConfigError(message, key=key)

