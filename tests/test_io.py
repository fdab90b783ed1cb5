"""Atomic writes and the mesh cache."""

import os
import stat

import numpy as np
import pytest

from particlebed.io.atomic import atomic_path, write_json


def test_atomic_file_is_complete_or_absent_and_readable_by_others(tmp_path):
    old = os.umask(0o022)
    try:
        p = write_json(tmp_path / "a.json", {"k": 1})
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644  # as open() would make it, not mkstemp's 0600
    with pytest.raises(RuntimeError):
        with atomic_path(tmp_path / "b.json") as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.json"]


def test_mesh_cache_round_trip_and_key(tmp_path):
    from particlebed.conduction.mesh import CubeMesh
    from particlebed.io.mesh_cache import load_mesh, save_mesh

    m = CubeMesh(
        points=np.random.default_rng(0).random((3, 5)),
        tets=np.array([[0], [1], [2], [3]]),
        solid=np.array([True]),
        interface=np.zeros((3, 0), np.int64),
        bottom=np.array([0]),
        top=np.array([4]),
        edge_D=2.0,
        diameter_m=1e-4,
        timings_s={"mesh": 1.5},
    )
    save_mesh(m, tmp_path / "m.npz", "key A")
    back = load_mesh(tmp_path / "m.npz", "key A")
    assert load_mesh(tmp_path / "m.npz", "key B") is None
    assert load_mesh(tmp_path / "none.npz", "key A") is None
    np.testing.assert_array_equal(back.points, m.points)
    np.testing.assert_array_equal(back.tets, m.tets)
    assert (back.edge_D, back.diameter_m, back.timings_s) == (2.0, 1e-4, {"mesh": 1.5})
