"""A cube mesh kept on disk between the runs of a resumable study (numpy ``.npz``).

Meshing a 4 D cube of a random bed takes minutes; a study killed during its solves reloads
the mesh instead of meshing again. The file records the key it was made for (geometry and
resolution); :func:`load_mesh` returns None for a file of another key, a half-written file
never exists (atomic write).
"""

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from particlebed.conduction.mesh import CubeMesh
from particlebed.conduction.subgrid import ContactPair
from particlebed.io.atomic import atomic_path

_ARRAYS = ("points", "tets", "solid", "interface", "bottom", "top")
#: The subgrid contacts' arrays (None in a mesh with resolved contacts).
_SUBGRID = (
    "cap_triangles",
    "cap_of_triangle",
    "links",
    "link_class",
    "link_weight",
    "link_neck_weight",
    "link_shift",
)


def save_mesh(mesh: CubeMesh, path: str | Path, key: str) -> Path:
    """Write ``mesh`` with its ``key`` (any string identifying what it meshes) atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(
                fh,
                **{k: getattr(mesh, k) for k in _ARRAYS},
                **{k: getattr(mesh, k) for k in _SUBGRID if getattr(mesh, k) is not None},
                meta=json.dumps(
                    {
                        "key": key,
                        "edge_D": mesh.edge_D,
                        "diameter_m": mesh.diameter_m,
                        "timings_s": mesh.timings_s,
                        "contact_classes": [asdict(c) for c in mesh.contact_classes],
                    }
                ),
            )
    return Path(path)


def load_mesh(path: str | Path, key: str) -> CubeMesh | None:
    """The mesh saved at ``path`` for ``key``; None if there is none or it is for another key."""
    p = Path(path)
    if not p.is_file():
        return None
    with np.load(p, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        if meta["key"] != key:
            return None
        arrays = {k: np.array(z[k]) for k in _ARRAYS}
        arrays.update({k: np.array(z[k]) for k in _SUBGRID if k in z.files})
    classes = tuple(ContactPair(**c) for c in meta.get("contact_classes", []))
    return CubeMesh(
        **arrays,
        contact_classes=classes,
        edge_D=meta["edge_D"],
        diameter_m=meta["diameter_m"],
        timings_s=meta["timings_s"],
    )
