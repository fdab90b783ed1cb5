"""Exact volumes of spheres cut by planes, slabs and boxes."""

import numpy as np


def _below(u: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Volume of a sphere of radius r below the plane at height u above its centre (exact)."""
    u = np.clip(u, -r, r)
    return np.pi * (r * r * u - u**3 / 3.0) + 2.0 / 3.0 * np.pi * r**3


def slab_volumes(centres: np.ndarray, radii: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Solid volume of all spheres in each slab [edges[k], edges[k+1]] along one axis, m^3.

    ``centres`` are the sphere centres' coordinates along that axis. Exact (spherical caps).
    """
    c = np.asarray(centres, float)
    r = np.asarray(radii, float)
    e = np.asarray(edges, float)
    out = np.zeros(e.size - 1)
    step = max(1, 2_000_000 // max(e.size, 1))  # bound the memory of the n x bins table
    for k in range(0, c.size, step):
        cum = _below(e[None, :] - c[k : k + step, None], r[k : k + step, None])
        out += np.diff(cum, axis=1).sum(axis=0)
    return out


def sphere_box_volumes(
    centres: np.ndarray, radii: np.ndarray, lo: np.ndarray, hi: np.ndarray, n_quad: int = 48
) -> np.ndarray:
    """Volume of each sphere inside the box [lo, hi], m^3.

    Exact for spheres inside, outside or cut by one face (spherical cap); spheres cut by two
    or more faces (along the box's edges) are integrated exactly in z and with an
    ``n_quad`` x ``n_quad`` Gauss-Legendre rule over the disk in x-y.
    """
    x = np.asarray(centres, float)
    r = np.asarray(radii, float)
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    full = 4.0 / 3.0 * np.pi * r**3
    d_lo = x - lo  # distance to each lower face (positive inside)
    d_hi = hi - x
    outside = np.any((d_lo <= -r[:, None]) | (d_hi <= -r[:, None]), axis=1)
    cut_lo = np.abs(d_lo) < r[:, None]
    cut_hi = np.abs(d_hi) < r[:, None]
    n_cuts = cut_lo.sum(axis=1) + cut_hi.sum(axis=1)
    vol = np.where(outside, 0.0, full)
    one = (~outside) & (n_cuts == 1)
    if one.any():
        # one face cuts the sphere: the cap beyond it is lost (vectorised over the spheres)
        idx = np.nonzero(one)[0]
        by_lo = cut_lo[idx].any(axis=1)
        ax_lo = np.argmax(cut_lo[idx], axis=1)
        ax_hi = np.argmax(cut_hi[idx], axis=1)
        vol[idx] = np.where(
            by_lo,
            full[idx] - _below(-d_lo[idx, ax_lo], r[idx]),
            _below(d_hi[idx, ax_hi], r[idx]),
        )
    many = np.nonzero((~outside) & (n_cuts >= 2))[0]
    if many.size:
        g, w = np.polynomial.legendre.leggauss(n_quad)
        for k in many:
            rk = r[k]
            # x-y quadrature over the square [-R, R]^2 clipped to the box, column height exact
            ax0 = np.clip(lo[0] - x[k, 0], -rk, rk), np.clip(hi[0] - x[k, 0], -rk, rk)
            ax1 = np.clip(lo[1] - x[k, 1], -rk, rk), np.clip(hi[1] - x[k, 1], -rk, rk)
            px = 0.5 * (ax0[1] - ax0[0]) * g + 0.5 * (ax0[1] + ax0[0])
            py = 0.5 * (ax1[1] - ax1[0]) * g + 0.5 * (ax1[1] + ax1[0])
            wx = 0.5 * (ax0[1] - ax0[0]) * w
            wy = 0.5 * (ax1[1] - ax1[0]) * w
            s2 = rk * rk - px[:, None] ** 2 - py[None, :] ** 2
            s = np.sqrt(np.maximum(s2, 0.0))
            top = np.minimum(hi[2] - x[k, 2], s)
            bot = np.maximum(lo[2] - x[k, 2], -s)
            vol[k] = float(np.sum(wx[:, None] * wy[None, :] * np.maximum(top - bot, 0.0)))
    return vol
