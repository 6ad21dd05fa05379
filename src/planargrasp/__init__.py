"""planargrasp: exact force-closure grasp synthesis for 2D part outlines."""

from planargrasp import errors

__version__ = "0.1.0"

__all__ = ["errors", "__version__"]
