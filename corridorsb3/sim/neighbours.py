"""Exact neighbour search: where the engine forms pairs of aircraft (and of aircraft and goals) without building
all of them.

Three kinds of pair work, each within one episode (or one recorded sample): episodes never see each other.

- Sensing (:func:`nearest_entities`): each aircraft's ``K`` nearest entities (the other active aircraft of its
  episode, then its goals) within the sensing radius, and its two nearest active aircraft at any distance.
- The reward's spacing terms (:func:`close_pairs`): every pair of counted aircraft within a radius.
- The metrics over recorded samples (:mod:`corridorsb3.sim.sample_pairs`).

Two builders give the same results, bit for bit (:data:`SEARCHES`; ``tests/sim/test_neighbours.py``):

- ``all-pairs``: dense ``(M, E)`` offsets, sorted row by row (what the engine always did); the fastest for small
  episodes, and the reference.
- ``kd-tree``: one :class:`scipy.spatial.cKDTree` over every episode (each shifted far from the others, see
  :class:`TreeIndex`) proposes candidates; each result is then recomputed with the all-pairs builder's own float
  expressions (``dx = x_j - x_i``, ``np.hypot``), so distances are the same bits, and ordered by ``(distance,
  index)``, which is what a stable ``argsort`` gives. A tree's own distance may differ from ``np.hypot`` by a few
  ulps, so a row is accepted only when every point the tree did not return is provably farther than the row's
  last kept neighbour (see :func:`knn_rows`); a row that is not (ties at the boundary: a spawn lattice, aircraft
  on top of each other) asks the tree for twice as many candidates, until it is, or until the tree has returned
  every point of its episode. Pairs within a radius are asked with the radius widened by the tree's error, so
  none is missed.

``auto`` takes the tree from :data:`KD_TREE_FROM` aircraft per episode on (between the sizes at which
``benchmarks/neighbour_search.py`` measured all pairs and the tree faster). :func:`~corridorsb3.sim.column_sum.column_sum` sums terms over a row's few neighbours with the bits of
numpy's sum over all its columns (the deconfliction layers' sums). All distances are in m.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

#: The values of :attr:`~corridorsb3.sim.config.ObservationConfig.neighbour_search`.
SEARCHES = ("auto", "all-pairs", "kd-tree")

#: ``auto`` searches with the k-d tree from this many aircraft per episode on, all pairs below: between the sizes at
#: which ``benchmarks/neighbour_search.py`` measured all pairs faster (50) and the tree faster (100) on
#: ``benchmarks/wide-approach.yaml`` (64 itself was not measured; there the two are within the machine's noise).
KD_TREE_FROM = 64

# A k-d tree's distance lies within a few ulps (a relative 1e-15) of np.hypot's for the same two points: both are
# a correctly rounded difference per axis, then a square root of a sum of squares, or hypot's own. So a point the
# tree ranks at distance t lies at a hypot distance of at least t * (1 - _REL) - a, and every pair within r has a
# tree distance of at most r * (1 + _REL) + a, where a covers the rounding of the coordinates the tree holds (each
# group shifted apart: see TreeIndex) and squares that underflow (below 1e-154 m). 1e-9 is a million times the
# relative error: it costs nothing but a re-query at a near-tie.
_REL = 1e-9
_ABS = 1e-100
# Candidates asked of the tree beyond the k wanted and the aircraft itself: one, so that the (k+1)-th other point's
# distance can show that nothing past the k-th was missed (ties, rare off a spawn lattice, are asked again).
_EXTRA = 1
# An entity index no row has (sorts after every real one).
_NONE = np.iinfo(np.int64).max


def resolve(search: str, n_agents: int) -> str:
    """The builder that ``search`` (one of :data:`SEARCHES`) means for episodes of ``n_agents`` aircraft.

    :raises ValueError: an unknown name.
    """
    if search == "auto":
        return "kd-tree" if n_agents >= KD_TREE_FROM else "all-pairs"
    if search not in SEARCHES:
        raise ValueError(f"unknown neighbour search {search!r}; valid: {', '.join(SEARCHES)}")
    return search


@dataclass(frozen=True)
class Nearest:
    """What :func:`nearest_entities` finds for each of ``M`` rows (aircraft), over the ``E = N + G`` entities of
    its episode (entity ``j < N`` is aircraft ``j`` of the episode, ``N + g`` is goal ``g``).

    :param order: ``(M, kk)`` int, ``kk = min(K, E)``: the entities of the node slots, nearest first, ties to the
        lower index: ``np.argsort(d, kind="stable")[:, :kk]`` of the row's distances ``d`` with ``inf`` for an
        entity not sensed (so slots past the sensed ones hold the lowest unsensed indices).
    :param valid: ``(M, kk)`` bool: the slot's entity is sensed (an active other aircraft, or a goal, within the
        sensing radius, inclusive). The valid slots come first.
    :param dx: ``(M, kk)`` x offset of the slot's entity from the aircraft, m (world frame), whatever its state.
    :param dy: ``(M, kk)`` y offset, m.
    :param dist: ``(M, kk)`` ``np.hypot(dx, dy)``, m.
    :param near: ``(M, k2)`` int, ``k2 = min(2, N - 1)``: the two nearest other active aircraft at any distance
        (ties to the lower index); where there are fewer, the lowest aircraft indices not already taken.
    :param near_ok: ``(M, k2)`` bool: ``near`` is such an aircraft (else filler).
    :param near_dx: ``(M, k2)`` its x offset, m; ``near_dy`` its y offset.
    """

    order: np.ndarray
    valid: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dist: np.ndarray
    near: np.ndarray
    near_ok: np.ndarray
    near_dx: np.ndarray
    near_dy: np.ndarray


def nearest_entities(pos: np.ndarray, active: np.ndarray, goals: np.ndarray, k: int, radius_m: float,
                     search: str = "auto") -> Nearest:
    """:class:`Nearest` of ``B`` equal, contiguous episodes.

    :param pos: ``(M, 2)`` m, ``M = B * N``; ``active`` ``(M,)`` bool (only active aircraft are sensed).
    :param goals: ``(B, G, 2)`` m, each episode's goals.
    :param k: K, the node slots; ``radius_m``: the sensing radius (an entity at exactly it is sensed).
    :param search: one of :data:`SEARCHES`.
    """
    b = goals.shape[0]
    n = pos.shape[0] // b
    if resolve(search, n) == "all-pairs":
        return _nearest_all_pairs(pos, active, goals, k, radius_m)
    return _nearest_kd_tree(pos, active, goals, k, radius_m)


@functools.lru_cache(maxsize=64)
def _eye(n: int, e: int) -> np.ndarray:
    """``(n, e)`` read-only: True where entity ``j`` is aircraft ``i`` itself."""
    out = np.eye(n, e, dtype=bool)
    out.flags.writeable = False
    return out


def dense_offsets(pos: np.ndarray, active: np.ndarray, goals: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The all-pairs geometry ``(dx, dy, dist, live)``, each ``(M, E)``: offsets of every entity of the row's
    episode from it (m), their ``np.hypot`` distance, and that distance with ``inf`` for an inactive aircraft and
    for oneself. The reference every builder matches; ``O(M E)``, so for small episodes and tests.

    :param pos: ``(M, 2)`` m; ``active`` ``(M,)``; ``goals`` ``(B, G, 2)`` m.
    """
    b, g = goals.shape[0], goals.shape[1]
    n = pos.shape[0] // b
    m, e = b * n, n + g
    ent = np.empty((b, e, 2))
    ent[:, :n] = pos.reshape(b, n, 2)
    ent[:, n:] = goals
    p = pos.reshape(b, n, 1, 2)
    dx = (ent[:, None, :, 0] - p[..., 0]).reshape(m, e)
    dy = (ent[:, None, :, 1] - p[..., 1]).reshape(m, e)
    dist = np.hypot(dx, dy)
    dead = np.zeros((b, 1, e), dtype=bool)
    dead[:, 0, :n] = ~active.reshape(b, n)
    live = dist.copy()
    np.copyto(live.reshape(b, n, e), np.inf, where=dead | _eye(n, e))  # inactive, or oneself
    return dx, dy, dist, live


