"""What determines a stored result (its key) and what made it (provenance).

A study keeps its packings, meshes and cases on disk and reuses them on a rerun into the same
folder. Each is stored with a key: the hash of the canonical JSON of *everything that
determines it* (:func:`stage_key`), and with those inputs themselves, so that a mismatch can
be named ("study.gas: 'N2' -> 'He'"). The inputs are whole configuration dataclasses, less an
explicit list of fields that cannot change the stage: a field added to a configuration later
is in every key at once. Each key also holds the package version and the numerics version
of its stage (:data:`NUMERICS`).

:func:`provenance` is what every summary records besides: package and library versions, the
thread counts, and whether the results depend on them.
"""

import hashlib
import json
import os
import sys
from dataclasses import fields, is_dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from particlebed import __version__

#: Numerics version of each stored stage. Raise a stage's number with any change of code that
#: alters its results (not only its speed): stored results of that stage (and of the stages
#: built on them) are then recomputed instead of reused.
NUMERICS = {
    # 2: forces summed over a fixed number of chunks, not one per thread (the same bed on any
    # number of threads)
    # 3: kernels compiled without fastmath's reassociation, contraction and approximate
    # reciprocals (dem/_numba.py): the same bed on every x86-64 CPU
    "packing": 3,
    # 2: gmsh on one thread (deterministic); the key hashes the cube geometry itself
    # 3: curve sizes integrated to 1e-3 (gmsh's Mesh.LcIntegrationPrecision), cap fields
    # 4: the element size is one compiled function with exact distances to the rims
    # (conduction/sizing.py), not gmsh fields that sample the rim curves
    # 5: the surfaces meshed in two fixed halves, one in a forked copy (mesh._mesh_surfaces)
    # 6: subgrid booleans glued (mesh._subgrid_model): no spurious short edges
    # 7: subgrid cubes of 2 D or more split at a plane, the halves meshed in two processes
    # (mesh._generate_split; k_sg moved by up to 4.9e-5 over the full grid)
    # 8: the plane also keeps clear of the circles where the side faces cut spheres, and by at
    # least 1e-3 D (of the paper's cubes only the 23 um quick 3 D cube's plane moved)
    # 9: each half of a split cube built by its own booleans in its own process, the plane's
    # mesh made by the lower half and copied onto the upper's (mesh._generate_split)
    "mesh": 9,
    # 2: every gas element at its own Knudsen weight (no pore-size classes: k_sg -5e-4..+3e-4),
    # CG balanced with the solid pieces' coarse space, rtol 1e-7
    # 3: the V-cycle's Gauss-Seidel in two slabs at once (CG numbers the free nodes slab by
    # slab), hierarchies reused within a factor 100 (k_sg moved by up to 1.9e-6 over the full
    # grid, 4.4e-6 over --quick)
    # 4: every solve from 1/2 everywhere with its own hierarchy (no Galerkin guess from, and no
    # hierarchy of, earlier conditions); CG's inner products, the coarse solves and the
    # subgrid's inner problems in particlebed.numerics (the same k on every CPU)
    "case": 4,
    # the DEM bed's thermal network in a study (particlebed.network; study.network_case_key):
    # raise it with any change of the network's physics or solver that alters its numbers
    # 2: k_r at T0 (was T0 + 0.5 K), as the study's rows; k_eff_W_mK beside k_total_W_mK
    # 3: the gas matrix's Knudsen factor with the slit pore size 2 V / S (was 4 V / S)
    # 4: exact radical Voronoi faces (polygons, neighbours within 1 D; was 16 sampled
    # directions within 0.5 D), off-axis faces in the matrix, cells closed by the box
    # 5: the gas over each face in radial tubes, the matrix C k_g f (A/d)(A/d^2)^q in series
    # with the bodies (C, q fitted to the SC/BCC/FCC multipole solutions)
    "network": 5,
}

