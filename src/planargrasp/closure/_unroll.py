"""The unrolled compiled filters for m = 2 and 3, generated as source and compiled by numba.

The source is compiled under this file's name, so that numba's cache (``cache=True``) keys it
to this file and a change here recompiles. Each kernel ``batch_states_<m>`` is
:func:`planargrasp.closure._numba.batch_states` for one ``m`` with every loop unrolled (and
``indexed_states_<m>`` likewise for :func:`~planargrasp.closure._numba.indexed_states`): the
wrenches, cross products and determinants are scalars, and slot ``s`` (a pair of wrenches)
is bit ``s`` of three integers (a positive sign seen, a negative one, an unknown one), each
determinant setting the bits of its three slots through constant masks. Branch-free; the
operations of every value are those of the numpy path, in the same order.
"""

from __future__ import annotations

import functools
from itertools import combinations

#: The finger counts with an unrolled kernel. Any ``m <= 5`` would do (``C(2 m, 2) <= 63``
#: slots fit one int64), but LLVM takes over a minute to compile the straight-line code of
#: m = 4 (56 determinants): larger m use the looped kernels of ``_numba``.
UNROLLED = (2, 3)

_HEAD = """import numpy as np
from numba import njit

from planargrasp.closure._wrenches import _SAFE_HI, _SAFE_LO, DET_RTOL
"""


def _wrench_lines(m):
    """Source lines of the wrenches and magnitudes of grasp ``g`` (``_grasp_wrenches``)."""
    out = ["x0 = p[g, 0, 0]", "y0 = p[g, 0, 1]", "rho = 0.0"]
    for q in range(m):
        out += [f"rx{q} = p[g, {q}, 0] - x0", f"ry{q} = p[g, {q}, 1] - y0"]
        out += [f"rho = max(rho, abs(rx{q}), abs(ry{q}))"]
    out += ["if not (rho >= _SAFE_LO and rho <= _SAFE_HI):", "    rho = 1.0"]
    for q in range(m):
        a, b = 2 * q, 2 * q + 1
        out += [
            f"nx = n[g, {q}, 0]",
            f"ny = n[g, {q}, 1]",
            "tx = -ny",
            "ty = nx",
            f"w{a}x = nx + muv * tx",
            f"w{a}y = ny + muv * ty",
            f"w{b}x = nx - muv * tx",
            f"w{b}y = ny - muv * ty",
            f"w{a}t = (rx{q} * w{a}y - ry{q} * w{a}x) / rho",
            f"w{b}t = (rx{q} * w{b}y - ry{q} * w{b}x) / rho",
            "anx = abs(nx)",
            "any_ = abs(ny)",
            "fxa = anx + muv * any_",
            "fya = any_ + muv * anx",
            f"tm = (abs(rx{q}) * fya + abs(ry{q}) * fxa) / rho",
            "mg = fxa if fxa >= fya else fya",
            "if tm > mg or tm != tm:",
            "    mg = tm",
            f"m{q} = mg if (mg >= _SAFE_LO and mg <= _SAFE_HI) else inf",
        ]
    return out


def _det_lines(m):
    """Source lines of the determinant signs, recorded in the slot masks ``sp, sn, su``."""
    nw = 2 * m
    slot = {ab: n for n, ab in enumerate(combinations(range(nw), 2))}
    out = ["sp = 0", "sn = 0", "su = 0", "free = -sliding"]
    for i, j in combinations(range(m), 2):
        out.append(f"r{i}{j} = DET_RTOL * m{i} * m{j}")
    for a, b in combinations(range(nw), 2):
        out += [
            f"u0 = w{a}y * w{b}t - w{a}t * w{b}y",
            f"u1 = w{a}t * w{b}x - w{a}x * w{b}t",
            f"u2 = w{a}x * w{b}y - w{a}y * w{b}x",
        ]
        for c in range(b + 1, nw):
            ca, cb, cc = a // 2, b // 2, c // 2
            if ca == cb:
                tol = f"r{ca}{cc} * m{ca}"
            elif cb == cc:
                tol = f"r{ca}{cb} * m{cb}"
            else:
                tol = f"r{ca}{cb} * m{cc}"
            # seen as +d by slots (a, b) and (b, c), as -d by (a, c)
            same = (1 << slot[(a, b)]) | (1 << slot[(b, c)])
            swap = 1 << slot[(a, c)]
            unknown = "~(hi | lo)" if ca != cb and cb != cc else "~(hi | lo) & free"
            out += _sign_lines(f"u0 * w{c}x + u1 * w{c}y + u2 * w{c}t", tol, same, swap, unknown)
    return out


