"""The cube mesh's element size as one compiled function of position, handed to gmsh.

gmsh's own size fields (Distance + Threshold + MathEval + Restrict, one set per contact class,
under a Min) made the element size cost about 60 us per point: on the 2 D default cube of the
330 um paper bed 41 of the 3D mesher's 44 s went into "computing mesh sizes" (now 8 s for the
3D mesh in all; the surface meshes, 8 s, hardly changed). Here the same sizes are one numba
function that gmsh calls through its size callback (``gmshModelMeshSetSizeCallback``, a C
function pointer, so no Python runs per point), with the features in a uniform cell grid so
that a point looks only at the features that reach its cell, and skips after one squared
distance those that do not reach the point itself (on the 4 D cube of the 330 um paper bed
0.42 against 0.78 us per point, the same sizes to the last bit).

Every feature is a circle (a point is a circle of radius 0): at a distance d from it the size
is either a *threshold*, ``s0`` up to ``dist_min`` and growing by ``grading`` per unit distance
beyond, or a *film*, ``s0 (h0 + ((b + d)^2 - a^2) / (2 R*))`` (``s0`` times the width of the gas
film between two spheres at a distance d beyond the radius b, R* = R1 R2 / (R1 + R2)). A feature
may act in the gas or in the spheres only (each with the sphere surfaces, their boundary): where
a point is, is decided from the spheres themselves. The size at a point is the smallest over
the features, ``gas_size`` in the gas, and ``far``, and never below ``min_size``. Distances are
exact (gmsh's Distance field samples curves at a fixed number of points). All lengths in D.
"""

import ctypes
from typing import NamedTuple

import numpy as np
from numba import carray, cfunc, njit, types

#: columns of one feature row: centre (3), unit axis (3), radius, kind, s0, dist_min, grading,
#: region (:data:`REGIONS`), the film's h0, a^2, b, 2 R*, and the square of the feature's
#: reach (filled by :meth:`SizeField.buffer`: beyond it the size is above ``far``)
_CX, _NX, _RHO, _KIND, _S0, _DM = 0, 3, 6, 7, 8, 9
_GRADE, _REGION, _H0, _A2, _B, _TWO_RSTAR, _REACH2 = 10, 11, 12, 13, 14, 15, 16
_NCOL = 17
#: the reach test is taken to a size this much (relative) above ``far`` and widened by as much,
#: so that rounding never drops a feature whose size at the point is still below ``far``
_REACH_MARGIN = 1e-6
_HEAD = 16
_THRESHOLD, _FILM = 0.0, 1.0
#: where a feature acts: everywhere, in the gas, in the spheres (each with the sphere surfaces)
REGIONS = {"all": 0.0, "gas": 1.0, "solid": 2.0}
_GAS, _SOLID = REGIONS["gas"], REGIONS["solid"]


class FilmShape(NamedTuple):
    """The film of :meth:`SizeField.film`: width ``h0`` at the circle, neck radius ``a``, cap
    radius ``b`` and equivalent radius ``rstar`` (all in D)."""

    h0: float
    a: float
    b: float
    rstar: float


