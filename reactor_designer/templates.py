"""Load plant files: find, read YAML, resolve ``extends`` (deep merge), apply ``--set``
overrides, validate (pydantic + cross-checks) and report problems one line each.

Merge rules (a plant ``extends`` a template or another plant and overrides what differs):

* mappings merge key by key, recursively;
* lists of named items (``gas_inlets``, ``materials``, ``vessel.sections``, ...) merge item by
  item by ``name``; new names are appended; ``{name: x, remove: true}`` drops an inherited item;
* any other list, and any scalar, replaces the inherited value;
* a mapping whose ``shape``, ``at`` or ``model`` differs from the inherited one replaces it
  (a box section replacing a cylinder keeps no ``diameter``);
* setting one of a set of alternatives drops the inherited others: a plant giving
  ``mass_flow`` drops the template's ``superficial_velocity``; likewise ``mass_fractions`` /
  ``mole_fractions``, ``height`` / ``z`` of a section, ``height`` / ``mass`` of the initial bed,
  ``n_parcels`` / ``parcel_weight`` / ``parcel_diameter``, ``cell_size`` / ``cells``, and
  ``mono`` / ``table`` / ``lognormal``.
"""
from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml
from pydantic import ValidationError

from .problems import MISSING as _MISSING
from .problems import PlantError, Problem, origin_of
from .problems import problems_from_validation as _problems_from_validation

__all__ = ["PlantError", "Problem", "load_plant", "plant_from_dict", "find_plant", "list_plants",
           "resolve", "apply_overrides", "parse_set", "ROOT", "PLANTS_DIR", "TEMPLATES_DIR"]

ROOT = Path(__file__).resolve().parents[1]
PLANTS_DIR = ROOT / "plants"
TEMPLATES_DIR = ROOT / "templates"

_RAW = object()  # cross-checks: "quote the value as written in the file"
DISCRIMINATORS = ("shape", "at", "model")
# mappings that are one value (a composition must sum to 1 by itself): replaced, never merged
WHOLE = ("mass_fractions", "mole_fractions", "composition", "ultimate_analysis_daf", "params")
ALTERNATIVES = (
    ("velocity", "superficial_velocity", "mass_flow", "normal_flow"),
    ("mass_fractions", "mole_fractions"),
    ("n_parcels", "parcel_weight", "parcel_diameter"),
    ("mono", "table", "lognormal"),
    ("cell_size", "cells"),
)
# alternatives that depend on where the mapping sits (first key of its path)
ALTERNATIVES_AT = {
    "vessel": (("height", "z"),),
    "initial_bed": (("height", "mass"),),
}


# --------------------------------------------------------------------------- finding files
def _display(path: Path) -> str:
    path = Path(path)
    for base in (Path.cwd(), ROOT):
        try:
            return str(path.resolve().relative_to(base.resolve()))
        except ValueError:
            continue
    return str(path)


def _search_dirs() -> list[Path]:
    extra = [Path(p) for p in os.environ.get("REACTOR_DESIGNER_PATH", "").split(os.pathsep) if p]
    return [*extra, PLANTS_DIR, TEMPLATES_DIR]


def find_plant(name_or_path: str | os.PathLike, near: Path | None = None) -> Path:
    """A plant file from a path or a name (searched next to ``near``, then in
    ``$REACTOR_DESIGNER_PATH``, ``plants/`` and ``templates/``)."""
    text = str(name_or_path)
    p = Path(text)
    if p.suffix in (".yaml", ".yml") or os.sep in text or "/" in text:
        for cand in ([near / p] if near is not None and not p.is_absolute() else []) + [p]:
            if cand.is_file():
                return cand
        raise PlantError([Problem(text, "", "no such plant file")])
    dirs = ([near] if near is not None else []) + _search_dirs()
    for d in dirs:
        for ext in (".yaml", ".yml"):
            cand = d / f"{text}{ext}"
            if cand.is_file():
                return cand
    known = ", ".join(n for n, *_ in _names())
    raise PlantError([Problem(text, "", f"is not a plant or template (known: {known})")])


