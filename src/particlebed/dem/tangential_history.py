"""Tangential history spring with a Coulomb cap (LIGGGHTS ``tangential history``), shared by
the contact laws that keep the shear displacement as their history (3 floats per contact)."""

from math import sqrt

from numba import njit

from particlebed.dem._numba import JIT


@njit(**JIT)
def tangential_history(hist, row, nx, ny, nz, vtx, vty, vtz, st, gt, fmax, dt):
    """Tangential force (N) of the shear spring ``st`` (N/m) and dashpot ``gt`` (kg/s), capped
    at ``fmax`` = mu |F_n| (N); ``hist[row, 0:3]``, the shear displacement (m), is projected
    onto the tangent plane of the normal n, advanced by v_t dt and written back (shortened to
    the cap while sliding; the dashpot acts only while sticking)."""
    h0, h1, h2 = hist[row, 0], hist[row, 1], hist[row, 2]
    sh = h0 * nx + h1 * ny + h2 * nz
    shx = h0 - sh * nx
    shy = h1 - sh * ny
    shz = h2 - sh * nz
    shx += vtx * dt
    shy += vty * dt
    shz += vtz * dt
    ftx = -st * shx
    fty = -st * shy
    ftz = -st * shz
    ft = sqrt(ftx * ftx + fty * fty + ftz * ftz)
    if ft > fmax:
        if ft > 0.0:
            scale = fmax / ft
            ftx *= scale
            fty *= scale
            ftz *= scale
            shx = -ftx / st
            shy = -fty / st
            shz = -ftz / st
    else:
        ftx -= gt * vtx
        fty -= gt * vty
        ftz -= gt * vtz
    hist[row, 0] = shx
    hist[row, 1] = shy
    hist[row, 2] = shz
    return ftx, fty, ftz
