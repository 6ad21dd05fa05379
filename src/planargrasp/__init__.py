"""planargrasp: exact force-closure grasp synthesis for 2D part outlines.

The pipeline, one module per stage: :mod:`~planargrasp.shape` (load, validate) ->
:mod:`~planargrasp.contacts` (sample points and inward normals) -> closure (exact test,
margins) -> search and ranking -> plots, reports and databases.
"""

from planargrasp import errors
from planargrasp.contacts import Contacts, boundary_distance, sample_contacts
from planargrasp.errors import PlanarGraspError
from planargrasp.shape import Shape, load

__version__ = "0.1.0"

__all__ = [
    "Contacts",
    "PlanarGraspError",
    "Shape",
    "__version__",
    "boundary_distance",
    "errors",
    "load",
    "sample_contacts",
]