def _names() -> list[tuple[str, Path, bool]]:
    out = []
    for d, is_template in ((PLANTS_DIR, False), (TEMPLATES_DIR, True)):
        for f in sorted(d.glob("*.yaml")):
            out.append((f.stem, f, is_template))
    return out


def list_plants() -> list[dict]:
    """Every template and plant: name, kind, description, path, template flag, and an error
    string if the file cannot be read."""
    rows = []
    for name, path, is_template in _names():
        row = {"name": name, "kind": "?", "description": "", "path": path, "template": is_template, "error": None}
        try:
            raw, _ = resolve(path)
            row["kind"] = str(raw.get("kind", "?"))
            row["description"] = str(raw.get("description", "")).strip()
        except PlantError as exc:
            row["error"] = str(exc.problems[0]) if exc.problems else "unreadable"
        rows.append(row)
    return rows


# --------------------------------------------------------------------------- reading
def read_yaml(path: Path) -> dict:
    disp = _display(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PlantError([Problem(disp, "", f"cannot be read ({exc.__class__.__name__}: {exc})")]) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        why = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise PlantError([Problem(disp, "", f"is not valid YAML{where}: {why}")]) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise PlantError([Problem(disp, "", "must be a mapping of keys (name, kind, vessel, ...)", data)])
    return data


def _is_named_list(*lists) -> bool:
    items = [x for lst in lists for x in lst]
    return bool(items) and all(isinstance(x, dict) and isinstance(x.get("name"), str) for x in items)


# alternatives inside a mapping with this key (a location switching from disc to slot)
ALTERNATIVES_IN = {
    "location": (("azimuth", "side"), ("diameter", "width"), ("diameter", "depth"), ("diameter", "height")),
}


def _drop_alternatives(base: dict, keys: Iterable[str], path: tuple) -> None:
    groups = (ALTERNATIVES + ALTERNATIVES_AT.get(path[0] if path else "", ())
              + ALTERNATIVES_IN.get(path[-1] if path else "", ()))
    for k in keys:
        for g in groups:
            if k in g:
                for other in g:
                    if other != k:
                        base.pop(other, None)


def _record(origins: dict, path: tuple, value, file: str) -> None:
    """Record ``file`` as the origin of every leaf under ``path``."""
    prefix = ".".join(map(str, path))
    for key in [k for k in origins if k == prefix or k.startswith(prefix + ".")]:
        del origins[key]
    if isinstance(value, dict) and value:
        for k, v in value.items():
            _record(origins, path + (k,), v, file)
    elif isinstance(value, list) and _is_named_list(value):
        for item in value:
            _record(origins, path + (item["name"],), item, file)
    else:
        origins[prefix] = file


def merge(base: Any, over: Any, origins: dict, file: str, path: tuple = ()) -> Any:
    """Deep-merge ``over`` onto ``base`` (see module docstring); records origins."""
    if isinstance(base, dict) and isinstance(over, dict):
        if path and path[-1] in WHOLE:
            return _fresh(over, origins, file, path)
        if any(k in over and k in base and over[k] != base[k] for k in DISCRIMINATORS):
            _record(origins, path, over, file)
            return copy.deepcopy(over)
        out = dict(base)
        _drop_alternatives(out, over.keys(), path)
        for k, v in over.items():
            out[k] = merge(out[k], v, origins, file, path + (k,)) if k in out else _fresh(v, origins, file, path + (k,))
        return out
    if isinstance(base, list) and isinstance(over, list) and _is_named_list(base, over):
        out = [copy.deepcopy(x) for x in base]
        for item in over:
            idx = next((i for i, b in enumerate(out) if b["name"] == item["name"]), None)
            if item.get("remove") is True:
                if idx is not None:
                    out.pop(idx)
                continue
            if idx is None:
                out.append(_fresh(item, origins, file, path + (item["name"],)))
            else:
                out[idx] = merge(out[idx], item, origins, file, path + (item["name"],))
        return out
    return _fresh(over, origins, file, path)


def _fresh(value, origins, file, path):
    _record(origins, path, value, file)
    return copy.deepcopy(value)


def resolve(path: Path, _seen: tuple = ()) -> tuple[dict, dict]:
    """The plant at ``path`` with its ``extends`` chain merged; and the origin file of each
    leaf (dotted path -> displayed file name)."""
    path = Path(path)
    disp = _display(path)
    key = path.resolve()
    if key in _seen:
        chain = " -> ".join(_display(p) for p in (*_seen, key))
        raise PlantError([Problem(disp, "extends", f"forms a cycle ({chain})")])
    data = read_yaml(path)
    parent = data.get("extends")
    if parent is None:
        origins: dict = {}
        _record(origins, (), data, disp)
        return data, origins
    if not isinstance(parent, str):
        raise PlantError([Problem(disp, "extends", "must be the name of a template or plant", parent)])
    try:
        parent_path = find_plant(parent, near=path.parent)
    except PlantError:
        known = ", ".join(n for n, *_ in _names())
        raise PlantError([Problem(disp, "extends", f"is not a template or plant (known: {known})", parent)]) from None
    base, origins = resolve(parent_path, (*_seen, key))
    base = dict(base)
    base.pop("extends", None)
    merged = merge(base, {k: v for k, v in data.items()}, origins, disp)
    return merged, origins


# --------------------------------------------------------------------------- overrides
def parse_set(items: Iterable[str]) -> dict:
    """``["a.b=1 m", ...]`` -> ``{"a.b": "1 m"}`` (values parsed later as YAML)."""
    out = {}
    for item in items:
        if "=" not in item:
            raise PlantError([Problem("--set", item, "must be KEY=VALUE (e.g. physics.solids_model=cghs)")])
        k, v = item.split("=", 1)
        out[k.strip()] = v
    return out


def _yaml_value(text):
    if not isinstance(text, str):
        return text
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(raw: dict, overrides: Mapping[str, Any], origins: dict | None = None) -> dict:
    """Apply dotted-path overrides (list items by ``name``) to a copy of ``raw``."""
    raw = copy.deepcopy(raw)
    origins = {} if origins is None else origins
    problems = []
    for key, text in overrides.items():
        value = _yaml_value(text)
        parts = [p for p in str(key).split(".")]
        if not parts or any(p == "" for p in parts):
            problems.append(Problem("--set", str(key), "is not a dotted path (e.g. gas_inlets.air_grid.temperature)"))
            continue
        node, walked = raw, []
        ok = True
        for part in parts[:-1]:
            if isinstance(node, dict):
                if not isinstance(node.get(part), (dict, list)):
                    node[part] = {}
                node = node[part]
            elif isinstance(node, list):
                hit = _list_item(node, part)
                if hit is None:
                    names = [x.get("name") for x in node if isinstance(x, dict) and "name" in x]
                    problems.append(Problem("--set", ".".join(walked + [part]),
                                            f"names no item of {'.'.join(walked)} (have: {', '.join(map(str, names)) or 'none'})"))
                    ok = False
                    break
                node = hit
            walked.append(part)
        if not ok:
            continue
        leaf = parts[-1]
        path = tuple(parts)
        if isinstance(node, list):
            idx = next((i for i, x in enumerate(node) if isinstance(x, dict) and x.get("name") == leaf), None)
            if idx is None:
                names = [x.get("name") for x in node if isinstance(x, dict) and "name" in x]
                problems.append(Problem("--set", str(key),
                                        f"names no item of {'.'.join(walked)} (have: {', '.join(map(str, names)) or 'none'})"))
                continue
            node[idx] = merge(node[idx], value, origins, "--set", path) if isinstance(value, dict) else value
            continue
        if not isinstance(node, dict):
            problems.append(Problem("--set", str(key), "does not lead into a mapping"))
            continue
        if leaf in node and ((isinstance(node[leaf], dict) and isinstance(value, dict)) or (
                isinstance(node[leaf], list) and isinstance(value, list) and _is_named_list(node[leaf], value))):
            node[leaf] = merge(node[leaf], value, origins, "--set", path)
        else:
            _drop_alternatives(node, [leaf], path[:-1])
            node[leaf] = value
            _record(origins, path, value, "--set")
    if problems:
        raise PlantError(problems)
    return raw


def _list_item(lst: list, part: str):
    for x in lst:
        if isinstance(x, dict) and x.get("name") == part:
            return x
    if part.isdigit() and int(part) < len(lst):
        return lst[int(part)]
    return None


# --------------------------------------------------------------------------- validation
def _lookup(raw: Any, dotted: str):
    """The raw value at a dotted path (list items by name); _MISSING if absent."""
    node = raw
    for part in dotted.split(".") if dotted else []:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and _list_item(node, part) is not None:
            node = _list_item(node, part)
        else:
            return _MISSING
    return _MISSING if isinstance(node, (dict, list)) else node


def plant_from_dict(raw: dict, source: str | os.PathLike = "<plant>", overrides: Mapping[str, Any] | None = None,
                    origins: dict | None = None):
    """Validate an already-read plant mapping (``extends`` resolved next to ``source``)."""
    from .checks import cross_check
    from .schema import Plant

    disp = _display(Path(source)) if source != "<plant>" else "<plant>"
    if not isinstance(raw, dict):
        raise PlantError([Problem(disp, "", "must be a mapping of keys (name, kind, vessel, ...)", raw)])
    if origins is None:
        origins = {}
        parent = raw.get("extends")
        if parent is not None:
            if not isinstance(parent, str):
                raise PlantError([Problem(disp, "extends", "must be the name of a template or plant", parent)])
            near = Path(source).parent if source != "<plant>" else None
            try:
                parent_path = find_plant(parent, near=near)
            except PlantError:
                known = ", ".join(n for n, *_ in _names())
                raise PlantError([Problem(disp, "extends", f"is not a template or plant (known: {known})", parent)]) from None
            base, origins = resolve(parent_path)
            base = dict(base)
            base.pop("extends", None)
            raw = merge(base, raw, origins, disp)
        else:
            _record(origins, (), raw, disp)
    overrides = dict(overrides or {})
    if overrides:
        raw = apply_overrides(raw, overrides, origins)
    try:
        plant = Plant.model_validate(copy.deepcopy(raw))
    except ValidationError as exc:
        raise PlantError(_problems_from_validation(exc, raw, origins, disp, Plant)) from None
    errors, warnings = cross_check(plant, raw)
    if errors:
        raise PlantError([Problem(origin_of(origins, tuple(p.split(".")), disp), p, why,
                                  _lookup(raw, p) if v is _RAW else v) for p, why, v in errors])
    plant._raw = raw
    plant._source = Path(source) if source != "<plant>" else None
    plant._warnings = [f"{disp}: {p}: {why}" for p, why in warnings]
    plant._overrides = overrides
    return plant


def load_plant(name_or_path: str | os.PathLike, overrides: Mapping[str, Any] | None = None):
    """A validated plant from a name (``plants/``, ``templates/``) or a path, with dotted
    ``overrides`` (``{"gas_inlets.air_grid.superficial_velocity": "0.6 m/s"}``).

    Raises :class:`PlantError` listing every problem (file, dotted path, value, why).
    """
    path = find_plant(name_or_path)
    raw, origins = resolve(path)
    return plant_from_dict(raw, path, overrides, origins=dict(origins))