def _slot_lines():
    """Source lines of the slot tests and the state (see ``_slots_state``)."""
    return [
        "bad = (sp ^ sn) & ~su",
        "opn = su & ~(sp & sn)",
        "out[g] = 0 if bad else (2 if opn else (1 if (sp | sn) else 0))",
    ]


def _kernel_source(m):
    body = ["muv = mu[g]", "sliding = int(muv != 0.0)"]
    body += _wrench_lines(m) + _det_lines(m) + _slot_lines()
    lines = [
        "",
        "",
        "@njit(cache=True, nogil=True)",
        f"def batch_states_{m}(p, n, mu, out):",
        f'    """Filter states of grasps ``p, n (K, {m}, 2)``, ``mu (K,)`` into ``out``."""',
        "    inf = float('inf')",
        "    for g in range(p.shape[0]):",
    ]
    return "\n".join(lines + ["        " + s for s in body]) + "\n"


def _sign_lines(d, tol, same, swap, unknown="~(hi | lo)"):
    """Source lines recording the sign of ``d`` against ``tol`` in the slot masks."""
    return [
        f"d = {d}",
        f"tol = {tol}",
        "hi = -int(d > tol)",
        "lo = -int(d < -tol)",
        f"sp |= (hi & {same:#x}) | (lo & {swap:#x})",
        f"sn |= (lo & {same:#x}) | (hi & {swap:#x})",
        f"su |= {unknown} & {same | swap:#x}",
    ]


def _indexed_source(m):
    """Source of ``indexed_states_<m>`` (:func:`planargrasp.closure._numba.indexed_states`)."""
    nw = 2 * m
    slot = {ab: n for n, ab in enumerate(combinations(range(nw), 2))}
    body = ["sp = 0", "sn = 0", "su = 0"]
    body += [f"i{q} = idx[g, {q}]" for q in range(m)]
    for p, q in combinations(range(m), 2):
        body += [f"ij{p}{q} = i{p} * nn + i{q}", f"c = np.int64(pair_code[ij{p}{q}])"]
        slots = [slot[(2 * p + a, 2 * q + b)] for a in range(2) for b in range(2)]
        slots += [slot[(2 * p, 2 * p + 1)], slot[(2 * q, 2 * q + 1)]]
        for z, sl in enumerate(slots):
            body += [
                f"sp |= ((c >> {2 * z}) & 1) << {sl}",
                f"sn |= ((c >> {2 * z + 1}) & 1) << {sl}",
            ]
    for p, q, r in combinations(range(m), 3):
        for a in range(2):
            for b in range(2):
                o = 3 * (2 * a + b)
                body += [f"u{k} = pair_rows[ij{p}{q}, {o + k}]" for k in range(3)]
                for c in range(2):
                    wa, wb, wc = 2 * p + a, 2 * q + b, 2 * r + c
                    same = (1 << slot[(wa, wb)]) | (1 << slot[(wb, wc)])
                    swap = 1 << slot[(wa, wc)]
                    e = 3 * c
                    d = (f"u0 * wrench[{e}, i{r}] + u1 * wrench[{e + 1}, i{r}]"
                         f" + u2 * wrench[{e + 2}, i{r}]")  # fmt: skip
                    body += _sign_lines(d, f"pair_tol[ij{p}{q}] * wrench[6, i{r}]", same, swap)
    body += _slot_lines()
    lines = [
        "",
        "",
        "@njit(cache=True, nogil=True)",
        f"def indexed_states_{m}(idx, nn, pair_code, pair_rows, pair_tol, wrench, out):",
        f'    """Filter states of the candidates ``idx (K, {m})`` (``pair_rows = pair_u.T``)."""',
        "    for g in range(idx.shape[0]):",
    ]
    return "\n".join(lines + ["        " + x for x in body]) + "\n"