def _two_nearest(dist: np.ndarray) -> np.ndarray:
    """``(M, 2)``: the first two columns of ``np.argsort(dist, axis=1, kind="stable")`` (ties to the lower index)
    without sorting the whole row: two ``argmin`` passes. ``dist`` ``(M, n)``, ``n >= 2``."""
    rows = np.arange(dist.shape[0])
    first = np.argmin(dist, axis=1)
    rest = dist.copy()
    rest[rows, first] = np.inf
    second = np.argmin(rest, axis=1)
    # A row left with only infinities: argmin gives column 0, and the sort the lowest column that is not first.
    second = np.where(second == first, (first == 0).astype(second.dtype), second)
    return np.stack([first, second], axis=1)


def _nearest_all_pairs(pos: np.ndarray, active: np.ndarray, goals: np.ndarray, k: int, radius_m: float) -> Nearest:
    """:func:`nearest_entities` from the dense geometry: a stable sort of every row."""
    m = pos.shape[0]
    n = m // goals.shape[0]
    dx, dy, dist, live = dense_offsets(pos, active, goals)
    e = dist.shape[1]
    dist_s = np.where(live <= radius_m, live, np.inf)
    kk = min(k, e)
    order = np.argsort(dist_s, axis=1, kind="stable")[:, :kk]
    rows = np.arange(m)[:, None]
    valid = np.isfinite(dist_s[rows, order])
    k2 = max(0, min(2, n - 1))
    near = _two_nearest(live[:, :n])[:, :k2] if k2 else np.zeros((m, 0), dtype=order.dtype)
    return Nearest(order=order, valid=valid, dx=dx[rows, order], dy=dy[rows, order], dist=dist[rows, order],
                   near=near, near_ok=np.isfinite(live[rows, near]), near_dx=dx[rows, near], near_dy=dy[rows, near])


