"""The stages of a cube solve, each replaceable: mesher, mesh store and solver.

:class:`CubePipeline` is what ``conductivity``, ``solve_cube``, ``solve_cubes`` and a study
(``particlebed.study.run_study``) run for each cube: mesh it (or reload the mesh that a killed
run left for the same key), then solve its conditions. Its stages are plain callables with the
signatures of :func:`~particlebed.conduction.mesh.build_mesh`,
:func:`~particlebed.conduction.mesh_store.load_mesh` /
:func:`~particlebed.conduction.mesh_store.save_mesh` and
:func:`~particlebed.conduction.study.cube_conductivity`, so that a test (or a user with another
mesher) passes its own instead of patching this package::

    fake = CubePipeline(mesher=lambda geometry, resolution, **_: my_mesh)
    conductivity(source, conditions, options, pipeline=fake)
"""

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from particlebed.conduction import mesh_store
from particlebed.conduction.geometry import CubeGeometry
from particlebed.conduction.mesh import CubeMesh, build_mesh
from particlebed.conduction.options import CubeOptions
from particlebed.conduction.study import ConductivityResult, cube_conductivity
from particlebed.physics import gas as gas_library
from particlebed.physics.conditions import ConditionGrid
from particlebed.physics.solid import SolidMaterial


@dataclass(frozen=True)
class MeshInfo:
    """How a cube's mesh was obtained: ``reused`` (from the store), ``mesh_s`` (meshing time,
    0 when reused) and its ``n_elements``."""

    reused: bool
    mesh_s: float
    n_elements: int


@dataclass(frozen=True)
class CubePipeline:
    """Mesher, mesh store and solver of a cube (module docstring). ``mesher(geometry,
    resolution, when_a_core_frees=...) -> CubeMesh``; ``load_mesh(path, key) -> CubeMesh |
    None`` and ``save_mesh(mesh, path, key)``; ``solver(geometry, material, conditions,
    options, mesh=..., progress=..., on_case=...) -> (ConductivityResult, problem)``."""

    mesher: Callable[..., CubeMesh] = build_mesh
    load_mesh: Callable[[Path, str], CubeMesh | None] = mesh_store.load_mesh
    save_mesh: Callable[[CubeMesh, Path, str], object] = mesh_store.save_mesh
    solver: Callable[..., tuple] = cube_conductivity
    #: called when the mesher's forked copy leaves a core idle: CoolProp's import, whose lock
    #: held up the Python work when it ran before the fork
    when_a_core_frees: Callable[[], None] | None = gas_library.preload

    def mesh(
        self,
        geometry: CubeGeometry,
        options: CubeOptions,
        stored_at: Path | None = None,
        key: str | None = None,
        say: Callable[[str], None] | None = None,
    ) -> tuple[CubeMesh, MeshInfo]:
        """The cube's mesh: reloaded from ``stored_at`` if a file there was made for ``key``,
        else meshed now (and, with ``stored_at``, saved there for a resumed run). ``say``
        gets one line before meshing (gmsh gives no progress)."""
        if stored_at is not None:
            mesh = self.load_mesh(stored_at, key)
            if mesh is not None:
                return mesh, MeshInfo(True, 0.0, mesh.n_elements)
        if say is not None:
            res = options.resolution if isinstance(options.resolution, str) else "custom"
            say(
                f"meshing the {geometry.edge_D:.3g} D cube ({len(geometry.radii_D)} spheres, "
                f"{len(geometry.contacts)} necks, {res} resolution; gmsh gives no progress, the "
                "longest stage of a run)"
            )
        t0 = time.perf_counter()
        kw = {} if self.when_a_core_frees is None else {"when_a_core_frees": self.when_a_core_frees}
        mesh = self.mesher(geometry, options.mesh_resolution(), **kw)
        if stored_at is not None:
            self.save_mesh(mesh, stored_at, key)
        return mesh, MeshInfo(False, time.perf_counter() - t0, mesh.n_elements)

    def solve(
        self,
        geometry: CubeGeometry,
        material: SolidMaterial,
        conditions: ConditionGrid,
        options: CubeOptions,
        mesh: CubeMesh | None = None,
        **run,
    ) -> tuple[ConductivityResult, object, MeshInfo]:
        """Mesh (:meth:`mesh`; ``run`` may hold its ``stored_at``, ``key`` and ``say``) unless
        ``mesh`` is given, then solve every condition (the solver's ``progress`` and
        ``on_case`` in ``run``). The result's ``timings_s["total"]`` includes the meshing."""
        store = {k: run.pop(k) for k in ("stored_at", "key", "say") if k in run}
        if mesh is None:
            mesh, info = self.mesh(geometry, options, **store)
        else:
            info = MeshInfo(True, 0.0, mesh.n_elements)
        result, problem = self.solver(geometry, material, conditions, options, mesh=mesh, **run)
        if info.mesh_s and isinstance(result, ConductivityResult):
            total = result.timings_s.get("total", 0.0) + info.mesh_s
            result = replace(result, timings_s={**result.timings_s, "total": total})
        return result, problem, info


#: The pipeline of every cube function that is given none.
DEFAULT_PIPELINE = CubePipeline()
