"""Small immutable containers shared by the data carriers: read-only arrays, frozen maps."""

from collections.abc import Mapping

import numpy as np


def readonly(a, dtype=None, *, copy=True) -> np.ndarray:
    """Return a read-only copy of ``a`` (as ``dtype`` if given), for frozen dataclasses.

    ``copy=False`` freezes ``a`` itself when it already has the dtype: only for arrays the
    caller has just made and holds no other reference to.
    """
    out = np.array(a, dtype=dtype, copy=True) if copy else np.asarray(a, dtype=dtype)
    out.setflags(write=False)
    return out


class FrozenMap(Mapping):
    """An immutable, picklable, hashable mapping (for tables held by frozen dataclasses).

    Examples
    --------
    >>> m = FrozenMap({"a": 1})
    >>> m["a"], dict(m)
    (1, {'a': 1})
    >>> m["b"] = 2
    Traceback (most recent call last):
    ...
    TypeError: 'FrozenMap' object does not support item assignment
    """

    __slots__ = ("_items",)

    def __init__(self, items=()):
        object.__setattr__(self, "_items", dict(items))

    def __getitem__(self, key):
        return self._items[key]

    def __iter__(self):
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._items.items())))

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMap is immutable")

    def __reduce__(self):
        return (FrozenMap, (self._items,))

    def __repr__(self) -> str:
        return f"FrozenMap({self._items!r})"
