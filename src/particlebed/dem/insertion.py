"""Particle sizes and insertion: a stream through the top plane, or a loose random cloud."""

import numpy as np
from numba import njit

from particlebed.dem._numba import JIT
from particlebed.errors import ParameterError


def draw_diameters(
    rng: np.random.Generator,
    n: int,
    mean_m: float,
    std_m: float = 0.0,
    table: tuple[tuple[float, float], ...] | None = None,
) -> np.ndarray:
    """Diameters, m: monodisperse, normal(mean, std) truncated to +-3 std (and > 0), or drawn
    from a table of (diameter_m, number_fraction) rows."""
    if table:
        d = np.array([row[0] for row in table], float)
        w = np.array([row[1] for row in table], float)
        if np.any(d <= 0) or np.any(w < 0) or w.sum() <= 0:
            raise ParameterError("size table", table, "diameters > 0 and fractions >= 0")
        return rng.choice(d, size=n, p=w / w.sum())
    if std_m <= 0:
        return np.full(n, mean_m)
    out = rng.normal(mean_m, std_m, n)
    bad = (np.abs(out - mean_m) > 3 * std_m) | (out <= 0)
    while bad.any():
        out[bad] = rng.normal(mean_m, std_m, bad.sum())
        bad = (np.abs(out - mean_m) > 3 * std_m) | (out <= 0)
    return out


@njit(**JIT)
def place_without_overlap(x, radius, n_existing, new_radius, lo, hi, seed_values, max_attempts):
    """Random non-overlapping positions in the box [lo, hi] (centre bounds) for new spheres.

    ``seed_values`` supplies uniform random numbers (n_new x max_attempts x 3), drawn by the
    caller's seeded generator so that the result is reproducible. Returns the positions and
    the number placed (those that found no free spot within ``max_attempts`` are dropped).
    Brute force against the existing particles whose centres are within reach.
    """
    n_new = new_radius.size
    out = np.empty((n_new, 3))
    placed = 0
    for k in range(n_new):
        rk = new_radius[k]
        for a in range(max_attempts):
            px = lo[0] + rk + seed_values[k, a, 0] * (hi[0] - lo[0] - 2 * rk)
            py = lo[1] + rk + seed_values[k, a, 1] * (hi[1] - lo[1] - 2 * rk)
            pz = lo[2] + rk + seed_values[k, a, 2] * (hi[2] - lo[2] - 2 * rk)
            ok = True
            for i in range(n_existing):
                dz = pz - x[i, 2]
                cut = rk + radius[i]
                if abs(dz) >= cut:
                    continue
                dx = px - x[i, 0]
                dy = py - x[i, 1]
                if dx * dx + dy * dy + dz * dz < cut * cut:
                    ok = False
                    break
            if ok:
                for m in range(placed):
                    dx = px - out[m, 0]
                    dy = py - out[m, 1]
                    dz = pz - out[m, 2]
                    cut = rk + new_radius[m]
                    if dx * dx + dy * dy + dz * dz < cut * cut:
                        ok = False
                        break
            if ok:
                out[placed, 0] = px
                out[placed, 1] = py
                out[placed, 2] = pz
                new_radius[placed] = rk
                placed += 1
                break
    return out[:placed], placed