#: Libraries whose versions summaries record.
LIBRARIES = ("numpy", "scipy", "numba", "gmsh", "scikit-fem", "pyamg", "CoolProp")


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):  # arrays enter keys by their digest, not element by element
        a = np.ascontiguousarray(obj)
        digest = hashlib.sha256(a.tobytes()).hexdigest()[:16]
        return {"array": f"{a.dtype.str}{list(a.shape)}", "sha256": digest}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: getattr(obj, f.name) for f in fields(obj)}
    if isinstance(obj, set | frozenset):
        return sorted(obj)
    raise TypeError(f"cannot key {type(obj).__name__}")


def canonical_json(data: Any) -> str:
    """One text for equal inputs: sorted keys, no spaces, floats as their shortest repr (exact),
    tuples as lists, numpy arrays as a digest of their bytes."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), default=_jsonable)


def config_inputs(config: Any, exclude: tuple[str, ...] = ()) -> dict:
    """The fields of dataclass ``config`` (every one, less ``exclude``) as plain data."""
    return {f.name: getattr(config, f.name) for f in fields(config) if f.name not in exclude}


def material_inputs(material: Any) -> dict:
    """A solid material's data: every field but ``source`` (where it was read from)."""
    return config_inputs(material, exclude=("source",))


def stage_key(stage: str, inputs: dict) -> tuple[str, dict]:
    """(key, inputs as stored) of a result of ``stage`` (a key of :data:`NUMERICS`): the
    hash of the canonical JSON of ``inputs``, the package version and the stage's numerics."""
    full = {"stage": stage, "particlebed": __version__, "numerics": NUMERICS[stage], **inputs}
    text = canonical_json(full)
    return hashlib.sha256(text.encode()).hexdigest()[:20], json.loads(text)


#: Input sections named first when stored inputs differ (what a user sets).
_FIRST = ("study", "dem", "cube", "temperature_K", "pressure_Pa")


def differences(old: Any, new: Any, limit: int = 3) -> list[str]:
    """What differs between two stored input dicts, as ``path: old -> new`` lines (at most
    ``limit``, the configuration's own fields first; long values shortened)."""
    out: list[str] = []

    def short(v: Any) -> str:
        s = json.dumps(v, sort_keys=True)
        return s if len(s) <= 40 else s[:37] + "..."

    def walk(a: Any, b: Any, path: str) -> None:
        if isinstance(a, dict) and isinstance(b, dict):
            keys = sorted(set(a) | set(b), key=lambda k: (path != "" or k not in _FIRST, k))
            for k in keys:
                walk(a.get(k, "(none)"), b.get(k, "(none)"), f"{path}.{k}" if path else k)
        elif a != b:
            out.append(f"{path}: {short(a)} -> {short(b)}")

    walk(old if old is not None else {}, new, "")
    return out[:limit] + ([f"{len(out) - limit} more"] if len(out) > limit else [])


def versions() -> dict:
    """Versions of particlebed, Python and the numerical libraries (None where one is not
    installed)."""
    out = {"particlebed": __version__, "python": sys.version.split()[0]}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def threads() -> dict:
    """Thread counts in this process: numba's (the DEM), gmsh's, the cores."""
    from particlebed.conduction.mesh import MESH_THREADS
    from particlebed.dem import kernels

    try:
        import numba

        numba_threads = int(numba.get_num_threads())
    except Exception:  # pragma: no cover - numba is a dependency
        numba_threads = None
    return {
        "numba": numba_threads,
        "dem_force_chunks": getattr(kernels, "FORCE_CHUNKS", None),
        "gmsh": MESH_THREADS,
        "cpu_count": os.cpu_count(),
    }


def provenance(seeds: Any = None) -> dict:
    """What summaries record: versions, threads, seeds, and what the numbers depend on."""
    out = {
        "versions": versions(),
        "threads": threads(),
        "numerics": dict(NUMERICS),
        "thread_dependence": (
            "none: pours sum forces over a fixed number of chunks and gmsh meshes on one "
            "thread, so the numbers do not depend on the thread counts"
        ),
    }
    if seeds is not None:
        out["seeds"] = seeds
    return out
