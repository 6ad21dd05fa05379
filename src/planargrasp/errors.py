"""The planargrasp exception hierarchy: one base class, ValueError where natural."""

from __future__ import annotations

__all__ = [
    "SearchInterrupted",
    "PlanarGraspError",
    "InputError",
    "ShapeLoadError",
    "UnknownFormatError",
    "GeometryError",
    "NoRegionError",
    "SelfIntersectionError",
    "MultiplePartsError",
    "DatabaseError",
    "SchemaVersionError",
    "BuildError",
    "KernelError",
    "PlanarGraspWarning",
]


class PlanarGraspError(Exception):
    """Base class of every error planargrasp raises on purpose."""


class InputError(PlanarGraspError, ValueError):
    """An argument has the wrong shape, type or value (a caller error)."""


class ShapeLoadError(PlanarGraspError, ValueError):
    """A shape source cannot be read: missing, unreadable, empty or malformed file.

    Parameters
    ----------
    source : str
        The file (or a short description of the source) that failed.
    problem : str
        What is wrong with it, in words a user can act on.
    """

    def __init__(self, source, problem):
        self.source = str(source)
        self.problem = str(problem)
        super().__init__(f"{self.source}: {self.problem}")


class UnknownFormatError(ShapeLoadError):
    """The file's format is not one planargrasp reads."""


class GeometryError(ShapeLoadError):
    """The source was read but its geometry is not a usable part outline."""


class NoRegionError(GeometryError):
    """No closed region of positive area (open lines only, or zero area)."""


class SelfIntersectionError(GeometryError):
    """The outline crosses itself; ``repair=True`` fixes it with ``make_valid``."""


class MultiplePartsError(GeometryError):
    """Several disjoint parts where one is needed; ``part=`` selects one."""


class DatabaseError(PlanarGraspError):
    """A grasp database cannot be opened, read or written, or a query has no answer."""


class SchemaVersionError(DatabaseError):
    """The database file has a schema version this planargrasp cannot read or migrate."""


class BuildError(DatabaseError):
    """A build finished but some parts failed (their errors are recorded in the database)."""


class SearchInterrupted(KeyboardInterrupt):
    """Ctrl-C during a grasp search: ``plan`` holds the best grasps found so far.

    A ``KeyboardInterrupt``, so code that does not expect it still stops; ``plan.stats.partial``
    is True and its notes say how much was searched.
    """

    def __init__(self, plan):
        super().__init__("grasp search interrupted")
        self.plan = plan


class PlanarGraspWarning(UserWarning):
    """Something was changed or dropped on the way in, and the user should know (Z dropped)."""


class KernelError(PlanarGraspError):
    """``PLANARGRASP_KERNEL`` names a kernel that is unknown or not installed."""
