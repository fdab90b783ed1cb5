"""Force evaluation and velocity-Verlet integration (numba, parallel over list chunks).

The half neighbour list is cut into :data:`FORCE_CHUNKS` chunks of about equal pair count; each
chunk has its own force and torque buffers and the integrator sums the buffers in chunk order.
The number of chunks is fixed, not the number of threads, so every force is summed in the same
order however many threads share the chunks: a pour gives the same bed, bit for bit, on any
number of threads (tests/test_reproducible.py). A chunk zeroes and fills only the rows it
touches (``reach``: its particles and their neighbours j > i, which the cell sort keeps a few
cell layers beyond its own range), so more chunks cost little. Walls are the planes x = 0,
x = Lx, y = 0, y = Ly, z = z0 (bottom), all moving with the same vertical velocity when the box
is shaken.

The contact law (``dem/contact.py``) is a numba function passed in: it gets the geometry and
kinematics of each touching contact and its history row, and returns the normal and
tangential forces and the rolling torque; the loop here applies them.
"""

import sys
from collections import namedtuple
from math import sqrt

import numpy as np
from numba import njit, prange
from numba.core.extending import overload

from particlebed.dem._numba import JIT

#: The kernels that take the contact law (a numba dispatcher) as an argument are not cached on
#: disk: numba never loads them from its cache (their signature holds the dispatcher's type),
#: every process added a file, and a cache index that held another process's law made the
#: save fail ("underlying object has vanished": ``particlebed pack`` ended in a traceback).
LAW_JIT = {**JIT, "cache": False}

N_WALLS = 5
#: Chunks of the neighbour list, each with its force buffers, whatever the thread count: at
#: most this many threads share the force loop. Changing it changes the rounding of every pour
#: (raise provenance.NUMERICS["packing"]).
FORCE_CHUNKS = 8

#: The state the compiled step loop advances, in place: positions x (m), velocities v (m/s),
#: angular velocities w (rad/s), radius (m), mass (kg), inertia (kg m^2), the number n of
#: particles in the box, the CSR half neighbour list (start, nbr) with its contact history
#: hist (pairs x the law's HISTORY floats), the list's chunk bounds (FORCE_CHUNKS + 1), the
#: buffer rows each chunk writes (reach) and holds now (valid), the per-chunk force (N) and
#: torque (N m) buffers fbuf, tbuf, the wall contact history whist (n x N_WALLS x HISTORY) and
#: the positions x_ref at the last list build (m). The fields are :class:`PourSimulation`'s
#: attributes of the same names.
State = namedtuple(
    "State",
    "x v w radius mass inertia n start nbr hist bounds reach valid fbuf tbuf whist x_ref",
)
#: Constants of the step loop: contact-law parameters for pairs (p) and walls (p_wall), box
#: edges (m), time step dt (s), gravity (m/s^2) and the displacement since the last list
#: build that ends the loop for a rebuild (m).
Params = namedtuple("Params", "p p_wall box dt gravity max_displacement")


