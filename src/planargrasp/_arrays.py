"""Small array helpers shared by the data carriers (numpy only)."""

import numpy as np


def readonly(a, dtype=None, *, copy=True) -> np.ndarray:
    """Return a read-only copy of ``a`` (as ``dtype`` if given), for frozen dataclasses.

    ``copy=False`` freezes ``a`` itself when it already has the dtype: only for arrays the
    caller has just made and holds no other reference to.
    """
    out = np.array(a, dtype=dtype, copy=True) if copy else np.asarray(a, dtype=dtype)
    out.setflags(write=False)
    return out
