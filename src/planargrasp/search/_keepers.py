"""What a search keeps: the top sets and exact tallies of everything it was shown."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planargrasp import closure
from planargrasp.ranking import TIE_SLACK

#: Fixed bins of the epsilon histogram a search keeps (over ``[0, E]``, ``E`` the largest
#: primitive wrench norm, which bounds every epsilon).
HISTOGRAM_BINS = 200


def _slack(threshold: float) -> float:
    """Lower ``threshold`` by :data:`planargrasp.ranking.TIE_SLACK` of itself.

    The sets the ranking takes as tied with it (:func:`planargrasp.ranking.tie_key`) are kept.
    """
    return threshold - TIE_SLACK * abs(threshold)


class TopKeeper:
    """Keep every set that can still be among the ``want`` largest epsilon seen.

    Parameters
    ----------
    want : int
        How many of the best the caller needs.
    floor : float, default 0
        A threshold known in advance: the ``want``-th largest epsilon of the sets that will
        be shown is at least ``floor`` (a sample of them gave it), so sets below it are
        dropped at once.

    Notes
    -----
    ``threshold`` is the ``want``-th largest epsilon kept (or ``floor``), lowered by
    :data:`planargrasp.ranking.TIE_SLACK` of itself; every set shown with a smaller epsilon
    is dropped, every set with epsilon at least the final threshold is kept (ties at the
    boundary too, and the sets the ranking takes as tied with it at its 12 digits), so the
    top ``want`` by any order that sorts by epsilon first is exactly the top ``want`` of all
    the sets shown. Memory holds about ``2 want``
    sets plus one block.

    Examples
    --------
    >>> k = TopKeeper(2)
    >>> k.add(np.array([[0, 1], [0, 2], [1, 2]]), np.array([0.1, 0.3, 0.2]))
    >>> k.add(np.array([[2, 3]]), np.array([0.2]))
    >>> idx, eps = k.result()
    >>> idx.tolist(), eps.tolist()  # the best two and the tie at the boundary
    ([[0, 2], [1, 2], [2, 3]], [0.3, 0.2, 0.2])
    """

    def __init__(self, want: int, floor: float = 0.0):
        self.want = int(want)
        self.threshold = _slack(float(floor))
        self._idx: list[np.ndarray] = []
        self._eps: list[np.ndarray] = []
        self._held = 0
        self.dropped = False  # whether any set shown was dropped

    def add(self, idx: np.ndarray, eps: np.ndarray) -> None:
        """Show sets ``idx (K, m)`` with their epsilon ``(K,)``."""
        keep = eps >= self.threshold
        if not keep.all():
            self.dropped = True
            idx, eps = idx[keep], eps[keep]
        if not len(eps):
            return
        self._idx.append(idx)
        self._eps.append(eps)
        self._held += len(eps)
        if self._held > 2 * self.want + 1024:
            self._compact()

    def _compact(self):
        idx = np.concatenate(self._idx)
        eps = np.concatenate(self._eps)
        if len(eps) > self.want:
            kth = _slack(float(np.partition(eps, len(eps) - self.want)[len(eps) - self.want]))
            if kth > self.threshold:
                self.threshold = kth
            keep = eps >= self.threshold
            if not keep.all():
                self.dropped = True
                idx, eps = idx[keep], eps[keep]
        self._idx, self._eps, self._held = [idx], [eps], len(eps)

    @property
    def bound(self) -> float:
        """What a worker reports with its sets: its threshold."""
        return self.threshold

    def absorb(self, idx, eps, dropped: bool, bound: float) -> None:
        """Take in a worker's kept sets, its ``dropped`` flag and its :attr:`bound`."""
        self.dropped |= dropped
        self.threshold = max(self.threshold, bound)
        self.add(idx, eps)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the sets kept ``(F, m)`` and their epsilon ``(F,)`` (F >= want, or all)."""
        if not self._idx:
            return np.zeros((0, 0), np.int32), np.zeros(0)
        self._compact()
        return self._idx[0], self._eps[0]


class LeastFrictionKeeper:
    """Keep every set that can still be among the ``want`` of least friction (bounded memory).

    Parameters
    ----------
    table : ContactTable
        The search's table (its ``mu`` is where every set shown is force-closure).
    want : int

    Notes
    -----
    Force closure only grows with mu, so a set force-closure at ``level < mu`` needs less
    friction than ``level`` (strictly: closure is strict), and one that is not needs at least
    ``level``. When more than ``4 want`` sets are held, the keeper tries half its level with
    the exact kernel; if at least ``2 want`` of its sets pass, it keeps only those, and every
    set shown later must pass there too. Every set it drops needs at least its final level,
    every set below the level is kept, and at least ``want`` are (or it never dropped any):
    the ``want`` of least friction, ties included, are among those kept. ``threshold`` is
    unused (0); ``level`` is the current level.
    """

    threshold = 0.0

    def __init__(self, table, want: int):
        self.table = table
        self.want = int(want)
        self.level = float(table.mu)
        self._at = table  # the table at the current level
        self._idx: list[np.ndarray] = []
        self._held = 0
        self._limit = 4 * self.want + 4096  # held sets that start a compaction
        self.dropped = False

    def add(self, idx: np.ndarray, eps=None) -> None:
        """Show force-closure sets ``idx (K, m)`` (``eps`` is not used)."""
        if self._at is not self.table and len(idx):
            keep = closure.force_closure_indices(self._at, idx)
            if not keep.all():
                self.dropped = True
                idx = idx[keep]
        if not len(idx):
            return
        self._idx.append(idx)
        self._held += len(idx)
        if self._held > self._limit:
            self._compact()

    def _compact(self):
        held = np.concatenate(self._idx)
        for _ in range(30):
            if len(held) <= 2 * self.want:
                break
            trial = self.level / 2.0
            t = self.table
            at = closure.prepare(t.points, t.normals, trial, center=t.center,
                                 torque_scale=t.torque_scale, validate=False)  # fmt: skip
            ok = closure.force_closure_indices(at, held)
            if ok.sum() < 2 * self.want or ok.all():
                break  # too few would stay, or none would go (sets that need no friction)
            self.dropped = True
            held, self.level, self._at = held[ok], trial, at
        self._idx, self._held = [held], len(held)
        # sets that tie (many need no friction at all) cannot be dropped: wait for twice as many
        self._limit = max(4 * self.want + 4096, 2 * len(held))

    @property
    def bound(self) -> float:
        """What a worker reports with its sets: its level."""
        return self.level

    def absorb(self, idx, eps, dropped: bool, bound: float) -> None:
        """Take in a worker's kept sets (each needs less friction than its level ``bound``).

        A worker that dropped sets kept every set below its level, and at least ``2 want`` of
        them: this keeper may go down to that level.
        """
        self.dropped |= dropped
        if dropped and bound < self.level:
            t = self.table
            self.level = bound
            self._at = closure.prepare(t.points, t.normals, bound, center=t.center,
                                       torque_scale=t.torque_scale, validate=False)  # fmt: skip
        self.add(idx)

    def result(self) -> tuple[np.ndarray, None]:
        """Return the sets kept ``(F, m)`` (no epsilon: the caller scores the few it needs)."""
        if not self._idx:
            return np.zeros((0, 0), np.int32), None
        return np.concatenate(self._idx), None


def _mix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser: a bijection of uint64 that scatters nearby keys."""
    x = x.copy()
    x ^= x >> np.uint64(30)
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(27)
    x *= np.uint64(0x94D049BB133111EB)
    x ^= x >> np.uint64(31)
    return x


