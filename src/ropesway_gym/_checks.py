"""Argument checks shared by the envs, the physics and the scenarios: a clear ``ValueError`` naming the parameter,
its value and what is allowed (``params`` has its own, standard-library only)."""

from __future__ import annotations

import math
import numbers
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray


def require(ok: bool, name: str, value: Any, allowed: str, prefix: str = "") -> None:
    """Unless ``ok``, raise ``{prefix}{name}={value!r} is not allowed: {name} must be {allowed}``."""
    if not ok:
        raise ValueError(f"{prefix}{name}={value!r} is not allowed: {name} must be {allowed}")


def is_finite(x: Any) -> bool:
    """A finite real number: a Python or numpy int or float, not a bool, a string or an array."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)


def is_int(x: Any, low: int) -> bool:
    """A Python or numpy integer ``>= low``, not a bool."""
    return isinstance(x, numbers.Integral) and not isinstance(x, bool) and int(x) >= low


def is_name(x: Any, names: tuple[str, ...]) -> bool:
    return isinstance(x, str) and x in names


def real_array(name: str, value: Any, shape: tuple[int, ...] | None = None, prefix: str = "") -> NDArray[np.float64]:
    """``value`` as a float array if it holds finite real numbers (ints or floats; not complex numbers, strings,
    objects or bools), of ``shape`` if given. ``prefix`` goes before the message (who gave the value)."""
    try:
        a = np.asarray(value)
    except ValueError:  # a ragged sequence
        a = np.empty(0, object)
    if a.dtype.kind not in "iuf":
        rule = f"hold real numbers (ints or floats), not {a.dtype}"
    elif shape is not None and a.shape != shape:
        rule = f"have shape {shape}, got shape {a.shape}"
    elif not np.isfinite(a).all():
        rule = "be finite (no NaN or inf)"
    else:
        return a.astype(np.float64, copy=False)
    raise ValueError(f"{prefix}{name}={value!r} is not allowed: {name} must {rule}")


def writable_dir(name: str, path: Path) -> Path:
    """``path``, created if need be, if a file can be written there; else ``SystemExit`` naming ``name``
    (for scripts' output folders, checked before any work)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as e:
        raise SystemExit(f"{name}={str(path)!r} is not allowed: it must be a writable directory ({e})") from e
    return path
