"""The gripper models as data: round fingertips and a parallel jaw, and their JSON form."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from planargrasp._checks import length
from planargrasp.errors import InputError


@dataclass(frozen=True)
class Fingertips:
    """``m`` round fingertips (``m`` is the plan's ``fingers``), each pushing along its normal.

    Parameters
    ----------
    radius : float
        Fingertip radius ``r > 0`` (shape units). The fingertip touching at ``p`` with inward
        normal ``n`` is the disk of radius ``r`` centred at ``p - r n``.
    min_spacing : float, default 0
        Least distance between two fingertip centres; fingertips never overlap, so the
        distance used is ``max(2 r, min_spacing)``.
    max_span : float, default inf
        Largest distance between two fingertip centres (the hand's reach).
    max_force : float, optional
        Each finger's largest normal force (N), for task loads (:mod:`planargrasp.tasks`).

    Examples
    --------
    >>> Fingertips(2.0, max_span=50).to_json()
    {'type': 'fingertips', 'radius': 2.0, 'min_spacing': 0.0, 'max_span': 50.0}
    >>> Fingertips(-1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: gripper.radius: expected a positive length ..., got -1
    """

    radius: float
    min_spacing: float = 0.0
    max_span: float = math.inf
    max_force: float | None = None

    kind: ClassVar[str] = "fingertips"

    def __post_init__(self):
        object.__setattr__(self, "max_force", _force(self.max_force))
        object.__setattr__(self, "radius", length("gripper.radius", self.radius, positive=True))
        object.__setattr__(self, "min_spacing", length("gripper.min_spacing", self.min_spacing))
        span = length("gripper.max_span", self.max_span, positive=True, infinite=True)
        object.__setattr__(self, "max_span", span)
        if span < self.spacing:
            raise InputError(
                f"gripper.max_span: {span:g} is less than the least spacing of two fingertips "
                f"({self.spacing:g} = max(2 radius, min_spacing)): no grasp could fit"
            )

    @property
    def spacing(self) -> float:
        """float : The least distance between two fingertip centres, ``max(2 r, min_spacing)``."""
        return max(2.0 * self.radius, self.min_spacing)

    def describe(self, units: str | None = None) -> str:
        """Return the hand in words, for tables and reports.

        Parameters
        ----------
        units : str, optional
            The part's length unit, written after every length.

        Examples
        --------
        >>> Fingertips(5.0, max_span=80.0).describe("mm")
        'fingertips of radius 5 mm, span at most 80 mm'
        """
        u = f" {units}" if units else ""
        out = [f"fingertips of radius {self.radius:g}{u}"]
        if self.min_spacing > 2 * self.radius:
            out.append(f"centres at least {self.min_spacing:g}{u} apart")
        if math.isfinite(self.max_span):
            out.append(f"span at most {self.max_span:g}{u}")
        if self.max_force is not None:
            out.append(f"at most {self.max_force:g} N per finger")
        return ", ".join(out)

    def to_json(self) -> dict[str, Any]:
        """Return the JSON form (``max_span`` ``inf`` is written as ``None``)."""
        return {
            "type": self.kind,
            "radius": self.radius,
            "min_spacing": self.min_spacing,
            "max_span": None if math.isinf(self.max_span) else self.max_span,
        } | _force_json(self.max_force)


@dataclass(frozen=True)
class ParallelJaw:
    """Two parallel jaws closing along an axis, with flat pads.

    Parameters
    ----------
    max_opening : float
        Widest opening ``> 0`` (shape units): the part must fit between the jaws' faces.
    min_opening : float, default 0
        Narrowest opening the jaws can close to.
    pad_width : float, default 0
        Width of each jaw's flat face along the face (``0``: a knife edge, which touches the
        part at a point). A pad lying on a straight edge is a line contact, whose wrench cone
        is exactly that of two point contacts at the ends of the contact segment.
    finger_thickness : float, default 0
        Extent of each jaw behind its face, along the closing axis (drawn, and swept when the
        jaws close; see :mod:`planargrasp.jaw`).
    max_force : float, optional
        The squeeze force of each pad at most (N), for task loads (:mod:`planargrasp.tasks`).
    internal : bool, default False
        Internal grasps: the jaws come down into a hole, slot or notch at
        :attr:`descent_opening` and open outwards until their faces touch its walls (the faces
        then face away from each other). Otherwise (external grasps) the jaws come down
        ``max_opening`` apart wherever both open jaws are clear of the part (outside it, or in
        a notch, slot or hole) and close until they touch.

    Examples
    --------
    >>> ParallelJaw(80, pad_width=10).to_json()["type"]
    'parallel_jaw'
    >>> ParallelJaw(80, min_opening=90)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planargrasp.errors.InputError: gripper.min_opening: 90 is more than max_opening 80
    """

    max_opening: float
    min_opening: float = 0.0
    pad_width: float = 0.0
    finger_thickness: float = 0.0
    max_force: float | None = None
    internal: bool = False

    kind: ClassVar[str] = "parallel_jaw"

    def __post_init__(self):
        object.__setattr__(self, "max_force", _force(self.max_force))
        top = length("gripper.max_opening", self.max_opening, positive=True)
        object.__setattr__(self, "max_opening", top)
        for name in ("min_opening", "pad_width", "finger_thickness"):
            object.__setattr__(self, name, length(f"gripper.{name}", getattr(self, name)))
        if self.min_opening > top:
            raise InputError(
                f"gripper.min_opening: {self.min_opening:g} is more than max_opening {top:g}"
            )
        if not isinstance(self.internal, bool):
            raise InputError(f"gripper.internal: expected true or false, got {self.internal!r}")
        if self.internal and self.descent_opening > top:
            raise InputError(
                f"gripper.internal: the closed jaws are {self.descent_opening:g} wide "
                f"(max(min_opening, 2 finger_thickness)), more than max_opening {top:g}"
            )

    @property
    def descent_opening(self) -> float:
        """float : The opening the jaws come down at.

        ``max_opening`` for external grasps; for internal ones the closed jaws' width
        ``max(min_opening, 2 finger_thickness)`` (the two fingers back to back).
        """
        if self.internal:
            return max(self.min_opening, 2.0 * self.finger_thickness)
        return self.max_opening

    def describe(self, units: str | None = None) -> str:
        """Return the hand in words, for tables and reports.

        Parameters
        ----------
        units : str, optional
            The part's length unit, written after every length.

        Examples
        --------
        >>> ParallelJaw(80.0, pad_width=10.0, finger_thickness=2.0).describe("mm")
        'parallel jaw opening up to 80 mm, pads 10 mm wide, fingers 2 mm thick'
        >>> ParallelJaw(20.0, min_opening=4.0, internal=True).describe()
        'parallel jaw opening 4 to 20 (internal: opens inside a gap), knife-edge pads'
        """
        u = f" {units}" if units else ""
        span = (f"{self.min_opening:g} to {self.max_opening:g}{u}" if self.min_opening > 0
                else f"up to {self.max_opening:g}{u}")  # fmt: skip
        out = [f"parallel jaw opening {span}" + (" (internal: opens inside a gap)"
                                                  if self.internal else "")]  # fmt: skip
        out.append(f"pads {self.pad_width:g}{u} wide" if self.pad_width > 0 else "knife-edge pads")
        if self.finger_thickness > 0:
            out.append(f"fingers {self.finger_thickness:g}{u} thick")
        if self.max_force is not None:
            out.append(f"at most {self.max_force:g} N per jaw")
        return ", ".join(out)

    def to_json(self) -> dict[str, Any]:
        """Return the JSON form."""
        return (
            {
                "type": self.kind,
                "max_opening": self.max_opening,
                "min_opening": self.min_opening,
                "pad_width": self.pad_width,
                "finger_thickness": self.finger_thickness,
            }
            | _force_json(self.max_force)
            | ({"internal": True} if self.internal else {})
        )


def _force(value):
    """Check a force limit (N > 0, or None)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and value > 0):  # fmt: skip
        raise InputError(f"gripper.max_force: expected a force in N > 0, got {value!r}")
    return float(value)


def _force_json(value):
    """``{"max_force": F}`` when a limit is set (older records, without one, keep their form)."""
    return {} if value is None else {"max_force": value}


Gripper = Fingertips | ParallelJaw

_FIELDS = {
    "fingertips": ("radius", "min_spacing", "max_span", "max_force"),
    "parallel_jaw": (
        "max_opening",
        "min_opening",
        "pad_width",
        "finger_thickness",
        "max_force",
        "internal",
    ),
}
_CLASSES = {"fingertips": Fingertips, "parallel_jaw": ParallelJaw}


def gripper_from_json(data, *, where: str = "gripper") -> Gripper:
    """Build a gripper from its JSON form (a dict, or JSON text).

    Parameters
    ----------
    data : dict or str
        ``{"type": "fingertips", "radius": ..., "min_spacing": ..., "max_span": ...}`` or
        ``{"type": "parallel_jaw", "max_opening": ..., "min_opening": ..., "pad_width": ...,
        "finger_thickness": ..., "internal": false}``; ``type`` may be left out.
    where : str
        What to name in error messages (a file name, say).

    Raises
    ------
    InputError
        Unknown type or field, a missing radius, or a value of the wrong type or sign; the
        message names the field.
    """
    if isinstance(data, str):
        try:
            data = json.loads(data)
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{where}: expected a JSON object, got {type(data).__name__}")
    values = dict(data)
    kind = values.pop("type", "parallel_jaw" if "max_opening" in values else "fingertips")
    if kind not in _FIELDS:
        raise InputError(
            f"{where}: unknown gripper type {kind!r}; expected 'fingertips' or 'parallel_jaw'"
        )
    unknown = sorted(set(values) - set(_FIELDS[kind]))
    if unknown:
        raise InputError(
            f"{where}: unknown field(s) {', '.join(unknown)} for a {kind} gripper; expected "
            f"{', '.join(_FIELDS[kind])}"
        )
    need = _FIELDS[kind][0]
    if need not in values:
        raise InputError(f"{where}: a {kind} gripper needs {need!r}")
    if values.get("max_span", 0) is None:
        values["max_span"] = math.inf
    try:
        return _CLASSES[kind](**values)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def load_gripper(path) -> Gripper:
    """Read a gripper from a JSON file (the form the grippers' ``to_json`` writes).

    Raises
    ------
    InputError
        The file cannot be read, or holds no valid gripper (the message names the file).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such gripper file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read the gripper file ({exc})") from None
    return gripper_from_json(text, where=str(p))