def set_keys(idx: np.ndarray, n: int) -> np.ndarray:
    """Return a uint64 key per contact set ``idx (K, m)`` of ``n`` contacts (mixed radix n).

    Distinct sets get distinct keys while ``n ** m < 2 ** 64`` (wrapping beyond: the keys
    only seed the sample's priorities).
    """
    key = np.zeros(len(idx), dtype=np.uint64)
    with np.errstate(over="ignore"):
        for q in range(idx.shape[1]):
            key = key * np.uint64(n) + idx[:, q].astype(np.uint64)
    return key


@dataclass
class Tally:
    """Exact counts over every force-closure set shown, and a seeded sample of them.

    Parameters
    ----------
    contacts : int
        N, the contacts the indices refer to.
    top : float
        Upper end of the epsilon bins (every epsilon lies in ``[0, top]``).
    sample : int
        Size of the uniform sample kept (0: none).
    seed : int
        The sample's seed.

    Attributes
    ----------
    counts : (HISTOGRAM_BINS,) int64
        Force-closure sets per epsilon bin (``edges``: ``HISTOGRAM_BINS + 1`` equal bins).
    usage : (N,) int64
        How many force-closure sets use each contact.
    total : int
        Force-closure sets counted.

    Notes
    -----
    Each set gets the priority ``mix(key(set) + seed)``; the sample is the ``sample`` sets of
    least priority (ties by key). That is a uniform sample without replacement, and the same
    sets whatever the order or the partition of the stream (workers merge their tallies).
    """

    contacts: int
    top: float
    sample: int = 0
    seed: int = 0

    def __post_init__(self):
        self.edges = np.linspace(0.0, self.top, HISTOGRAM_BINS + 1)
        self.counts = np.zeros(HISTOGRAM_BINS, dtype=np.int64)
        self.usage = np.zeros(self.contacts, dtype=np.int64)
        self.total = 0
        self._salt = np.uint64(int(self.seed) % (1 << 64))
        self._idx = None
        self._eps = np.zeros(0)
        self._pri = np.zeros(0, dtype=np.uint64)
        self._key = np.zeros(0, dtype=np.uint64)

    def add(self, idx: np.ndarray, eps: np.ndarray) -> None:
        """Count force-closure sets ``idx (K, m)`` with their epsilon ``(K,)``."""
        if not len(eps):
            return
        b = np.minimum((eps * (HISTOGRAM_BINS / self.top)).astype(np.int64), HISTOGRAM_BINS - 1)
        self.counts += np.bincount(b, minlength=HISTOGRAM_BINS)
        self.usage += np.bincount(idx.ravel(), minlength=self.contacts)
        self.total += len(eps)
        if self.sample:
            key = set_keys(idx, self.contacts)
            with np.errstate(over="ignore"):
                pri = _mix64(key + self._salt)
            self._keep(idx, eps, pri, key)

    def _keep(self, idx, eps, pri, key):
        if self._idx is None:
            self._idx = np.zeros((0, idx.shape[1]), np.int32)
        idx = np.concatenate([self._idx, idx])
        eps = np.concatenate([self._eps, eps])
        pri = np.concatenate([self._pri, pri])
        key = np.concatenate([self._key, key])
        if len(pri) > self.sample:
            order = np.lexsort((key, pri))[: self.sample]
            idx, eps, pri, key = idx[order], eps[order], pri[order], key[order]
        self._idx, self._eps, self._pri, self._key = idx, eps, pri, key

    def merge(self, other: Tally) -> None:
        """Add another tally (a worker's) to this one."""
        self.counts += other.counts
        self.usage += other.usage
        self.total += other.total
        if self.sample and other._idx is not None:
            self._keep(other._idx, other._eps, other._pri, other._key)

    def sampled(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the sample ``(S, m)`` in lexicographic order and its epsilon ``(S,)``."""
        if self._idx is None or not len(self._idx):
            return np.zeros((0, 0), np.int32), np.zeros(0)
        order = np.lexsort(self._idx.T[::-1])
        return self._idx[order], self._eps[order]
