"""Argument checks shared by every stage, each written once; messages name the argument."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from planargrasp.errors import InputError


def as_contacts(points, normals):
    """Validate ``points`` and ``normals`` and return them as float arrays ``(..., m, 2)``."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"points: cannot be read as a float array ({exc})") from None
    try:
        n = np.asarray(normals, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"normals: cannot be read as a float array ({exc})") from None
    for name, a in (("points", p), ("normals", n)):
        if a.ndim < 2 or a.shape[-1] != 2:
            raise InputError(f"{name}: expected shape (..., m, 2), got {a.shape}")
        if a.shape[-2] < 1:
            raise InputError(f"{name}: need at least one contact (m >= 1), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name}: contains NaN or infinite values")
    if p.shape != n.shape:
        raise InputError(f"points and normals: shapes differ, {p.shape} and {n.shape}")
    if n.size and np.any((n[..., 0] == 0) & (n[..., 1] == 0)):
        raise InputError("normals: contains a zero vector (a contact needs a direction)")
    return p, n


def as_mu(mu, batch_shape, name="mu"):
    try:
        m = np.asarray(mu, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: cannot be read as a float ({exc})") from None
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise InputError(f"{name}: must be finite and >= 0, got {mu!r}")
    try:
        return np.broadcast_to(m, batch_shape)
    except ValueError:
        raise InputError(
            f"{name}: shape {m.shape} does not broadcast to the batch shape {batch_shape}"
        ) from None


def as_center(center):
    try:
        c = np.asarray(center, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"center: cannot be read as a float pair ({exc})") from None
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise InputError(f"center: expected two finite numbers, got {center!r}")
    return c


def as_scale(torque_scale):
    try:
        r = float(torque_scale)
    except (TypeError, ValueError):
        raise InputError(
            f"torque_scale: expected a positive number, got {torque_scale!r}"
        ) from None
    if not np.isfinite(r) or r <= 0:
        raise InputError(f"torque_scale: expected a finite number > 0, got {torque_scale!r}")
    return r


# --------------------------------------------------------------------------------------------
# scalars: one check per kind of option, used by the carriers and the public functions
# --------------------------------------------------------------------------------------------

#: The seed ``rng=None`` stands for, everywhere: two identical calls give identical answers.
DEFAULT_SEED = 0


def shown(value) -> str:
    """Return a value for a message as the user would write it: ``0.5 0.2``, ``3``, ``nan``.

    Numbers in their shortest form (``1`` for 1.0), sequences space-separated (a command
    line's ``LO HI``), anything else as its ``repr``.
    """
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, int | float | np.integer | np.floating):
        x = float(value)
        return f"{x:.0f}" if x.is_integer() and abs(x) < 1e16 else repr(x)
    if isinstance(value, list | tuple | np.ndarray):
        return " ".join(map(shown, value))
    return repr(value)


def is_int(value) -> bool:
    """Return whether ``value`` is an integer (``bool`` is not)."""
    return not isinstance(value, bool) and isinstance(value, int | np.integer)


def is_real(value) -> bool:
    """Return whether ``value`` is a real number (``bool`` is not)."""
    return not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)


def integer(name, value, low: int = 1) -> int:
    """Check an integer option ``>= low`` (1: "a positive integer"; ``bool`` is refused).

    Examples
    --------
    >>> integer("top", 3), integer("top", 0, low=0)
    (3, 0)
    >>> integer("chunk", 0)
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: chunk: expected a positive integer, got 0
    """
    if not is_int(value) or value < low:
        what = "a positive integer" if low == 1 else f"an integer >= {low}"
        raise InputError(f"{name}: expected {what}, got {value!r}")
    return int(value)


def friction(name, value) -> float:
    """Check one friction coefficient: a finite real ``>= 0``.

    Examples
    --------
    >>> friction("mu", 0.5)
    0.5
    >>> friction("mu", -1)
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: mu: expected a finite friction coefficient >= 0, got -1
    """
    if not (is_real(value) and math.isfinite(value) and value >= 0):
        raise InputError(f"{name}: expected a finite friction coefficient >= 0, got {value!r}")
    return float(value)