# --- the k-d tree builder ----------------------------------------------------------------------------------------

class TreeIndex:
    """One k-d tree over the rows in ``mask`` of ``groups`` groups of ``n = M / groups`` contiguous rows (episodes,
    samples), each group shifted along x by its own multiple of a stride longer than three times the extent of
    all rows (those that only ask included) plus ``radius_m``: a row then lies farther from any point of another
    group than from any of its own, and any two points of different groups farther apart than ``radius_m``. So one
    tree serves every group without mixing them (a result from another group means that the row's own group was
    returned whole), and one query serves every row.

    :param pos: ``(M, 2)`` m, finite; ``mask`` ``(M,)`` bool.
    """

    def __init__(self, pos: np.ndarray, mask: np.ndarray, groups: int, radius_m: float = 0.0) -> None:
        from scipy.spatial import cKDTree   # here: only the large episodes' search pays for importing scipy

        self.pos, self.n = pos, pos.shape[0] // groups
        self.x, self.y = pos[:, 0].copy(), pos[:, 1].copy()    # contiguous: cheaper to gather
        self.rows = np.flatnonzero(mask)                        # the tree's points, as rows (ascending)
        self.tree = None
        self.stride, self.slack = 0.0, _ABS
        if not self.rows.size:
            return
        if groups > 1:
            span = float((pos.max(axis=0) - pos.min(axis=0)).max())
            self.stride = 3.0 * span + radius_m + 1.0
        p = self.shifted(self.rows)
        # The tree's coordinates are rounded to their own ulps: distances between them may be off by a few.
        self.slack = 4.0 * float(np.spacing(np.abs(p).max())) + _ABS
        # balanced_tree=False: a sliding-midpoint build, cheaper, and as fast to query for these points.
        self.tree = cKDTree(p, balanced_tree=False)

    def shifted(self, rows: np.ndarray) -> np.ndarray:
        """``(R, 2)`` the rows' positions as the tree holds them."""
        p = self.pos[rows]
        if self.stride:
            p = p + np.stack([(rows // self.n) * self.stride, np.zeros(rows.size)], axis=1)
        return p

    def query(self, rows: np.ndarray, kq: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tree's ``kq`` nearest points of each of ``rows``, of its own group: local indices ``(R, kq)`` (-1
        past them), their tree distances ``(R, kq)`` (``inf`` there), and ``(R,)`` whether the tree returned
        every point of the row's group (a point of another group among the results, or the tree's last)."""
        r = rows.size
        if self.tree is None:
            return np.full((r, kq), -1, dtype=np.int64), np.full((r, kq), np.inf), np.ones(r, dtype=bool)
        kb = min(kq, self.rows.size)
        d, ii = self.tree.query(self.shifted(rows), k=kb)
        d, ii = d.reshape(r, kb), ii.reshape(r, kb)
        got = ii if self.rows.size == self.pos.shape[0] else self.rows[ii]
        if not self.stride:                                     # one group: every point is the row's own
            if kb < kq:
                got = np.concatenate([got, np.full((r, kq - kb), -1, dtype=got.dtype)], axis=1)
                d = np.concatenate([d, np.full((r, kq - kb), np.inf)], axis=1)
            return got, d, np.full(r, kb == self.rows.size)
        own = got // self.n == (rows // self.n)[:, None]
        cand = np.full((r, kq), -1, dtype=np.int64)
        tdist = np.full((r, kq), np.inf)
        cand[:, :kb] = np.where(own, got % self.n, -1)
        tdist[:, :kb] = np.where(own, d, np.inf)
        complete = ~own.all(axis=1) | (kb == self.rows.size)
        return cand, tdist, complete

    def pairs(self, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(i, j)``, ``i < j``, of one group, whose tree distance is within ``radius_m`` widened by the
        tree's error: every pair within ``radius_m`` (the stride keeps other groups' pairs out)."""
        if self.tree is None or self.rows.size < 2:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        pr = self.tree.query_pairs(radius_m * (1.0 + _REL) + self.slack, output_type="ndarray")
        # The tree's indices follow the ascending rows, and each pair has its lower index first.
        return self.rows[pr[:, 0]], self.rows[pr[:, 1]]


def knn_rows(index: TreeIndex, rows: np.ndarray, k: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exactly the ``k`` nearest tree points of each row (ascending ``rows``) other than itself, by ``(hypot
    distance, index)``: local indices ``(R, k)`` (-1 where the group has fewer), their distances ``(R, k)``
    (``inf`` there) and their offsets ``dx, dy`` ``(R, k)`` (m; 0 there).

    The tree proposes ``k + 1 + _EXTRA`` candidates; their distances are recomputed as ``np.hypot(x_j - x_i,
    y_j - y_i)`` and sorted by ``(distance, index)``. A point the tree did not return lies, in the tree's metric,
    at least as far as the last it did (``t``), so at a hypot distance of at least ``t (1 - _REL) - slack``; when
    that is beyond the ``k``-th kept distance, no such point could have been kept, nor tied with it. Rows where it
    is not are asked again with twice the candidates (a row whose tree returned its whole group is exact)."""
    n = index.n
    x, y = index.x, index.y
    ego = rows % n
    base = rows - ego
    r = rows.size
    kq = k + 1 + _EXTRA
    fast = _knn_fast(index, rows, ego, base, k, kq)
    if fast is not None:
        return fast
    out = [np.full((r, k), -1, dtype=np.int64), np.full((r, k), np.inf), np.zeros((r, k)), np.zeros((r, k))]
    todo = np.arange(r)
    while todo.size:
        at = rows[todo]
        cand, tdist, complete = index.query(at, kq)
        me = cand == ego[todo, None]
        real = (cand >= 0) & ~me
        g = base[todo, None] + np.maximum(cand, 0)
        # The all-pairs builder's own expressions: the same bits.
        dx, dy = x[g] - x[at, None], y[g] - y[at, None]
        h = np.where(real, np.hypot(dx, dy), np.inf)
        key = np.where(me, -np.inf, h)                           # oneself first, then dropped
        jj = np.where(real, cand, _NONE)
        # The tree's order is (distance, index) already but for ulps and ties: sort only the rows where it is not.
        redo = np.flatnonzero(~(key[:, 1:] > key[:, :-1]).all(axis=1))
        if redo.size:                                            # ties (or missing points): look closer
            kr, jr = key[redo], jj[redo]
            redo = redo[~((kr[:, 1:] > kr[:, :-1]) | ((kr[:, 1:] == kr[:, :-1]) & (jr[:, 1:] >= jr[:, :-1]))).all(axis=1)]
        if redo.size:
            o = np.lexsort((jj[redo], key[redo]), axis=1)
            for a in (jj, h, dx, dy):
                a[redo] = np.take_along_axis(a[redo], o, axis=1)
        mine = me.any(axis=1, keepdims=True)                     # then it sorted first: skip it
        if mine.all():
            got = [jj[:, 1:k + 1], h[:, 1:k + 1], dx[:, 1:k + 1], dy[:, 1:k + 1]]
        else:
            got = [np.where(mine, a[:, 1:k + 1], a[:, :k]) for a in (jj, h, dx, dy)]
        got_h = got[1]
        found = np.isfinite(got_h)
        if not found.all():
            got = [np.where(found, got[0], -1), got_h, np.where(found, got[2], 0.0), np.where(found, got[3], 0.0)]
        safe = complete | (tdist[:, -1] * (1.0 - _REL) - index.slack > got_h[:, -1])
        if safe.all() and todo.size == r:                        # the common case: every row, at once
            return got[0], got[1], got[2], got[3]
        for o_, g_ in zip(out, got):
            o_[todo[safe]] = g_[safe]
        todo = todo[~safe]
        kq *= 2
    return out[0], out[1], out[2], out[3]


def _knn_fast(index: TreeIndex, rows: np.ndarray, ego: np.ndarray, base: np.ndarray, k: int, kq: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`knn_rows` in the common case, with fewer passes over the arrays: one group of more than ``kq``
    tree points, each row that is a tree point returned first by it (rows that are not, inactive aircraft, keep
    the first ``kq - 1`` candidates: the last one lies as far as any point not returned), and every row safe at
    once. ``None`` otherwise (then :func:`knn_rows` does it in general, the same result)."""
    if index.tree is None or index.stride or index.rows.size <= kq:
        return None
    cand, tdist, _ = index.query(rows, kq)
    mine = cand[:, 0] == ego
    c = cand[:, 1:] if mine.all() else np.where(mine[:, None], cand[:, 1:], cand[:, :-1])
    if not mine.all() and (c == ego[:, None]).any():           # oneself further down: aircraft on one point
        return None
    g = base[:, None] + c
    x, y = index.x, index.y
    dx, dy = x[g] - x[rows, None], y[g] - y[rows, None]        # the all-pairs builder's expressions
    h = np.hypot(dx, dy)
    redo = np.flatnonzero(~(h[:, 1:] > h[:, :-1]).all(axis=1))
    if redo.size:                                              # ties or ulps: order those rows by (h, index)
        o = np.lexsort((c[redo], h[redo]), axis=1)
        c, h, dx, dy = (a.copy() for a in (c, h, dx, dy))
        for a in (c, h, dx, dy):
            a[redo] = np.take_along_axis(a[redo], o, axis=1)
    if not (tdist[:, -1] * (1.0 - _REL) - index.slack > h[:, k - 1]).all():
        return None
    return c[:, :k], h[:, :k], dx[:, :k], dy[:, :k]


def _fill(sorted_idx: np.ndarray, valid: np.ndarray, width: int, total: int) -> np.ndarray:
    """``(R, width)`` what a stable argsort puts in the first ``width`` columns of a row whose ``valid`` entries
    (a prefix of ``sorted_idx`` ``(R, >= width)``, in order, each index at most once) have finite keys and all
    others ``inf``: those entries, then the lowest indices in ``0..total-1`` not among them."""
    out = sorted_idx[:, :width].copy()
    v = valid[:, :width].sum(axis=1)
    short = np.flatnonzero(v < width)                          # only these rows have slots to fill
    if not short.size:
        return out
    idx, v = out[short], v[short]
    r = short.size
    span = min(2 * width, total)              # at most ``width`` are taken: the first free ones lie below 2 width
    taken = np.zeros((r, span + 1), dtype=bool)
    # Column ``span`` collects the valid entries beyond the span (and what is not valid, as False).
    np.put_along_axis(taken, np.minimum(idx, span), valid[short, :width], axis=1)
    taken[:, span] = True
    free = np.argsort(taken, axis=1, kind="stable")[:, :span]   # the free indices first, ascending
    slot = np.arange(width)
    after = np.clip(slot[None, :] - v[:, None], 0, span - 1)
    out[short] = np.where(slot[None, :] < v[:, None], idx, np.take_along_axis(free, after, axis=1))
    return out


def _nearest_kd_tree(pos: np.ndarray, active: np.ndarray, goals: np.ndarray, k: int, radius_m: float) -> Nearest:
    """:func:`nearest_entities` through a k-d tree per episode over its active aircraft (the goals, a few per
    episode, are measured directly)."""
    m = pos.shape[0]
    b, g = goals.shape[0], goals.shape[1]
    n = m // b
    e = n + g
    kk = min(k, e)
    k2 = max(0, min(2, n - 1))
    rows = np.arange(m)
    eb = rows // n
    base = eb * n
    # The nearest other active aircraft, enough for the node slots and for the two nearest: any aircraft among a
    # row's first kk sensed entities is among its first kk aircraft by (distance, index).
    ids, h, adx, ady = knn_rows(TreeIndex(pos, active, b), rows, max(kk, k2))
    px, py = pos[:, 0][:, None], pos[:, 1][:, None]
    gx = goals[eb, :, 0] - px                                          # (M, G)
    gy = goals[eb, :, 1] - py
    gh = np.hypot(gx, gy)
    akey = np.where(h <= radius_m, h, np.inf)                          # (M, ka), sorted by (distance, index)
    gkey = np.where(gh <= radius_m, gh, np.inf)
    gidx = np.broadcast_to(n + np.arange(g), (m, g))
    if g > 1:
        go = np.argsort(gkey, axis=1, kind="stable")
        gkey, gidx, gx, gy, gh = (np.take_along_axis(a, go, axis=1) for a in (gkey, gidx, gx, gy, gh))
    # Merge the two sorted lists by (key, index): a goal's index is above every aircraft's, so an aircraft goes
    # first unless the goal is strictly nearer. Each entry's rank is its place in the merged list; the offsets
    # and distances go along (the same values the all-pairs builder has for them).
    pairs = ((akey, gkey), (np.where(ids >= 0, ids, _NONE), gidx), (adx, gx), (ady, gy), (h, gh))
    ka = akey.shape[1]
    if g == 1:
        # One goal (the common case), at merged place q: slots before it keep their aircraft, those after it take
        # the aircraft one column to the left (ka >= kk, so both exist). Only rows with the goal among their
        # first kk need it.
        q = (akey[:, :kk] <= gkey).sum(axis=1, keepdims=True)          # (M, 1)
        some = np.flatnonzero(q[:, 0] < kk)
        merged = [a_[:, :kk].copy() if some.size else a_[:, :kk] for a_, _ in pairs]
        if some.size:
            col, qs = np.arange(kk), q[some]
            for z, (a_, g_) in zip(merged, pairs):
                a_, g_ = a_[some], g_[some]
                z[some] = np.where(col < qs, a_[:, :kk], np.where(col == qs, g_, np.concatenate(
                    [a_[:, :1], a_[:, :kk - 1]], axis=1)))
    else:
        before = akey[:, :, None] <= gkey[:, None, :]                  # (M, ka, G): aircraft c before goal q
        rank_a = np.arange(ka) + (g - before.sum(axis=2))
        rank_g = np.arange(g) + before.sum(axis=1)
        r = rows[:, None]
        merged = []
        for a_, g_ in pairs:
            z = np.empty((m, ka + g), dtype=a_.dtype)
            z[r, rank_a], z[r, rank_g] = a_, g_
            merged.append(z[:, :kk])
    key, idx, dx, dy, dist = merged
    valid = np.isfinite(key)
    order = _fill(idx, valid, kk, e)
    if not valid.all():
        # Slots past the sensed ones hold whatever the stable sort puts there: their offsets, as all pairs has them.
        ent = np.empty((b, e, 2))
        ent[:, :n] = pos.reshape(b, n, 2)
        ent[:, n:] = goals
        at = ent.reshape(b * e, 2)[(eb * e)[:, None] + order]          # (M, kk, 2)
        dx = np.where(valid, dx, at[..., 0] - px)
        dy = np.where(valid, dy, at[..., 1] - py)
        dist = np.where(valid, dist, np.hypot(at[..., 0] - px, at[..., 1] - py))
    near_ok = ids[:, :k2] >= 0
    near = _fill(np.where(near_ok, ids[:, :k2], _NONE), near_ok, k2, n) if k2 else np.zeros((m, 0), np.int64)
    if near_ok.all():
        near_dx, near_dy = adx[:, :k2], ady[:, :k2]
    else:
        at = pos[base[:, None] + near]
        near_dx = np.where(near_ok, adx[:, :k2], at[..., 0] - px)
        near_dy = np.where(near_ok, ady[:, :k2], at[..., 1] - py)
    return Nearest(order=order, valid=valid, dx=dx, dy=dy, dist=dist, near=near, near_ok=near_ok,
                   near_dx=near_dx, near_dy=near_dy)


# --- pairs within a radius ---------------------------------------------------------------------------------------

def close_pairs(pos: np.ndarray, mask: np.ndarray, groups: int, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs ``(i, j)`` of rows, ``i < j``, of the same group of ``M / groups`` contiguous rows (an episode), both
    in ``mask``, that include every pair whose ``np.hypot`` distance is at most ``radius_m``, and perhaps pairs up
    to a relative ``1e-9`` beyond it (the tree's metric): a caller whose result must not depend on those filters
    them (:func:`~corridorsb3.sim.sample_pairs.sample_pairs`), or, like the reward's terms, is unchanged by them. In no particular order.

    :param pos: ``(M, 2)`` m; ``mask`` ``(M,)`` bool.
    """
    return TreeIndex(pos, mask, groups, radius_m).pairs(radius_m)
