"""Problems with a plant, one line each: ``file: field.path: "value" why``.

``Problem`` and ``PlantError`` are what bad input raises; the helpers turn pydantic's
validation errors into problems whose paths name list items by ``name`` (the dotted paths
``--set`` takes) and whose file is the one the offending value came from.
"""
from __future__ import annotations

import types
import typing
from dataclasses import dataclass
from typing import Any, Iterable

from pydantic import BaseModel, ValidationError

from .units import format_value

__all__ = ["Problem", "PlantError", "MISSING", "problems_from_validation", "origin_of"]

MISSING = _MISSING = object()


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a plant: the file, the dotted field path, the value and why."""

    file: str
    path: str
    why: str
    value: Any = _MISSING

    def __str__(self) -> str:
        where = f"{self.path}: " if self.path else ""
        if self.value is _MISSING:
            return f"{self.file}: {where}{self.why}"
        return f"{self.file}: {where}{format_value(self.value)} {self.why}"


class PlantError(Exception):
    """A plant file cannot be loaded; ``problems`` lists every problem found."""

    def __init__(self, problems: Iterable[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def _named_path(raw: Any, loc: tuple) -> tuple[str, ...]:
    """Pydantic's loc (list indices) -> dotted names (list items by ``name``)."""
    out, node = [], raw
    for el in loc:
        if isinstance(el, int) and node is not None and not isinstance(node, list):
            continue  # a scalar the schema spreads over a tuple (cell_size: 1 cm)
        if isinstance(el, int) and isinstance(node, list) and 0 <= el < len(node):
            item = node[el]
            out.append(item["name"] if isinstance(item, dict) and isinstance(item.get("name"), str) else str(el))
            node = item
        elif isinstance(node, dict) and el in node:
            out.append(str(el))
            node = node[el]
        else:
            out.append(str(el))
            node = None
    return tuple(out)


def _model_at(root: type, loc: tuple):
    """The pydantic model class found at ``loc`` below ``root`` (None if not a model)."""
    def unwrap(tp):
        while True:
            origin = typing.get_origin(tp)
            if origin is typing.Annotated:
                tp = typing.get_args(tp)[0]
            elif origin in (typing.Union, types.UnionType):
                args = [a for a in typing.get_args(tp) if a is not type(None)]
                tp = args[0] if args else tp
                if len(args) <= 1:
                    continue
                return tp
            else:
                return tp

    tp = root
    for el in loc:
        tp = unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            f = tp.model_fields.get(el) if isinstance(el, str) else None
            if f is None:
                return None
            tp = f.annotation
        else:
            origin = typing.get_origin(tp)
            args = typing.get_args(tp)
            if origin in (list, tuple) and args:
                tp = args[0]
            elif origin is dict and len(args) == 2:
                tp = args[1]
            else:
                return None
    tp = unwrap(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _why(err: dict, root: type) -> str:
    t = err.get("type", "")
    msg = err.get("msg", "")
    ctx = err.get("ctx") or {}
    if t == "missing":
        return "is required"
    if t == "extra_forbidden":
        model = _model_at(root, tuple(err["loc"][:-1]))
        if model is not None:
            keys = list(model.model_fields)
            return f"is not a known key (valid keys: {', '.join(keys)})"
        return "is not a known key"
    if t == "literal_error":
        return f"is not one of {ctx.get('expected', '')}".replace("'", "")
    if t in ("bool_parsing", "bool_type"):
        return "must be true or false"
    if t in ("int_parsing", "int_type", "int_from_float"):
        return "must be a whole number"
    if t in ("float_parsing", "float_type"):
        return "must be a number"
    if t in ("dict_type", "model_type", "model_attributes_type"):
        return "must be a mapping (key: value, ...)"
    if t in ("list_type", "tuple_type"):
        return "must be a list"
    if t in ("string_type",):
        return "must be text"
    if t == "too_short":
        return f"needs at least {ctx.get('min_length', 1)} item(s)"
    if t == "too_long":
        return f"has too many items (at most {ctx.get('max_length')})"
    if t == "value_error":
        return msg.split(", ", 1)[1] if msg.startswith("Value error, ") else msg
    if t == "assertion_error":
        return msg.split(", ", 1)[1] if ", " in msg else msg
    return msg[:1].lower() + msg[1:] if msg else t


def origin_of(origins: dict, path: tuple, default: str) -> str:
    """The file a value at ``path`` came from: the file of that leaf (or of the leaf above
    it); for a mapping, the file all its leaves came from; else ``default`` (the plant)."""
    for n in range(len(path), 0, -1):
        f = origins.get(".".join(path[:n]))
        if f is not None:
            return f
    prefix = ".".join(path) + "."
    files = {f for k, f in origins.items() if k.startswith(prefix)}
    return files.pop() if len(files) == 1 and path else default


def _problems_from_validation(exc: ValidationError, raw: dict, origins: dict, default: str, root: type) -> list[Problem]:
    out, seen = [], set()
    for err in exc.errors():
        loc = tuple(err.get("loc", ()))
        path = _named_path(raw, loc)
        dotted = ".".join(path)
        why = _why(err, root)
        value = _MISSING if err.get("type") in ("missing",) else err.get("input", _MISSING)
        if isinstance(value, dict) or (isinstance(value, list) and len(format_value(value)) > 60):
            value = _MISSING  # a whole item: the message says what is wrong with it
        key = (dotted, why)
        if key in seen:
            continue
        seen.add(key)
        out.append(Problem(origin_of(origins, path, default), dotted, why, value))
    return out


problems_from_validation = _problems_from_validation
