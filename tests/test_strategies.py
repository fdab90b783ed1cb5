"""The extension points as strategies: a gas model added by one class and one registry line
is used by the FEM cube and by the network alike, and the linear solvers agree."""

from dataclasses import dataclass

import numpy as np
import pytest

from particlebed.conduction.geometry import lattice_cube
from particlebed.conduction.linear_solvers import AmgConjugateGradients, get_linear_solver
from particlebed.conduction.mesh import MeshResolution, build_mesh
from particlebed.conduction.solver import ConductionProblem
from particlebed.conduction.study import gas_pore_size
from particlebed.errors import ParameterError
from particlebed.numerics import DirectCholesky
from particlebed.physics import gas_models
from particlebed.physics.gas_models import GAS_MODELS, GasModel, KnudsenGas

KNUDSEN = KnudsenGas()


@dataclass(frozen=True)
class DoubledJump(GasModel):
    """A toy model: the Knudsen model with the jump distance doubled everywhere. Its answers
    are known without it: the Knudsen model's at 2 g."""

    name: str = "doubled"
    help: str = "doubled (a test model)"
    interface_jump: bool = False

    def element_conductivity(self, k_g, pore_size, jump_distance):
        return KNUDSEN.element_conductivity(k_g, pore_size, 2.0 * jump_distance)

    def film_length(self, width, pore_size, jump_distance):
        return KNUDSEN.film_length(width, pore_size, 2.0 * jump_distance)

    def gap_jump_distance(self, jump_distance):
        return 2.0 * jump_distance

    def matrix_factor(self, pore_size, jump_distance):
        return KNUDSEN.matrix_factor(pore_size, 2.0 * jump_distance)


@pytest.fixture
def doubled(monkeypatch):
    """The toy model, registered by its one line (and gone after the test)."""
    monkeypatch.setitem(GAS_MODELS, "doubled", DoubledJump())
    return "doubled"


@pytest.fixture(scope="module")
def sc_cell():
    """One SC cell with necks a/R = 0.05 as subgrid contacts, its mesh and its pore sizes."""
    geom = lattice_cube("sc", 330e-6, None, 1, neck=0.05)
    mesh = build_mesh(geom, MeshResolution(far_size_D=0.2, gas_size_D=None, contacts="subgrid"))
    return geom, mesh, gas_pore_size(geom, mesh)


def test_a_registered_gas_model_is_known_by_name(doubled):
    assert gas_models.get_gas_model(doubled) is GAS_MODELS["doubled"]
    assert "doubled (a test model)" in gas_models.gas_model_help()
    with pytest.raises(ParameterError, match="gas_model.*one of knudsen, jump, doubled"):
        gas_models.get_gas_model("tripled")


def test_fem_uses_a_registered_gas_model(doubled, sc_cell):
    """The FEM cube (gas elements and subgrid caps) solved with the toy model gives the
    Knudsen model's k at twice the jump distance, and less than the Knudsen model at g."""
    _, mesh, pore = sc_cell
    ks, kg, g = 1.4, 0.026, 2e-6
    p = ConductionProblem(mesh, pore_size_D=pore)
    toy = p.solve(ks, kg, None, rtol=1e-11, jump_distance_m=g, gas_model=doubled).k_W_mK
    at_2g = p.solve(ks, kg, None, rtol=1e-11, jump_distance_m=2 * g, gas_model="knudsen").k_W_mK
    at_g = p.solve(ks, kg, None, rtol=1e-11, jump_distance_m=g, gas_model="knudsen").k_W_mK
    assert toy == pytest.approx(at_2g, rel=1e-9)
    assert toy < at_g * (1 - 1e-3)


def test_network_uses_a_registered_gas_model(doubled):
    """Every pathway of the network's pair conductance (inner film, outer film, matrix) with
    the toy model equals the Knudsen model's at 2 g."""
    from particlebed.network.api import pair_geometry
    from particlebed.physics.solid import load_material
    from particlebed.structure.lattice import lattice_packing

    packing = lattice_packing("sc", 330e-6, (3, 3, 3))
    geom = pair_geometry(packing, load_material("silica"))
    ks, kg, g = 1.4, 0.026, 2e-6
    from particlebed.network.conductances import pair_conductances

    toy = pair_conductances(geom, ks, kg, g, gas_model=doubled)
    ref = pair_conductances(geom, ks, kg, 2 * g, gas_model="knudsen")
    np.testing.assert_allclose(toy.total_W_K, ref.total_W_K, rtol=1e-6)
    np.testing.assert_allclose(toy.matrix_W_K, ref.matrix_W_K, rtol=1e-12)


@pytest.mark.parametrize("gas", [False, True])
def test_direct_and_amg_solvers_agree(sc_cell, gas):
    """The direct Cholesky strategy and CG with AMG (our compiled V-cycle and pyamg's own)
    give the same k on the same cube, in vacuum and with gas."""
    _, mesh, pore = sc_cell
    args = (1.4, 0.026 if gas else 0.0, None)
    k = {}
    for name, solver in [
        ("amg", AmgConjugateGradients()),
        ("pyamg", AmgConjugateGradients(vcycle="pyamg")),
        ("direct", DirectCholesky()),
    ]:
        p = ConductionProblem(mesh, pore_size_D=pore, solver=solver)
        sol = p.solve(*args, rtol=1e-12, jump_distance_m=1e-6 if gas else None)
        k[name] = sol.k_W_mK
        if name == "direct":
            assert sol.iterations == 0
    assert k["pyamg"] == pytest.approx(k["amg"], rel=1e-9)
    assert k["direct"] == pytest.approx(k["amg"], rel=1e-9)


def test_solver_choices_are_checked():
    assert isinstance(get_linear_solver("direct"), DirectCholesky)
    with pytest.raises(ParameterError, match="solver.*amg-cg, direct"):
        get_linear_solver("gauss")
    with pytest.raises(ParameterError, match="vcycle"):
        AmgConjugateGradients(vcycle="w")
    with pytest.raises(ParameterError, match="solver setting"):
        AmgConjugateGradients(tolerance=1)


def test_direct_solver_refuses_a_large_system(sc_cell):
    _, mesh, pore = sc_cell
    p = ConductionProblem(mesh, pore_size_D=pore, solver=DirectCholesky(max_unknowns=10))
    with pytest.raises(ParameterError, match="amg-cg above 10 unknowns"):
        p.solve(1.4, 0.0, None)


def test_network_takes_a_solver_strategy():
    """The network solved by the direct strategy gives the k of its AMG-CG solve."""
    from particlebed.network import network_conductivity
    from particlebed.structure.lattice import lattice_packing

    packing = lattice_packing("sc", 330e-6, (4, 4, 4))
    amg = network_conductivity(packing, keep_fields=False).cases[0]
    direct = network_conductivity(packing, solver=DirectCholesky(), keep_fields=False).cases[0]
    assert direct.solver == "direct"
    assert direct.k_sg_W_mK == pytest.approx(amg.k_sg_W_mK, rel=1e-9)
