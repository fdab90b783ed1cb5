"""Same inputs, same numbers: the mesh and k of a cube, the pour on any number of threads, and
Ctrl-C while gmsh meshes."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest


def test_same_cube_gives_the_same_mesh_and_bit_identical_k():
    """Meshed twice, one SC cell has the same elements and the same k to the last bit (with
    gmsh on two threads the element count changed from run to run)."""
    from particlebed.conduction import ConditionGrid
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
    from particlebed.conduction.study import cube_conductivity
    from particlebed.physics.solid import silica

    mat = silica()
    geom = lattice_cube("sc", 330e-6, mat, 1)
    res = RESOLUTIONS["quick"].scaled(4.0)  # coarse: about 19,000 tetrahedra
    meshes = [build_mesh(geom, res) for _ in range(2)]
    assert meshes[0].n_elements == meshes[1].n_elements
    assert np.array_equal(meshes[0].tets, meshes[1].tets)
    assert np.array_equal(meshes[0].points, meshes[1].points)
    k = [
        cube_conductivity(geom, mat, ConditionGrid((300.15,), (101325.0,)), mesh=m)[0].cases[0]
        for m in meshes
    ]
    assert k[0].k_sg_W_mK == k[1].k_sg_W_mK and k[0].k_s_W_mK == k[1].k_s_W_mK


_MESH_SCRIPT = """
from particlebed.conduction.geometry import lattice_cube
from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
from particlebed.physics.solid import silica