def source(kind: str, m: int) -> str:
    """Return the source text of the unrolled kernel ``<kind>_states_<m>`` (or ``eps_l1_<m>``)."""
    if kind in ("eps_l1", "eps_linf"):
        return "import math\n" + _HEAD + (_l1_source(m) if kind == "eps_l1" else _linf_source(m))
    return _HEAD + (_kernel_source(m) if kind == "batch" else _indexed_source(m))


@functools.cache
def unrolled(kind: str, m: int):
    """Return the compiled kernel ``<kind>_states_<m>``, or ``<kind>_<m>`` for the margins.

    ``kind``: batch, indexed (filter states), eps_l1 or eps_linf (raw margins). Imports
    numba; numba compiles it on its first call, or loads it from its cache.
    """
    space = {"__name__": __name__}
    exec(compile(source(kind, m), __file__, "exec"), space)  # noqa: S102 - generated here
    return space[f"{kind}_{m}" if kind.startswith("eps_") else f"{kind}_states_{m}"]


#: The finger counts with unrolled margin kernels (L1: 4 and 20 planes; L-infinity: 11 and
#: 30 candidate normals).
UNROLLED_MARGINS = (2, 3)


def _l1_source(m):
    """Source of ``eps_l1_<m>``: the L1 margins of ``_numba_margin.eps_l1``, unrolled.

    Every plane through three of the ``2 m`` edge wrenches, with the operations of
    ``_numba_margin._plane`` and of the block loops of ``eps_l1`` in the same order (so every
    plane value is bit for bit the numpy path's); the least value over the planes is taken
    with plain comparisons, as the block loops do. A grasp outside ``BOUNDED`` is marked in
    ``redo`` for the scalar loops (``_numba_margin.redo_l1``).
    """
    nw = 2 * m
    body = [f"w{e}_{x} = w[{3 * e + x}, g]" for e in range(nw) for x in range(3)]
    body += _bounded_lines([f"w{e}_{x}" for e in range(nw) for x in range(3)])
    body.append("best = inf")
    for a, b, c in combinations(range(nw), 3):
        body += [
            f"e10 = w{b}_0 - w{a}_0",
            f"e11 = w{b}_1 - w{a}_1",
            f"e12 = w{b}_2 - w{a}_2",
            f"e20 = w{c}_0 - w{a}_0",
            f"e21 = w{c}_1 - w{a}_1",
            f"e22 = w{c}_2 - w{a}_2",
            "u0 = e11 * e22 - e12 * e21",
            "u1 = e12 * e20 - e10 * e22",
            "u2 = e10 * e21 - e11 * e20",
            f"side = u0 * w{a}_0 + u1 * w{a}_1 + u2 * w{a}_2",
            "sg = math.copysign(1.0, side)",
            "nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)",
            "scale = (abs(e10) + abs(e11) + abs(e12)) * (abs(e20) + abs(e21) + abs(e22))",
            f"scale = scale * (abs(w{a}_0) + abs(w{a}_1) + abs(w{a}_2))",
            "s0 = u0 * sg",
            "s1 = u1 * sg",
            "s2 = u2 * sg",
            "mx = s0 * w0_0 + s1 * w0_1 + s2 * w0_2",
            "mn = mx",
        ]
        for x in range(1, nw):
            body += [
                f"d = s0 * w{x}_0 + s1 * w{x}_1 + s2 * w{x}_2",
                "mx = d if d > mx else mx",
                "mn = d if d < mn else mn",
            ]
        body += [
            "v = mx / nu",
            "vn = -mn / nu",
            "v = vn if (abs(side) <= orient_rtol * scale and vn < v) else v",
            "v = v if nu > 0 else inf",
            "best = v if v < best else best",
        ]
    return _margin_kernel(f"eps_l1_{m}(w, orient_rtol, least, bound, out, redo)", "L1", m, body)


