"""Cell-binned Verlet neighbour lists (half lists in CSR form) with history carry-over."""

import numpy as np
from numba import njit

from particlebed.dem._numba import JIT


@njit(**JIT)
def build_half_list(x, radius, n, skin, lo, hi):
    """Pairs i < j with |x_i - x_j| < R_i + R_j + skin among the first ``n`` particles.

    Particles are binned in cells of edge 2 R_max + skin over the box [lo, hi] (positions
    outside are clamped into the edge cells). Returns CSR arrays ``start`` (n + 1) and ``nbr``.
    """
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, radius[i])
    cell = 2.0 * rmax + skin
    nc = np.empty(3, np.int64)
    for d in range(3):
        nc[d] = max(1, int((hi[d] - lo[d]) / cell))
    ncell = nc[0] * nc[1] * nc[2]
    cid = np.empty(n, np.int64)
    ci = np.empty((n, 3), np.int64)
    for i in range(n):
        for d in range(3):
            c = int((x[i, d] - lo[d]) / (hi[d] - lo[d]) * nc[d])
            ci[i, d] = min(max(c, 0), nc[d] - 1)
        cid[i] = (ci[i, 0] * nc[1] + ci[i, 1]) * nc[2] + ci[i, 2]
    # counting sort of particles by cell
    count = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        count[cid[i] + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    order = np.empty(n, np.int64)
    fill = count[:-1].copy()
    for i in range(n):
        order[fill[cid[i]]] = i
        fill[cid[i]] += 1
    deg = np.zeros(n, np.int64)
    for sweep in range(2):
        if sweep == 1:
            start = np.zeros(n + 1, np.int64)
            for i in range(n):
                start[i + 1] = start[i] + deg[i]
            nbr = np.empty(start[n], np.int64)
            pos = start[:-1].copy()
        for i in range(n):
            for dx in range(-1, 2):
                cx = ci[i, 0] + dx
                if cx < 0 or cx >= nc[0]:
                    continue
                for dy in range(-1, 2):
                    cy = ci[i, 1] + dy
                    if cy < 0 or cy >= nc[1]:
                        continue
                    for dz in range(-1, 2):
                        cz = ci[i, 2] + dz
                        if cz < 0 or cz >= nc[2]:
                            continue
                        c = (cx * nc[1] + cy) * nc[2] + cz
                        for k in range(count[c], count[c + 1]):
                            j = order[k]
                            if j <= i:
                                continue
                            rx = x[i, 0] - x[j, 0]
                            ry = x[i, 1] - x[j, 1]
                            rz = x[i, 2] - x[j, 2]
                            cut = radius[i] + radius[j] + skin
                            if rx * rx + ry * ry + rz * rz < cut * cut:
                                if sweep == 0:
                                    deg[i] += 1
                                else:
                                    nbr[pos[i]] = j
                                    pos[i] += 1
    # sort each row for locality and for the history search
    for i in range(n):
        nbr[start[i] : start[i + 1]] = np.sort(nbr[start[i] : start[i + 1]])
    return start, nbr


@njit(**JIT)
def cell_order(x, n, lo, hi, cell):
    """Order of the first ``n`` particles by the cell of edge ``cell`` they lie in, z slowest
    and x fastest (stable): neighbours in space become neighbours in memory."""
    nc = np.empty(3, np.int64)
    for d in range(3):
        nc[d] = max(1, int((hi[d] - lo[d]) / cell))
    key = np.empty(n, np.int64)
    for i in range(n):
        c = np.empty(3, np.int64)
        for d in range(3):
            k = int((x[i, d] - lo[d]) / (hi[d] - lo[d]) * nc[d])
            c[d] = min(max(k, 0), nc[d] - 1)
        key[i] = (c[2] * nc[1] + c[1]) * nc[0] + c[0]
    return np.argsort(key, kind="mergesort")


@njit(**JIT)
def carry_history(old_start, old_nbr, old_hist, new_start, new_nbr, n_old, old_of_new, flip):
    """Contact history of the new list, copied from the old list where a pair was present.

    ``old_of_new[k]`` is the old index of the particle now at k (particles were reordered);
    indices >= ``n_old`` are new particles without history. A pair's history is stored for the
    lower index: where a pair's order flipped, history float q is multiplied by ``flip[q]``
    (-1 for a quantity of i relative to j, as the shear displacement; the contact law's
    ``HISTORY_FLIP``, ``dem/contact.py``).
    """
    n = new_start.size - 1
    n_hist = old_hist.shape[1]
    hist = np.zeros((new_nbr.size, n_hist))
    for i in range(n):
        oi = old_of_new[i]
        if oi >= n_old:
            continue
        for s in range(new_start[i], new_start[i + 1]):
            oj = old_of_new[new_nbr[s]]
            if oj >= n_old:
                continue
            a, b, flipped = (oi, oj, False) if oi < oj else (oj, oi, True)
            for t in range(old_start[a], old_start[a + 1]):  # rows are short (about 7 entries)
                if old_nbr[t] == b:
                    for q in range(n_hist):
                        hist[s, q] = flip[q] * old_hist[t, q] if flipped else old_hist[t, q]
                    break
    return hist


def chunk_bounds(start: np.ndarray, n_chunks: int) -> np.ndarray:
    """Particle index bounds that split the half list into chunks of about equal pair count."""
    n = start.size - 1
    targets = np.linspace(0, start[-1], n_chunks + 1)
    b = np.searchsorted(start, targets, side="left").astype(np.int64)
    b[0], b[-1] = 0, n
    return np.maximum.accumulate(np.minimum(b, n))
