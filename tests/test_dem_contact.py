"""DEM contact law and integrator against closed forms and an independent ODE solution."""

from dataclasses import replace
from math import log, pi, sqrt

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from particlebed.dem import PackingConfig, PourSimulation
from particlebed.errors import ParameterError
from particlebed.physics.solid import silica

D = 330e-6
R = D / 2


def make(restitution=0.7, friction=0.3, cohesion_a=0.0, softening=1000.0, g=0.0, n=2, **kw):
    mat = silica()
    mat = replace(mat, restitution=restitution, friction=friction)
    cfg = PackingConfig(
        diameter_m=D,
        n_particles=n,
        box_D=(10, 10, 10),
        softening=softening,
        cohesion_a=cohesion_a,
        gravity_m_s2=g,
        **kw,
    )
    return PourSimulation(cfg, mat, sort_particles=False)  # the tests follow particle k


def e_star(sim):
    return sim.p[0]


def test_hertz_elastic_collision_max_overlap_and_duration():
    """e = 1 head-on impact: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) and contact time
    2.868 (m*^2 / (R* E*^2 v))^(1/5) (Hertz; Johnson, Contact Mechanics, 11.4)."""
    sim = make(restitution=1.0)
    v = 0.5
    c = np.array([5 * D, 5 * D, 5 * D])
    sim.place(
        np.array([c - [R + 1e-9, 0, 0], c + [R + 1e-9, 0, 0]]),
        np.array([[v / 2, 0, 0], [-v / 2, 0, 0]]),
    )
    m_eff = sim.mass[0] / 2
    r_eff = R / 2
    es = e_star(sim)
    t_c = 2.868 * (m_eff**2 / (r_eff * es**2 * v)) ** 0.2
    dmax, touching, t_on = 0.0, False, None
    for _ in range(int(3 * t_c / sim.dt)):
        sim.advance(1)
        gap = np.linalg.norm(sim.x[1] - sim.x[0]) - D
        if gap < 0 and not touching:
            touching, t_on = True, sim.t
        if touching and gap >= 0:
            t_off = sim.t
            break
        dmax = max(dmax, -gap)
    expect = (15 * m_eff * v**2 / (16 * es * sqrt(r_eff))) ** 0.4
    assert dmax == pytest.approx(expect, rel=0.01)
    assert t_off - t_on == pytest.approx(t_c, rel=0.02)
    vrel = sim.v[1, 0] - sim.v[0, 0]
    assert vrel == pytest.approx(v, rel=1e-3)  # elastic


def ode_restitution(sim, v, kc=0.0):
    """Coefficient of restitution of the physics.md normal law, integrated with scipy."""
    es, beta = sim.p[0], sim.p[2]
    m_eff, r_eff = sim.mass[0] / 2, R / 2

    def rhs(t, y):
        delta, ddot = y
        srd = sqrt(max(r_eff * delta, 0.0))
        kn = 4 / 3 * es * srd
        gn = -2 * sqrt(5 / 6) * beta * sqrt(2 * es * srd * m_eff)
        area = pi * (2 * (R / 1) * delta / 2) if kc else 0.0  # unused for kc = 0
        f = kn * delta + gn * ddot - kc * area
        return [ddot, -f / m_eff]

    def leave(t, y):
        return y[0]

    leave.terminal, leave.direction = True, -1
    sol = solve_ivp(rhs, (0, 1.0), [1e-15, v], events=leave, rtol=1e-10, atol=1e-16, max_step=1e-7)
    return -sol.y_events[0][0][1] / v


def test_damped_collision_matches_ode():
    """Engine restitution equals an independent ODE integration of the same law."""
    sim = make(restitution=0.7)
    v = 0.3
    c = np.array([5 * D, 5 * D, 5 * D])
    sim.place(np.array([c - [R, 0, 0], c + [R, 0, 0]]), np.array([[v / 2, 0, 0], [-v / 2, 0, 0]]))
    for _ in range(20000):
        sim.advance(1)
        if np.linalg.norm(sim.x[1] - sim.x[0]) > D * 1.001:
            break
    e_engine = (sim.v[1, 0] - sim.v[0, 0]) / v
    assert e_engine == pytest.approx(ode_restitution(sim, v), rel=5e-3)
    assert 0.6 < e_engine < 0.85


def test_resting_sphere_static_overlap():
    """Sphere on the floor under gravity: m g + k_c pi (2 R delta - delta^2)
    = 4/3 E* sqrt(R) delta^(3/2) (Hertz + SJKR on a wall)."""
    g = 9.81
    sim = make(g=g, n=1, cohesion_a=0.25)
    sim.place(np.array([[5 * D, 5 * D, R * 0.9999]]))
    sim.advance(int(2e-3 / sim.dt))
    delta = R - sim.x[0, 2]
    es, kc = sim.p_wall[0], sim.p_wall[4]
    lhs = sim.mass[0] * g + kc * pi * (2 * R * delta - delta**2)
    rhs = 4 / 3 * es * sqrt(R) * delta**1.5
    assert lhs == pytest.approx(rhs, rel=2e-3)
    assert abs(sim.v[0, 2]) < 1e-6