def _bounded_lines(names):
    """Source lines of ``ok``: every wrench component within ``bound`` (NaN: not)."""
    return ["ok = True"] + [f"ok = ok & (abs({v}) <= bound)" for v in names]


def _margin_kernel(signature, norm, m, body):
    """Source of a margin kernel: ``body`` per grasp ``g``, then its margin stored.

    The margin is ``_positive``'s (``least`` below it, and for inf or NaN); a grasp outside
    ``bound`` is marked in ``redo`` instead.
    """
    body = body + [
        "good = ok & (best > least) & (best < inf)",
        "out[g] = best if good else least",
        "redo[g] = not ok",
    ]
    lines = [
        "",
        "",
        "@njit(cache=True, nogil=True, error_model='numpy')",
        f"def {signature}:",
        f'    """{norm} margins of the grasps with wrenches ``w ({6 * m}, K)`` into ``out``."""',
        "    inf = np.inf",
        "    for g in range(w.shape[1]):",
    ]
    return "\n".join(lines + ["        " + x for x in body]) + "\n"


def _linf_source(m):
    """Source of ``eps_linf_<m>``: the L-infinity margins of ``_numba_margin.eps_linf``.

    The candidate normals of ``_kernel._linf_normals`` in their order, and for each the sums
    over the contacts in contact order, with the operations of the block loops of
    ``eps_linf``: every normal's value is the numpy path's bit for bit. A grasp outside
    ``BOUNDED`` is marked in ``redo`` for the scalar loops (``_numba_margin.redo_linf``).
    """
    body = []
    for q in range(m):
        for x in range(3):
            body += [
                f"a{q}_{x} = w[{6 * q + x}, g]",
                f"b{q}_{x} = w[{6 * q + 3 + x}, g]",
                f"c{q}_{x} = b{q}_{x} - a{q}_{x}",
            ]
    body += _bounded_lines([f"{e}{q}_{x}" for q in range(m) for e in "ab" for x in range(3)])
    edge = "abc"
    pairs = [(f"a{q}", f"b{q}") for q in range(m)]
    for p, q in combinations(range(m), 2):
        pairs += [(f"{edge[i]}{p}", f"{edge[j]}{q}") for i in range(3) for j in range(3)]
    body.append("best = inf")
    for u, v in pairs:
        body += [
            f"u0 = {u}_1 * {v}_2 - {u}_2 * {v}_1",
            f"u1 = {u}_2 * {v}_0 - {u}_0 * {v}_2",
            f"u2 = {u}_0 * {v}_1 - {u}_1 * {v}_0",
            "nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)",
            "hp = 0.0",
            "hn = 0.0",
        ]
        for q in range(m):
            body += [
                f"d1 = u0 * a{q}_0 + u1 * a{q}_1 + u2 * a{q}_2",
                f"d2 = u0 * b{q}_0 + u1 * b{q}_1 + u2 * b{q}_2",
                "d = d1 if d1 > d2 else d2",
                "hp += d if d > 0.0 else 0.0",
                "d = -d1 if -d1 > -d2 else -d2",
                "hn += d if d > 0.0 else 0.0",
            ]
        body += [
            "v = (hp if hp < hn else hn) / nu",
            "v = v if nu > 0 else inf",
            "best = v if v < best else best",
        ]
    return _margin_kernel(f"eps_linf_{m}(w, least, bound, out, redo)", "L-infinity", m, body)
