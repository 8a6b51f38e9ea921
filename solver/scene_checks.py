"""The check every Scene part makes of its values: ``SceneError`` naming the field."""
import math


class SceneError(ValueError):
    """A Scene part was given values the solver cannot run; the message names the field."""


def _require(cond: bool, what: str, value, why: str) -> None:
    if not cond:
        raise SceneError(f"{what}: {value!r} {why}")


def _finite(x) -> bool:
    try:
        return all(math.isfinite(float(v)) for v in (x if isinstance(x, (tuple, list)) else (x,)))
    except (TypeError, ValueError):
        return False