geom = lattice_cube("fcc", 330e-6, silica(), 1)
print("meshing", flush=True)
build_mesh(geom, RESOLUTIONS["quick"])  # about 30 s on one core
print("meshed", flush=True)
"""


def test_ctrl_c_stops_meshing_at_once():
    """SIGINT while gmsh meshes ends the process within a second or two (it used to mesh on
    for as long as gmsh took, about 20 s on the README's first command)."""
    p = subprocess.Popen([sys.executable, "-c", _MESH_SCRIPT], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "meshing"
        time.sleep(1.0)  # inside gmsh by now
        t0 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        rc = p.wait(timeout=5)
        assert time.perf_counter() - t0 < 3.0
        assert rc != 0 and "meshed" not in p.stdout.read()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_pour_does_not_depend_on_the_thread_count(short_pour):
    """The same pour on one and on two numba threads gives the same bed, bit for bit (with one
    force buffer per thread the summation order, and so the bed, followed the thread count:
    bulk density 0.512 against 0.565 on a tiny box)."""
    import numba

    from particlebed.dem import PourSimulation

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here")
    cfg = short_pour()
    before = numba.get_num_threads()
    beds = []
    try:
        for n in (1, 2):
            numba.set_num_threads(n)
            beds.append(PourSimulation(cfg).run(progress=False).packing)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(beds[0].positions_m, beds[1].positions_m)
    assert np.array_equal(beds[0].radii_m, beds[1].radii_m)


def test_surface_meshes_in_one_or_two_processes_give_the_same_mesh():
    """The surfaces are meshed in two fixed halves, one in a forked copy: on two processes at
    once or on one after the other, the mesh is the same, node for node; other process counts
    are refused."""
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
    from particlebed.errors import ParameterError
    from particlebed.physics.solid import silica

    geom = lattice_cube("bcc", 330e-6, silica(), 1)
    res = RESOLUTIONS["quick"].scaled(3.0)
    one, two = (build_mesh(geom, res, processes=p) for p in (1, 2))
    assert one.n_elements == two.n_elements > 1000
    assert np.array_equal(one.tets, two.tets) and np.array_equal(one.points, two.points)
    assert np.array_equal(one.interface, two.interface)
    with pytest.raises(ParameterError, match="processes"):
        build_mesh(geom, res, processes=3)


def test_the_core_the_forked_copy_frees_gets_its_work_once(monkeypatch, tmp_path):
    """``when_a_core_frees`` runs once, in another thread, after the forked copy has done its
    half (each surface it meshed is a line in a file), and the mesh is the same with it."""
    import os
    import threading

    from particlebed.conduction import mesh as M
    from particlebed.conduction import mesh_process
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.physics.solid import silica

    done = tmp_path / "meshed_by_the_copy"
    surface_mesh = M._surface_mesh

    def noted(surface):  # called in the copy only
        out = surface_mesh(surface)
        with open(done, "a") as fh:
            fh.write(f"{os.getpid()}\n")
        return out

    monkeypatch.setattr(M, "_surface_mesh", noted)
    calls = []

    def hook():
        on_main = threading.current_thread() is threading.main_thread()
        calls.append((on_main, done.read_text().count("\n")))

    geom = lattice_cube("bcc", 330e-6, silica(), 1)
    res = M.RESOLUTIONS["quick"].scaled(3.0)
    with_hook = M.build_mesh(geom, res, processes=2, when_a_core_frees=hook)
    for _ in range(500):  # the thread calls it once the copy's end of the pipe has closed
        if calls:
            break
        threading.Event().wait(0.01)
    lines = done.read_text().splitlines()
    assert len(lines) > 10 and len(set(lines)) == 1 and lines[0] != str(os.getpid())
    assert calls == [(False, len(lines))] and mesh_process._when_a_core_frees is None
    assert np.array_equal(with_hook.tets, M.build_mesh(geom, res, processes=2).tets)
    assert len(calls) == 1


def test_a_failure_in_the_forked_surface_half_is_a_mesh_error(monkeypatch):
    """What goes wrong in the forked copy reaches the caller as gmsh's failures do: each retry
    of MESH_RETRIES, then one MeshError with the copy's message."""
    from particlebed.conduction import mesh as M
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.physics.solid import silica

    def broken(surface):
        raise ValueError(f"no mesh for surface {surface}")

    monkeypatch.setattr(M, "_surface_mesh", broken)  # the copy is forked: it has the patch
    geom = lattice_cube("sc", 330e-6, silica(), 1)
    with pytest.raises(M.MeshError, match="no mesh for surface"):
        M.build_mesh(geom, M.RESOLUTIONS["quick"].scaled(4.0), processes=2)


def _sc_block():
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.physics.solid import silica

    return lattice_cube("sc", 330e-6, silica(), 2)  # 2 x 2 x 2 cells: a cube of 2 D less 1e-5


def test_split_cube_in_one_or_two_processes_gives_the_same_conforming_mesh(monkeypatch):
    """A cube of 2 D or more is split at a plane and its halves meshed in two processes: on
    two at once or one after the other, the same mesh, node for node; every inner triangle is
    shared by exactly two tetrahedra and none on the plane lies on one only (the halves meet
    without a seam), the volumes fill the cube less the contacts' cylinders, as the whole
    mesh's do."""
    from particlebed.conduction import mesh as M

    monkeypatch.setattr(M, "SPLIT_MIN_EDGE_D", 1.5)
    geom = _sc_block()
    res = M.RESOLUTIONS["quick"].scaled(2.0)
    calls = []
    split = M._generate_split
    monkeypatch.setattr(M, "_generate_split", lambda *a: calls.append(1) or split(*a))
    one, two = (M.build_mesh(geom, res, processes=p) for p in (1, 2))
    assert len(calls) == 2
    assert np.array_equal(one.tets, two.tets) and np.array_equal(one.points, two.points)
    assert np.array_equal(one.interface, two.interface)
    assert np.array_equal(one.cap_triangles, two.cap_triangles)
    monkeypatch.setattr(M, "SPLIT_MIN_EDGE_D", 1e9)
    whole = M.build_mesh(geom, res)
    assert len(calls) == 2

    def faces(m, unique=False):
        t = m.tets
        f = np.sort(np.hstack([t[[0, 1, 2]], t[[0, 1, 3]], t[[0, 2, 3]], t[[1, 2, 3]]]).T, 1)
        f, counts = np.unique(f, axis=0, return_counts=True)
        return (f, counts) if unique else counts

    caps = M._contact_caps(geom, res)
    monkeypatch.setattr(M, "SPLIT_MIN_EDGE_D", 1.5)
    z = M._split_height(geom, caps, M._size_field(geom, res, caps))
    f, counts = faces(one, unique=True)
    on_plane = np.all(np.abs(one.points[2, f] - z) < 1e-9, axis=1)
    assert on_plane.sum() > 100 and np.all(counts[on_plane] == 2)

    def volume(m):
        p, t = m.points, m.tets
        a, b, c, d = (p[:, t[k]] for k in range(4))
        return np.abs(np.einsum("ij,ij->j", np.cross(b - a, c - a, axis=0), d - a)).sum() / 6

    for m in (one, whole):
        assert faces(m).max() == 2
    # the triangles seen once lie on the cube's faces and the cylinders: as many either way,
    # give or take the cube faces' triangles that the plane's curves add
    once = [int(np.sum(faces(m) == 1)) for m in (one, whole)]
    assert abs(once[0] - once[1]) < 0.05 * once[1]
    assert volume(one) == pytest.approx(volume(whole), rel=1e-4)
    assert one.n_links == whole.n_links > 0
    # and k differs by what another mesh of the same resolution gives (0.08 % / 0.002 % here)
    from particlebed.conduction import ConditionGrid
    from particlebed.conduction.study import cube_conductivity
    from particlebed.physics.solid import silica

    k = [
        cube_conductivity(geom, silica(), ConditionGrid((300.15,), (101325.0,)), mesh=m)[0].cases[0]
        for m in (one, whole)
    ]
    assert k[0].k_sg_W_mK == pytest.approx(k[1].k_sg_W_mK, rel=5e-3)
    assert k[0].k_s_W_mK == pytest.approx(k[1].k_s_W_mK, rel=1e-3)


def _meshed_whole_instead(monkeypatch, capsys, *said: str) -> None:
    """The SC block, split (SPLIT_MIN_EDGE_D 1.5) with what the test patched, is meshed whole
    instead, said on stderr (with ``said``): the mesh is the one meshed whole from the start."""
    from particlebed.conduction import mesh as M

    geom = _sc_block()
    res = M.RESOLUTIONS["quick"].scaled(2.0)
    monkeypatch.setattr(M, "SPLIT_MIN_EDGE_D", 1.5)
    fallback = M.build_mesh(geom, res)
    err = capsys.readouterr().err
    for text in ("meshing it whole", *said):
        assert text in err
    monkeypatch.setattr(M, "SPLIT_MIN_EDGE_D", 1e9)
    assert np.array_equal(fallback.tets, M.build_mesh(geom, res).tets)


def test_split_cube_with_halves_that_do_not_fit_is_meshed_whole(monkeypatch, capsys):
    """If the two halves do not fit (the merge finds a copied node moved, say), the cube is
    meshed whole."""
    from particlebed.conduction import mesh as M

    def mismatch(*_):
        raise M._SplitMismatch("the copied nodes moved")

    monkeypatch.setattr(M, "_merge_halves", mismatch)
    _meshed_whole_instead(monkeypatch, capsys)


def test_split_cube_whose_plane_does_not_match_is_meshed_whole(monkeypatch, capsys):
    """The upper half finds each of its entities on the plane among those the lower half
    handed over; one missing (here a face left out of the hand-over) is a mismatch, found in
    the forked copy, and the cube is meshed whole."""
    from particlebed.conduction import mesh as M

    plane_mesh = M._plane_mesh

    def short(faces):
        out = plane_mesh(faces)
        out[2] = out[2][1:]
        return out

    monkeypatch.setattr(M, "_plane_mesh", short)
    _meshed_whole_instead(monkeypatch, capsys, "faces")


def test_split_cube_with_a_plane_face_meshed_by_both_halves_is_meshed_whole(monkeypatch, capsys):
    """A face on the plane that neither half recognises (so each meshes it itself: a seam)
    is found by the merge, which compares the two halves' triangles on the plane; the cube is
    meshed whole."""
    import gmsh

    from particlebed.conduction import mesh as M

    plane_faces = M._plane_faces

    def one_less(z):  # the largest (the gas) left out
        return sorted(plane_faces(z), key=lambda t: gmsh.model.occ.getMass(2, t))[:-1]

    monkeypatch.setattr(M, "_plane_faces", one_less)
    _meshed_whole_instead(monkeypatch, capsys, "other triangles on the plane")


def test_split_plane_keeps_clear_of_the_spheres_and_caps(monkeypatch):
    """The plane lies in the window, cuts no sphere at less than SPLIT_ANGLE_DEG and passes no
    closer than SPLIT_SPHERE_GAP_D to one it misses, and keeps SPLIT_MIN_CLEARANCE_D from the
    extremes of every cap rim and of every circle where a side face cuts a sphere; a cube under
    SPLIT_MIN_EDGE_D is not split."""
    from particlebed.conduction import mesh as M
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.physics.solid import silica

    monkeypatch.setattr(M, "SPLIT_MIN_EDGE_D", 1.5)
    geom = _sc_block()
    res = M.MeshResolution()
    caps = M._contact_caps(geom, res)
    z = M._split_height(geom, caps, M._size_field(geom, res, caps))
    L = geom.edge_D
    assert M.SPLIT_WINDOW[0] * L <= z <= M.SPLIT_WINDOW[1] * L
    t = np.abs(z - geom.centres_D[:, 2])
    r = geom.radii_D
    cut_ok = t < r * np.cos(np.radians(M.SPLIT_ANGLE_DEG))
    miss_ok = t > r + M.SPLIT_SPHERE_GAP_D
    assert np.all(cut_ok | miss_ok)
    reach = caps["b"] * np.sqrt(1 - caps["u"][:, 2] ** 2)
    for c in (caps["cap_i"], caps["cap_j"]):
        assert np.all(np.abs(np.abs(z - c[:, 2]) - reach) >= M.SPLIT_MIN_CLEARANCE_D)
    for axis in (0, 1):  # the circles where the side faces cut spheres
        for face in (0.0, L):
            d = np.abs(geom.centres_D[:, axis] - face)
            cut = d < r
            rho = np.sqrt(r[cut] ** 2 - d[cut] ** 2)
            assert np.all(np.abs(np.abs(z - geom.centres_D[cut, 2]) - rho) >= 1e-3)
    small = lattice_cube("sc", 330e-6, silica(), 1)
    small_caps = M._contact_caps(small, res)
    assert M._split_height(small, small_caps, M._size_field(small, res, small_caps)) is None


def test_split_cube_whose_booleans_fail_is_meshed_whole(monkeypatch, capsys):
    """A boolean of the upper half of the split cube (in the forked copy) failing in
    OpenCASCADE does not end the mesh: the cube is meshed whole, and the copy's message is
    what stderr says (also when the copy has ended before the lower half hands over)."""
    from particlebed.conduction import mesh_caps

    model = mesh_caps._subgrid_model

    def fragile(g, caps, glue=True, z_range=None):
        if z_range is not None and z_range[0] > 0.0:  # the upper half
            raise Exception("OpenCASCADE exception")  # what gmsh raises
        return model(g, caps, glue, z_range)

    monkeypatch.setattr(mesh_caps, "_subgrid_model", fragile)
    _meshed_whole_instead(monkeypatch, capsys, "booleans failed: OpenCASCADE exception)")


def test_compiled_kernels_run_on_openmp_so_the_mesher_can_fork():
    """particlebed picks numba's OpenMP layer before any kernel runs: with numba's default it
    takes TBB wherever libtbb is installed (LIGGGHTS brings it), and TBB's fork handler waits
    for its workers forever, which hung the mesher's fork after a solve. A layer the user set
    is kept."""
    import os
    import subprocess
    import sys

    code = (
        "import numba, particlebed.conduction\n"
        "@numba.njit(parallel=True)\n"
        "def total(n):\n"
        "    s = 0.0\n"
        "    for i in numba.prange(n):\n"
        "        s += i\n"
        "    return s\n"
        "total(1000)\n"
        "print(numba.threading_layer())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "omp"
    env["NUMBA_THREADING_LAYER"] = "workqueue"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "workqueue", out.stderr