def sigma(name, value) -> float:
    """Check a standard deviation: a finite real ``>= 0``."""
    if not is_real(value):
        raise InputError(f"{name}: expected a standard deviation >= 0, got {value!r}")
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"{name}: expected a finite standard deviation >= 0, got {value!r}")
    return float(value)


def as_rng(rng, name="rng") -> np.random.Generator:
    """Return a Generator from the one ``rng`` convention: a Generator, an int seed, or None.

    ``None`` means the fixed :data:`DEFAULT_SEED`, so a call without ``rng`` is repeatable;
    pass a ``Generator`` to share one stream across calls.

    Examples
    --------
    >>> float(as_rng(None).random()) == float(as_rng(None).random()) == float(as_rng(0).random())
    True
    >>> as_rng("x")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: rng: expected a numpy.random.Generator, an integer seed ...
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng(DEFAULT_SEED)
    if is_int(rng) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise InputError(
        f"{name}: expected a numpy.random.Generator, an integer seed or None, got {rng!r}"
    )


def load_options(value, name="load_options") -> dict:
    """Check the options passed on to :func:`planargrasp.load`: a mapping of keywords (or None).

    Examples
    --------
    >>> load_options(None), load_options({"part": 0})
    ({}, {'part': 0})
    >>> load_options("x")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: load_options: expected a dict of planargrasp.load options, ...
    """
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise InputError(f"{name}: expected a dict of planargrasp.load options, got {value!r}")
    return dict(value)


def length(name, value, *, positive=False, infinite=False):
    """Check a length in the shape's units (``positive``: > 0; ``infinite``: inf allowed)."""
    ok = (
        not isinstance(value, bool)
        and isinstance(value, int | float | np.integer | np.floating)
        and not math.isnan(value)
        and (math.isfinite(value) or (infinite and value > 0))
        and (value > 0 if positive else value >= 0)
    )
    if not ok:
        what = "a positive" if positive else "a non-negative"
        raise InputError(f"{name}: expected {what} {'length' if not infinite else 'length or inf'}"
                         f" in the shape's units, got {value!r}")  # fmt: skip
    return float(value)


# --------------------------------------------------------------------------------------------
# shared defaults: written once, used by every stage (and by PlanParams)
# --------------------------------------------------------------------------------------------

#: Turning angle in degrees above which an outline vertex is a corner.
CORNER_ANGLE = 15.0

#: Default corner clearance, as a fraction of the part's size (its bounding-box diagonal).
CORNER_CLEARANCE_RTOL = 0.005

#: Default approach length of a finger, as a fraction of the part's size.
APPROACH_RTOL = 0.1


def angle(name, value) -> float:
    """Check an angle in degrees in ``[0, 180)``."""
    if not (is_real(value) and math.isfinite(value) and 0 <= value < 180):
        raise InputError(f"{name}: expected degrees in [0, 180), got {value!r}")
    return float(value)


def corner_clearance(shape, value, name="corner_clearance") -> float:
    """Return the corner clearance for ``shape``: ``value``, or the default share of its size."""
    if value is None:
        return CORNER_CLEARANCE_RTOL * shape.size
    if not (is_real(value) and math.isfinite(value) and value >= 0):
        raise InputError(f"{name}: expected a length >= 0, got {value!r}")
    return float(value)


def approach_length(shape, value, name="approach_length") -> float:
    """Return the finger's approach length for ``shape``: ``value``, or the default share."""
    if value is None:
        return APPROACH_RTOL * shape.size
    if not (is_real(value) and math.isfinite(value) and value > 0):
        raise InputError(f"{name}: expected a positive length, got {value!r}")
    return float(value)


def torque_frame(shape, center, torque_scale, *, validate=True):
    """Return ``(c (2,), rho)``: the torque reference point and scale (defaults: the shape's).

    The defaults are the area centroid and the largest centroid-to-outline distance, so that
    margins do not change when a part is scaled; without a shape, ``(0, 0)`` and 1.
    ``validate=False`` trusts given values (a validated carrier's).
    """
    if center is None:
        c = np.zeros(2) if shape is None else np.asarray(shape.centroid, dtype=float)
    else:
        c = as_center(center) if validate else np.asarray(center, dtype=float)
    if torque_scale is None:
        rho = 1.0 if shape is None else float(shape.radius)
    else:
        rho = as_scale(torque_scale) if validate else float(torque_scale)
    return c, rho
