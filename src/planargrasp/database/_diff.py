"""``db diff``: the parts and parameter sets whose stored top grasps differ between databases."""

from __future__ import annotations

import numpy as np

from planargrasp import _records
from planargrasp.database._query import describe


def _index(db) -> dict[tuple[str, str], tuple[dict, int, object]]:
    """``{(part key, params JSON): (part, paramset_id, params)}`` of a database's results."""
    return {
        (part["key"], _records.dumps(params.to_json())): (part, psid, params)
        for part, psid, params in db.results()
    }


def _close(x, y, rtol: float) -> bool:
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.shape != y.shape:
        return False
    scale = max(float(np.max(np.abs(np.r_[x.ravel(), y.ravel()]), initial=0.0)), 1e-300)
    both_inf = np.isinf(x) & np.isinf(y) & (np.sign(x) == np.sign(y))
    ok = both_inf | (np.abs(x - y) <= rtol * scale) | (np.isnan(x) & np.isnan(y))
    return bool(np.all(ok))


def _difference(ga, gb, rtol: float) -> str | None:
    """Return how two stored top grasp lists differ (the first rank and field), or None."""
    if len(ga) != len(gb):
        return f"{len(ga)} vs {len(gb)} grasps"
    for k in range(len(ga)):
        if not np.array_equal(ga.indices[k], gb.indices[k]):
            return f"rank {k + 1}: contacts {ga.indices[k].tolist()} vs {gb.indices[k].tolist()}"
        if bool(ga.force_closure[k]) != bool(gb.force_closure[k]):
            return (
                f"rank {k + 1}: force closure {bool(ga.force_closure[k])} vs "
                f"{bool(gb.force_closure[k])}"
            )
        for name in ("points", "normals", *_records.MARGINS):
            a, b = getattr(ga, name)[k], getattr(gb, name)[k]
            if not _close(a, b, rtol):
                shown = f"{float(a):.6g} vs {float(b):.6g}" if np.ndim(a) == 0 else "differ"
                return f"rank {k + 1}: {name} {shown}"
    return None


def diff(a, b, *, rtol: float = 1e-9) -> list[dict]:
    """Return the (part, parameter set) results whose top grasps differ between two databases.

    Parameters
    ----------
    a, b : GraspDatabase
        The two databases (opened, e.g. read-only).
    rtol : float, default 1e-9
        Relative tolerance of points, normals and margins (of the largest magnitude of the
        compared values); contact indices and verdicts must be equal.

    Returns
    -------
    list of dict
        ``part``, ``key``, ``params`` (the parameter set's options as text), ``fingers``,
        ``mu`` and ``status``: ``"differ"`` (with ``detail``, the first difference),
        ``"only in A"`` or ``"only in B"``; ordered by part name, key and options. Parts are
        matched by content key, parameter sets by every option (not the planargrasp version).
    """
    ia, ib = _index(a), _index(b)
    out = []
    for key in sorted(set(ia) | set(ib)):
        part, psid, params = ia.get(key) or ib[key]
        row = {"part": part["name"], "key": part["key"], "params": describe(params),
               "fingers": params.fingers, "mu": params.mu}  # fmt: skip
        if key not in ib:
            out.append({**row, "status": "only in A", "detail": None})
        elif key not in ia:
            out.append({**row, "status": "only in B", "detail": None})
        else:
            ga = a.stored(part, psid).grasps
            pb, qb, _ = ib[key]
            detail = _difference(ga, b.stored(pb, qb).grasps, rtol)
            if detail is not None:
                out.append({**row, "status": "differ", "detail": detail})
    out.sort(key=lambda r: (r["part"], r["key"], r["params"]))
    return out