@njit(inline="always", **JIT)
def _cross(ax, ay, az, bx, by, bz):
    """a x b."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def apply_law(law, delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist,
              row, dt, p):  # fmt: skip
    """``law(delta, ..., p)``, the contact law passed to the kernels (``dem/contact.py``), with
    its code inlined where it is called (:func:`_inline_law`); compiled code only."""
    raise NotImplementedError("apply_law runs in numba-compiled code only")


@overload(apply_law, inline="always")
def _inline_law(law, delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz,
                hist, row, dt, p):  # fmt: skip
    """The law passed in (a numba dispatcher), inlined at numba's IR level as if its code
    were written in the force loop. Left to LLVM's inliner, a law the size of ``hertz_sjkr``
    (contact area, history and rolling torque its own) stayed a call: 12 % of the 1-thread
    throughput of a pour."""
    target = njit(inline="always", **JIT)(law.dispatcher.py_func)

    def impl(law, delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist,
             row, dt, p):  # fmt: skip
        return target(
            delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, p
        )

    return impl


def clear_history(law, hist, row):
    """Zero row ``row`` of ``hist``, the ``HISTORY`` floats of contact law ``law`` (a contact
    opened); compiled code only."""
    raise NotImplementedError("clear_history runs in numba-compiled code only")


@overload(clear_history, inline="always")
def _clear_history(law, hist, row):
    """The law module's ``HISTORY`` as a constant: straight stores. A loop over
    ``hist.shape[1]`` in this hot path (most listed pairs do not touch) cost 30 % of the
    throughput; it is the fallback for a law function outside a law module."""
    module = sys.modules.get(law.dispatcher.py_func.__module__)
    n_hist = getattr(module, "HISTORY", None)
    if n_hist is None:

        def impl(law, hist, row):
            for q in range(hist.shape[1]):
                hist[row, q] = 0.0

        return impl

    def impl(law, hist, row):
        for q in range(n_hist):
            hist[row, q] = 0.0

    return impl


@njit(inline="always", **JIT)
def _tangential(vx, vy, vz, vn, nx, ny, nz, wx, wy, wz):
    """Relative tangential velocity v_t = v_rel - v_n n - (sum c w) x n."""
    cx, cy, cz = _cross(wx, wy, wz, nx, ny, nz)
    return vx - vn * nx - cx, vy - vn * ny - cy, vz - vn * nz - cz


@njit(parallel=True, **LAW_JIT)
def compute_forces(
    x,
    v,
    w,
    radius,
    mass,
    n,
    start,
    nbr,
    hist,
    bounds,
    reach,
    valid,
    fbuf,
    tbuf,
    law,
    p,
    p_wall,
    box,
    z_bottom,
    v_wall_z,
    whist,
    dt,
):
    """Accumulate contact forces and torques of the first ``n`` particles into the buffers.

    Chunk c holds particles ``bounds[c]:bounds[c + 1]`` with their pairs and walls and writes
    rows ``reach[c, 0]:reach[c, 1]`` of its buffers (:func:`chunk_reach`); ``valid`` gets the
    rows written, which the integrator sums. ``law(...)`` (``dem/contact.py``) gives each
    touching contact's forces with constants ``p`` (pairs) or ``p_wall``. ``hist`` (pairs x
    H) and ``whist`` (n x 5 x H) hold the law's H floats of history per contact, updated in
    place by the law; they are zeroed when a contact opens. The rolling torque the law
    returns acts between particles only.
    """
    n_chunks = bounds.size - 1
    n_hist = hist.shape[1]
    # row i N_WALLS + k: particle i on wall k (one view for the call, none per particle)
    wall_hist = whist.reshape((whist.shape[0] * N_WALLS, n_hist))
    for c in prange(n_chunks):
        fb = fbuf[c]
        tb = tbuf[c]
        valid[c, 0] = reach[c, 0]
        valid[c, 1] = reach[c, 1]
        for i in range(reach[c, 0], reach[c, 1]):
            for d in range(3):
                fb[i, d] = 0.0
                tb[i, d] = 0.0
        for i in range(bounds[c], bounds[c + 1]):
            ri = radius[i]
            for s in range(start[i], start[i + 1]):
                j = nbr[s]
                rx = x[i, 0] - x[j, 0]
                ry = x[i, 1] - x[j, 1]
                rz = x[i, 2] - x[j, 2]
                rsum = ri + radius[j]
                r2 = rx * rx + ry * ry + rz * rz
                if r2 >= rsum * rsum:
                    clear_history(law, hist, s)
                    continue
                r = sqrt(r2)
                rj = radius[j]
                nx, ny, nz = rx / r, ry / r, rz / r
                delta = rsum - r
                reff = ri * rj / rsum
                meff = mass[i] * mass[j] / (mass[i] + mass[j])
                vx = v[i, 0] - v[j, 0]
                vy = v[i, 1] - v[j, 1]
                vz = v[i, 2] - v[j, 2]
                vn = vx * nx + vy * ny + vz * nz
                ci = ri - 0.5 * delta
                cj = rj - 0.5 * delta
                wx = ci * w[i, 0] + cj * w[j, 0]
                wy = ci * w[i, 1] + cj * w[j, 1]
                wz = ci * w[i, 2] + cj * w[j, 2]
                vtx, vty, vtz = _tangential(vx, vy, vz, vn, nx, ny, nz, wx, wy, wz)
                fn, ftx, fty, ftz, roll = apply_law(
                    law,
                    delta,
                    r,
                    r2,
                    ri,
                    rj,
                    reff,
                    meff,
                    vn,
                    vtx,
                    vty,
                    vtz,
                    nx,
                    ny,
                    nz,
                    hist,
                    s,
                    dt,
                    p,
                )
                fx = fn * nx + ftx
                fy = fn * ny + fty
                fz = fn * nz + ftz
                fb[i, 0] += fx
                fb[i, 1] += fy
                fb[i, 2] += fz
                fb[j, 0] -= fx
                fb[j, 1] -= fy
                fb[j, 2] -= fz
                # torque -c n x F_t on both
                tx, ty, tz = _cross(nx, ny, nz, ftx, fty, ftz)
                tb[i, 0] -= ci * tx
                tb[i, 1] -= ci * ty
                tb[i, 2] -= ci * tz
                tb[j, 0] -= cj * tx
                tb[j, 1] -= cj * ty
                tb[j, 2] -= cj * tz
                if roll > 0.0:
                    _rolling(i, j, w, tb, roll)
        # walls, for the particles of this chunk
        for i in range(bounds[c], bounds[c + 1]):
            ri = radius[i]
            for k in range(N_WALLS):
                axis = 0 if k < 2 else (1 if k < 4 else 2)
                if k == 0 or k == 2:
                    h, sign = x[i, axis], 1.0
                elif k == 1:
                    h, sign = box[0] - x[i, 0], -1.0
                elif k == 3:
                    h, sign = box[1] - x[i, 1], -1.0
                else:
                    h, sign = x[i, 2] - z_bottom, 1.0
                if h >= ri:
                    clear_history(law, wall_hist, i * N_WALLS + k)
                    continue
                delta = ri - h
                nx = ny = nz = 0.0
                if axis == 0:
                    nx = sign
                elif axis == 1:
                    ny = sign
                else:
                    nz = sign
                vx = v[i, 0]
                vy = v[i, 1]
                vz = v[i, 2] - v_wall_z
                vn = vx * nx + vy * ny + vz * nz
                ci = ri - delta
                wx, wy, wz = ci * w[i, 0], ci * w[i, 1], ci * w[i, 2]
                vtx, vty, vtz = _tangential(vx, vy, vz, vn, nx, ny, nz, wx, wy, wz)
                fn, ftx, fty, ftz, _ = apply_law(
                    law, delta, h, h * h, ri, 0.0, ri, mass[i], vn, vtx, vty, vtz, nx, ny, nz,
                    wall_hist, i * N_WALLS + k, dt, p_wall,
                )  # fmt: skip
                fb[i, 0] += fn * nx + ftx
                fb[i, 1] += fn * ny + fty
                fb[i, 2] += fn * nz + ftz
                tx, ty, tz = _cross(nx, ny, nz, ftx, fty, ftz)
                tb[i, 0] -= ci * tx
                tb[i, 1] -= ci * ty
                tb[i, 2] -= ci * tz


@njit(**JIT)
def _rolling(i, j, w, tb, torque):
    """Constant directional rolling-resistance torque against the relative rotation."""
    rx = w[i, 0] - w[j, 0]
    ry = w[i, 1] - w[j, 1]
    rz = w[i, 2] - w[j, 2]
    m = sqrt(rx * rx + ry * ry + rz * rz)
    if m > 0.0:
        tb[i, 0] -= torque * rx / m
        tb[i, 1] -= torque * ry / m
        tb[i, 2] -= torque * rz / m
        tb[j, 0] += torque * rx / m
        tb[j, 1] += torque * ry / m
        tb[j, 2] += torque * rz / m


@njit(**JIT)
def chunk_reach(start, nbr, bounds):
    """Rows of the force buffers that chunk c writes, as (chunks x 2) bounds: from its first
    particle to the last of its particles and their neighbours (``nbr`` holds j > i)."""
    n_chunks = bounds.size - 1
    reach = np.empty((n_chunks, 2), np.int64)
    for c in range(n_chunks):
        hi = bounds[c + 1]
        for i in range(bounds[c], bounds[c + 1]):
            for s in range(start[i], start[i + 1]):
                hi = max(hi, nbr[s] + 1)
        reach[c, 0] = bounds[c]
        reach[c, 1] = hi
    return reach


@njit(inline="always", **JIT)
def _summed(fbuf, tbuf, valid, i):
    """Force and torque on particle i: the buffers that hold row i, summed in chunk order."""
    fx = fy = fz = tx = ty = tz = 0.0
    for b in range(fbuf.shape[0]):
        if valid[b, 0] <= i < valid[b, 1]:
            fx += fbuf[b, i, 0]
            fy += fbuf[b, i, 1]
            fz += fbuf[b, i, 2]
            tx += tbuf[b, i, 0]
            ty += tbuf[b, i, 1]
            tz += tbuf[b, i, 2]
    return fx, fy, fz, tx, ty, tz


@njit(parallel=True, **JIT)
def collapse_buffers(fbuf, tbuf, valid, n, order):
    """Row k of buffer 0 gets the summed force and torque of particle ``order[k]``, the other
    buffers are emptied: the forces follow the particles when they are reordered by cell."""
    f = np.empty((n, 6))
    for k in prange(n):
        f[k, 0], f[k, 1], f[k, 2], f[k, 3], f[k, 4], f[k, 5] = _summed(fbuf, tbuf, valid, order[k])
    for k in prange(n):
        for d in range(3):
            fbuf[0, k, d] = f[k, d]
            tbuf[0, k, d] = f[k, 3 + d]
    valid[:, :] = 0
    valid[0, 1] = n


@njit(parallel=True, **JIT)
def kick_drift(
    x, v, w, fbuf, tbuf, valid, mass, inertia, n, kick_dt, drift_dt, gravity, x_ref, d2_chunk
):
    """v += kick_dt (F/m + g), w += kick_dt T/I (the chunk buffers that hold a particle, summed
    in chunk order), then x += drift_dt v, in one pass; ``d2_chunk[c]`` gets the largest
    squared displacement from ``x_ref`` (the last list build) in chunk c of the particle
    range."""
    n_chunks = d2_chunk.size
    for c in prange(n_chunks):
        d2max = 0.0
        for i in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            fx, fy, fz, tx, ty, tz = _summed(fbuf, tbuf, valid, i)
            a = kick_dt / mass[i]
            v[i, 0] += a * fx
            v[i, 1] += a * fy
            v[i, 2] += a * fz - kick_dt * gravity
            b_ = kick_dt / inertia[i]
            w[i, 0] += b_ * tx
            w[i, 1] += b_ * ty
            w[i, 2] += b_ * tz
            x[i, 0] += drift_dt * v[i, 0]
            x[i, 1] += drift_dt * v[i, 1]
            x[i, 2] += drift_dt * v[i, 2]
            dx = x[i, 0] - x_ref[i, 0]
            dy = x[i, 1] - x_ref[i, 1]
            dz = x[i, 2] - x_ref[i, 2]
            d2max = max(d2max, dx * dx + dy * dy + dz * dz)
        d2_chunk[c] = d2max


@njit(**JIT)
def wall_motion(t, t0, amplitude, omega):
    """Height and vertical velocity of the shaken box at time t (m, m/s): amplitude
    sin(omega (t - t0)); at rest when amplitude is 0."""
    if amplitude <= 0.0:
        return 0.0, 0.0
    ph = omega * (t - t0)
    return amplitude * np.sin(ph), amplitude * omega * np.cos(ph)


@njit(**LAW_JIT)
def forces(s, law, prm, z_bottom, v_wall_z):
    """:func:`compute_forces` of :class:`State` ``s`` with :class:`Params` ``prm``, the bottom
    wall at ``z_bottom`` (m) moving at ``v_wall_z`` (m/s)."""
    compute_forces(
        s.x,
        s.v,
        s.w,
        s.radius,
        s.mass,
        s.n,
        s.start,
        s.nbr,
        s.hist,
        s.bounds,
        s.reach,
        s.valid,
        s.fbuf,
        s.tbuf,
        law,
        prm.p,
        prm.p_wall,
        prm.box,
        z_bottom,
        v_wall_z,
        s.whist,
        prm.dt,
    )


@njit(**LAW_JIT)
def advance(s, law, prm, n_steps, resume, t, shake_t0, shake_amplitude, shake_omega):
    """Up to ``n_steps`` velocity-Verlet steps of :class:`State` ``s`` (updated in place) in
    compiled code, with contact ``law`` and :class:`Params` ``prm``; returns (steps completed,
    whether the neighbour list must be rebuilt).

    On entry the velocities are at a whole step and the buffers hold the forces at the current
    positions, or, with ``resume``, a step was interrupted after its drift (list rebuilt since)
    and only its forces and closing half kick are missing; that step counts as completed here.
    The closing half kick of each step is merged with the opening half kick of the next (one
    pass, the same arithmetic as kick-drift-force-kick). The loop stops after a drift that moved
    a particle more than ``prm.max_displacement`` from its position at the last list build, so
    that the caller rebuilds the list and resumes. The bottom wall oscillates as
    ``shake_amplitude sin(shake_omega (t - shake_t0))`` when ``shake_amplitude > 0``
    (``t`` = time at entry, s).
    """
    dt = prm.dt
    half = 0.5 * dt
    d2_chunk = np.zeros(s.fbuf.shape[0])
    lim2 = prm.max_displacement * prm.max_displacement
    done = 0
    pending = 0.0  # closing half kick still owed by the previous step
    while done < n_steps or resume:
        if not resume:
            kick_drift(
                s.x,
                s.v,
                s.w,
                s.fbuf,
                s.tbuf,
                s.valid,
                s.mass,
                s.inertia,
                s.n,
                pending + half,
                dt,
                prm.gravity,
                s.x_ref,
                d2_chunk,
            )
            pending = 0.0
            if d2_chunk.max() > lim2:
                return done, True
        resume = False
        z_bottom, v_wall = wall_motion(t + (done + 1) * dt, shake_t0, shake_amplitude, shake_omega)
        forces(s, law, prm, z_bottom, v_wall)
        pending = half
        done += 1
    kick_drift(
        s.x,
        s.v,
        s.w,
        s.fbuf,
        s.tbuf,
        s.valid,
        s.mass,
        s.inertia,
        s.n,
        pending,
        0.0,
        prm.gravity,
        s.x_ref,
        d2_chunk,
    )
    return done, False


@njit(**JIT)
def kinetic_energy(v, w, mass, inertia, n):
    """Translational + rotational kinetic energy of the first n particles, J; max speed, m/s."""
    e = 0.0
    vmax = 0.0
    for i in range(n):
        v2 = v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2
        e += 0.5 * mass[i] * v2 + 0.5 * inertia[i] * (w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2)
        vmax = max(vmax, v2)
    return e, sqrt(vmax)