class SizeField:
    """Element sizes (D) from circles, points and the gas, compiled into one buffer that
    :func:`install` hands to gmsh. ``far``: the largest size; ``min_size``: the smallest;
    ``gas_size``: the largest size in the gas (None: ``far``); ``spheres``: centres (n x 3)
    and radii (n,) that decide what is gas."""

    def __init__(
        self,
        far: float,
        min_size: float,
        spheres: tuple[np.ndarray, np.ndarray],
        gas_size: float | None = None,
    ) -> None:
        self.far, self.min_size, self.gas_size = float(far), float(min_size), gas_size
        self.centres = np.asarray(spheres[0], float).reshape(-1, 3)
        self.radii = np.asarray(spheres[1], float).ravel()
        self._rows: list[np.ndarray] = []

    def threshold(
        self,
        centres: np.ndarray,
        size: float | np.ndarray,
        dist_min: float | np.ndarray,
        grading: float,
        axes: np.ndarray | None = None,
        radius: float | np.ndarray = 0.0,
        region: str = "all",
    ) -> None:
        """``size`` within ``dist_min`` of each circle (centre, unit axis, radius; points when
        ``radius`` is 0), growing by ``grading`` per unit distance beyond it; in ``region`` (a
        key of :data:`REGIONS`)."""
        self._add(centres, axes, radius, _THRESHOLD, size, dist_min, grading, region)

    def film(
        self,
        centres: np.ndarray,
        factor: float,
        shape: "FilmShape | tuple",
        axes: np.ndarray | None = None,
        radius: float | np.ndarray = 0.0,
        region: str = "all",
    ) -> None:
        """``factor`` x the film width h0 + ((b + d)^2 - a^2) / (2 R*) at a distance d from each
        circle (``shape``: :class:`FilmShape` (h0, a, b, R*), in D)."""
        h0, a, b, rstar = shape
        n = len(np.asarray(centres).reshape(-1, 3))
        extra = np.tile([h0, a * a, b, 2.0 * rstar], (n, 1))
        self._add(centres, axes, radius, _FILM, factor, 0.0, 0.0, region, extra)

    def _add(self, centres, axes, radius, kind, s0, dm, grading, region, extra=None) -> None:
        c = np.asarray(centres, float).reshape(-1, 3)
        n = len(c)
        if n == 0:
            return
        rows = np.zeros((n, _NCOL))
        rows[:, _CX : _CX + 3] = c
        rows[:, _NX : _NX + 3] = (
            np.tile([0.0, 0.0, 1.0], (n, 1)) if axes is None else np.asarray(axes, float)
        )
        rows[:, _RHO] = radius
        rows[:, _KIND] = kind
        rows[:, _S0] = np.maximum(s0, self.min_size)
        rows[:, _DM] = dm
        rows[:, _GRADE] = grading
        rows[:, _REGION] = REGIONS[region]
        if extra is not None:
            rows[:, _H0:_REACH2] = extra
        self._rows.append(rows)

    def _reach(self, rows: np.ndarray, far: float | None = None) -> np.ndarray:
        """Distance from a circle's centre beyond which the row's size is at least ``far``
        (default: the field's)."""
        far, s0 = self.far if far is None else far, rows[:, _S0]
        thr = rows[:, _DM] + (far - s0) / np.maximum(rows[:, _GRADE], 1e-300)
        w = (far / s0 - rows[:, _H0]) * rows[:, _TWO_RSTAR] + rows[:, _A2]
        film = np.sqrt(np.maximum(w, 0.0)) - rows[:, _B]
        is_threshold = rows[:, _KIND] == _THRESHOLD
        d = np.where(is_threshold, thr, film)
        with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 in threshold rows
            at_rim = s0 * (rows[:, _H0] + (rows[:, _B] ** 2 - rows[:, _A2]) / rows[:, _TWO_RSTAR])
        smallest = np.where(is_threshold, s0, at_rim)
        return np.where(smallest < far, rows[:, _RHO] + np.maximum(d, 0.0), -1.0)

    def buffer(self, lo: float, hi: float) -> np.ndarray:
        """Everything the compiled size function needs, for points in [lo, hi]^3."""
        rows = np.vstack(self._rows) if self._rows else np.zeros((0, _NCOL))
        reach = self._reach(rows)
        rows = rows[reach >= 0.0]
        reach = reach[reach >= 0.0]
        # the reach test uses the reach to a size a little above far, so that no rounding
        # near far can skip a size below it
        skip = self._reach(rows, self.far * (1.0 + _REACH_MARGIN))
        rows[:, _REACH2] = (skip * (1.0 + _REACH_MARGIN)) ** 2
        cell = _cell_size(reach, hi - lo)
        nx = max(1, int(np.ceil((hi - lo) / cell)))
        c_start, c_items = _bin(rows[:, :3], reach, lo, cell, nx)
        s_start, s_items = _bin(self.centres, self.radii, lo, cell, nx)
        head = np.zeros(_HEAD)
        parts = [head, rows.ravel(), c_start, c_items, np.c_[self.centres, self.radii].ravel()]
        parts += [s_start, s_items]
        offsets = np.cumsum([0] + [len(p) for p in parts])
        head[0] = offsets[-1]
        head[1], head[2] = len(rows), offsets[1]
        head[3], head[4], head[5] = lo, cell, nx
        head[6], head[7] = offsets[2], offsets[3]
        head[8], head[9] = len(self.radii), offsets[4]
        head[10], head[11] = offsets[5], offsets[6]
        head[12] = self.gas_size if self.gas_size is not None else self.far
        head[13], head[14] = self.far, self.min_size
        return np.concatenate(parts)


def _cell_size(reach: np.ndarray, width: float) -> float:
    """Edge (D) of the grid's cells: a third of the features' median reach (a point's cell then
    lists about twice the features that reach it; a cell as large as the reach lists four to
    five times as many), no smaller than 1e-3 of the grid and such that the lists and the
    cells' starts stay below :data:`_MAX_ITEMS` entries."""
    if not len(reach):
        return max(0.25, 1e-3 * width)
    cell = max(float(np.median(reach)) / 3.0, 1e-3 * width)
    while cell < width:
        across = width / cell + 1.0
        span = np.minimum(2.0 * reach / cell + 2.0, across)  # cells per axis
        # the lists' entries and the two CSR starts (features, spheres), one per cell
        if np.sum(span**3) + 2.0 * across**3 <= _MAX_ITEMS:
            break
        cell *= 1.25
    return cell


#: the most entries of the feature lists and cell starts (float64: 8 bytes each)
_MAX_ITEMS = 4_000_000