def test_sliding_sphere_rolls_at_five_sevenths():
    """A sphere launched sliding without spin on a plane ends up rolling at 5/7 v0 whatever the
    friction coefficient (solid sphere, I = 2/5 m R^2)."""
    g, v0 = 9.81, 0.05
    sim = make(g=g, n=1, friction=0.3, restitution=0.5)
    sim.place(np.array([[2 * D, 5 * D, R * 0.999]]))
    sim.advance(int(1e-3 / sim.dt))  # settle on the floor
    sim.v[0] = [v0, 0, 0]
    sim.w[0] = 0.0
    sim.advance(int(0.02 / sim.dt))
    assert sim.v[0, 0] == pytest.approx(5 / 7 * v0, rel=0.01)
    assert sim.w[0, 1] * (R - (R - sim.x[0, 2])) == pytest.approx(sim.v[0, 0], rel=0.01)


def test_momentum_conserved_in_pair_collision():
    sim = make(restitution=0.5, friction=0.5, cohesion_a=0.25)
    c = np.array([5 * D, 5 * D, 5 * D])
    sim.place(
        np.array([c - [R, 0.3 * R, 0], c + [R, 0.3 * R, 0]]),
        np.array([[0.1, 0.02, 0], [-0.05, 0, 0.01]]),
        np.array([[0, 0, 300.0], [100.0, 0, 0]]),
    )
    p0 = (sim.mass[:2, None] * sim.v[:2]).sum(axis=0)
    sim.advance(3000)
    p1 = (sim.mass[:2, None] * sim.v[:2]).sum(axis=0)
    np.testing.assert_allclose(p1, p0, atol=1e-12 * sim.mass[0])


def test_dt_above_rayleigh_fraction_is_refused():
    cfg = PackingConfig(diameter_m=D, n_particles=10)
    sim = PourSimulation(cfg)
    with pytest.raises(ParameterError, match="dt"):
        PourSimulation(cfg, dt_s=sim.dt * 1.5)


def test_restitution_beta():
    """beta = ln e / sqrt(ln^2 e + pi^2) (physics.md section 2)."""
    sim = make(restitution=0.7)
    assert sim.p[2] == pytest.approx(log(0.7) / sqrt(log(0.7) ** 2 + pi**2))


def test_carry_history_follows_a_reordering():
    """Old pairs (0,1), (0,2), (1,2); particles reversed (new k = old 2 - k): every pair flips
    its order, so its shear comes back with the opposite sign (a history the law declares
    symmetric, HISTORY_FLIP = +1, with the same)."""
    from particlebed.dem.neighbors import carry_history

    old_start, old_nbr = np.array([0, 2, 3, 3]), np.array([1, 2, 2])
    old_hist = np.array([[1.0, 2, 3], [4, 5, 6], [7, 8, 9]])
    new_start, new_nbr = np.array([0, 2, 3, 3]), np.array([1, 2, 2])
    flip = np.array([-1.0, -1.0, -1.0])  # the shear displacement: odd under exchange
    h = carry_history(
        old_start, old_nbr, old_hist, new_start, new_nbr, 3, np.array([2, 1, 0]), flip
    )
    np.testing.assert_array_equal(h, -old_hist[[2, 1, 0]])
    even = carry_history(
        old_start, old_nbr, old_hist, new_start, new_nbr, 3, np.array([2, 1, 0]), -flip
    )
    np.testing.assert_array_equal(even, old_hist[[2, 1, 0]])  # a symmetric history keeps it


def test_sorting_the_particles_does_not_change_the_motion(tmp_path, short_pour):
    """A colliding cloud in random insertion order, reordered by cell at one list build, then
    continued: the same trajectories (by particle id) as without reordering, to round-off;
    forces, torques, shear histories and wall histories travel with their particles."""
    cfg = short_pour(max_time_s=0.04, diameter_m=D)
    first = PourSimulation(cfg, sort_particles=False)
    first.run(progress=False)
    first.save_restart(tmp_path / "state.npz")
    go_on = replace(cfg, max_time_s=None)
    sim, twin = (PourSimulation(go_on, sort_particles=s) for s in (False, True))
    assert sim.load_restart(tmp_path / "state.npz") and twin.load_restart(tmp_path / "state.npz")
    sim._rebuild()
    twin._rebuild()
    assert np.count_nonzero(twin.ids[: twin.n] != np.arange(twin.n)) > 100
    assert np.count_nonzero(np.any(sim.hist != 0, axis=1)) > 50  # contacts with history
    x0 = sim.x[: sim.n].copy()
    sim.advance(2000)
    twin.advance(2000)
    assert np.abs(sim.x[: sim.n] - x0).max() > 1e-4 * D  # it moved
    back = np.argsort(twin.ids[: twin.n])
    np.testing.assert_allclose(twin.x[back], sim.x[: sim.n], rtol=0, atol=1e-9 * D)
    np.testing.assert_allclose(twin.w[back], sim.w[: sim.n], rtol=1e-6, atol=1e-6)
