"""Small array helpers shared by the data carriers (numpy only)."""

import numpy as np


def readonly(a, dtype=None) -> np.ndarray:
    """Return a read-only copy of ``a`` (as ``dtype`` if given), for frozen dataclasses."""
    out = np.array(a, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out