def _bin(centres: np.ndarray, reach: np.ndarray, lo: float, cell: float, nx: int):
    """CSR lists (start, items; float64) of the objects whose ball (centre, reach) touches
    each cell of the grid, each list in increasing object order."""
    centres, reach = np.asarray(centres, float).reshape(-1, 3), np.asarray(reach, float)
    i0 = np.clip(np.floor((centres - reach[:, None] - lo) / cell).astype(np.int64), 0, nx - 1)
    i1 = np.clip(np.floor((centres + reach[:, None] - lo) / cell).astype(np.int64), 0, nx - 1)
    span = i1 - i0 + 1  # each object's block of cells
    counts = np.prod(span, axis=1)
    obj = np.repeat(np.arange(len(centres)), counts)
    k = np.arange(len(obj)) - np.repeat(np.cumsum(counts) - counts, counts)  # in its block
    di, rest = np.divmod(k, span[obj, 1] * span[obj, 2])
    dj, dm = np.divmod(rest, span[obj, 2])
    cells = ((i0[obj, 0] + di) * nx + i0[obj, 1] + dj) * nx + i0[obj, 2] + dm
    start = np.zeros(nx**3 + 1)
    start[1:] = np.cumsum(np.bincount(cells, minlength=nx**3))
    return start, obj[np.argsort(cells, kind="stable")].astype(float)


@njit(cache=True, error_model="numpy")
def size_at(buf: np.ndarray, x: float, y: float, z: float) -> float:
    """The element size (D) at (x, y, z) from a :meth:`SizeField.buffer`."""
    n_rows_off = int(buf[2])
    lo, cell, nx = buf[3], buf[4], int(buf[5])
    c_start, c_items = int(buf[6]), int(buf[7])
    s_off, s_start, s_items = int(buf[9]), int(buf[10]), int(buf[11])
    gas_size, far, min_size = buf[12], buf[13], buf[14]
    i = min(max(int(np.floor((x - lo) / cell)), 0), nx - 1)
    j = min(max(int(np.floor((y - lo) / cell)), 0), nx - 1)
    m = min(max(int(np.floor((z - lo) / cell)), 0), nx - 1)
    c = (i * nx + j) * nx + m
    # gas: inside no sphere; solid: inside or on one (the sphere surfaces count as both, like
    # gmsh's IncludeBoundary)
    gas, solid = True, False
    for q in range(int(buf[s_start + c]), int(buf[s_start + c + 1])):
        k = int(buf[s_items + q])
        p = s_off + 4 * k
        dx, dy, dz = x - buf[p], y - buf[p + 1], z - buf[p + 2]
        r2, R2 = dx * dx + dy * dy + dz * dz, buf[p + 3] * buf[p + 3]
        if r2 < R2 * (1.0 + 1e-6):
            solid = True
            if r2 < R2 * (1.0 - 1e-6):
                gas = False
                break
    size = gas_size if gas else far
    for q in range(int(buf[c_start + c]), int(buf[c_start + c + 1])):
        k = int(buf[c_items + q])
        p = n_rows_off + _NCOL * k
        region = buf[p + _REGION]
        if (region == _GAS and not gas) or (region == _SOLID and not solid):
            continue
        vx, vy, vz = x - buf[p], y - buf[p + 1], z - buf[p + 2]
        v2 = vx * vx + vy * vy + vz * vz
        if v2 > buf[p + _REACH2]:  # beyond its reach the feature's size is above far
            continue
        ax = vx * buf[p + 3] + vy * buf[p + 4] + vz * buf[p + 5]
        rho = np.sqrt(max(v2 - ax * ax, 0.0))
        d = np.sqrt((rho - buf[p + _RHO]) ** 2 + ax * ax)
        if buf[p + _KIND] == _THRESHOLD:
            s = buf[p + _S0] + buf[p + _GRADE] * max(d - buf[p + _DM], 0.0)
        else:
            s = buf[p + _S0] * (
                buf[p + _H0] + ((buf[p + _B] + d) ** 2 - buf[p + _A2]) / buf[p + _TWO_RSTAR]
            )
        size = min(size, s)
    return max(min(size, far), min_size)


@njit(cache=True)
def sizes_at(buf: np.ndarray, points: np.ndarray) -> np.ndarray:
    """:func:`size_at` at every column of ``points`` (3 x n, D)."""
    out = np.empty(points.shape[1])
    for n in range(points.shape[1]):
        out[n] = size_at(buf, points[0, n], points[1, n], points[2, n])
    return out


_SIGNATURE = types.double(
    types.intc, types.intc, types.double, types.double, types.double, types.double, types.voidptr
)


@cfunc(_SIGNATURE, cache=True)
def _callback(dim, tag, x, y, z, lc, data):  # noqa: ARG001 - gmsh's signature
    head = carray(data, (_HEAD,), np.float64)
    buf = carray(data, (int(head[0]),), np.float64)
    return min(lc, size_at(buf, x, y, z))


def install(buffer: np.ndarray) -> None:
    """Make ``buffer`` (:meth:`SizeField.buffer`, kept alive by the caller until the mesh is
    generated) the size of gmsh's current model."""
    import gmsh

    ierr = ctypes.c_int()
    gmsh.lib.gmshModelMeshSetSizeCallback(
        ctypes.c_void_p(_callback.address),
        buffer.ctypes.data_as(ctypes.c_void_p),
        ctypes.byref(ierr),
    )
    if ierr.value != 0:
        raise RuntimeError(gmsh.logger.getLastError())


def uninstall() -> None:
    """Remove the size callback of gmsh's current model."""
    import gmsh

    gmsh.model.mesh.removeSizeCallback()
