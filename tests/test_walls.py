"""Planar walls and panels: contact force, candidate lists across rebuilds, servo."""
import numpy as np
import pytest

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.solver import Solver

A1 = parameter_set("GCM-A1")
R = 1e-3


def test_platen_squeeze_force_is_factor_E_pi_R_times_overlap():
    """A prescribed particle between a fixed and a moving platen: each wall's force is
    k_w * overlap with k_w = factor * E_c * pi * R, through many candidate rebuilds."""
    b = ModelBuilder()
    b.add_particles([[0.0, 0.0, R]], R, kind=[1])
    b.add_wall((0, 0, 0), (0, 0, 1), modulus=A1.E_compression, stiffness_factor=1.0)
    b.add_wall((0, 0, 2 * R + 1e-4), (0, 0, -1), velocity=(0, 0, -1e-7), modulus=A1.E_compression,
               stiffness_factor=0.1)
    sv = Solver(b.finalize(mode="quasi-static", skin=2e-5))
    sv.step(1500)                           # the top wall travels 1.5e-4: contact after 1000 steps
    f = sv.state.wall_forces()
    top_overlap = 2 * R - (sv.state.wall_positions()[1, 2] + 1e-7)   # forces lag the move by a step
    assert sv.rebuilds > 5
    assert f[0] == 0.0
    assert f[1] == pytest.approx(0.1 * A1.E_compression * np.pi * R * top_overlap, rel=1e-9)


def test_bounded_panel_only_touches_particles_in_front_of_it():
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 5 * R]])
    b = ModelBuilder()
    b.add_particles(x, R, kind=[1, 1])
    # a panel facing -x at x = R - 1e-5, 2R high around z = 0
    b.add_wall((R - 1e-5, 0, 0), (-1, 0, 0), modulus=1e10, axis1=(0, 0, 1), half1=R, half2=2 * R)
    sv = Solver(b.finalize(mode="quasi-static"))
    sv.step(2)
    forces = sv.state.forces()
    assert forces[0, 0] < 0 and forces[1, 0] == 0.0
    assert sv.state.wall_forces()[0] == pytest.approx(1e10 * np.pi * R * 1e-5, rel=1e-9)


@pytest.mark.parametrize("modulus", [1e9, 1e12])
def test_servo_wall_holds_its_target_for_soft_and_stiff_contacts(modulus):
    """A servo-driven panel pressing a fixed particle converges to the target force for
    contact stiffnesses three decades apart (the gain follows the contact stiffness)."""
    b = ModelBuilder()
    b.add_particles([[0.0, 0.0, 0.0]], R, kind=[1])
    b.add_wall((0, 0, R + 1e-6), (0, 0, -1), modulus=modulus, vmax=1e-7)
    sv = Solver(b.finalize(mode="quasi-static", servo=True))
    target = 1e-3 * modulus * np.pi * R * 1e-6      # needs an overlap of 1e-9 m
    sv.state.set_servo([0], target, 0.3)
    sv.step(400)
    assert sv.state.wall_forces()[0] == pytest.approx(target, rel=1e-6)


@pytest.mark.parametrize("contacts", [False, True])
def test_wall_lists_are_rebuilt_only_when_something_moved_half_a_skin(contacts):
    """A platen loading a bonded cube, with and without the unbonded-contact search: the
    candidate lists are rebuilt once per half skin of platen travel, not at every check."""
    from taichi_gcm.verification.cube import lattice_cube
    x, r, edges = lattice_cube(3, seed=1)
    b = ModelBuilder()
    b.add_particles(x, r)
    b.add_bonds(edges, A1)
    top = float((x[:, 2] + r).max())
    b.add_wall((0, 0, float((x[:, 2] - r).min())), (0, 0, 1), modulus=A1.E_compression)
    b.add_wall((0, 0, top), (0, 0, -1), velocity=(0, 0, -2e-9), modulus=A1.E_compression)
    sv = Solver(b.finalize(mode="quasi-static", skin=1e-6, contacts=contacts))
    sv.sync_every = 20
    sv.step(2000)                            # 4e-6 m of platen travel: 8 half skins, 100 checks
    assert 8 <= sv.rebuilds <= 25            # before the fix, without contacts: 95 (every check)


@pytest.mark.parametrize("serial", [True, False])
def test_parallel_chunked_wall_reaction_equals_the_serial_sum(serial):
    """The GPU path of the wall reaction (fixed chunks of each wall's candidate list summed
    in parallel, then in order) against the serial per-wall sum and the closed form
    sum_i k_w overlap_i, for 1,000 prescribed particles pressed into one platen (chunks of
    16 candidates) and a few on a second one (chunks of 0 or 1)."""
    rng = np.random.default_rng(2)
    n = 1000
    xy = rng.uniform(-0.05, 0.05, size=(n, 2))
    r = rng.uniform(0.8e-3, 1.2e-3, size=n)
    ov = rng.uniform(0.0, 2e-6, size=n)
    x = np.c_[xy, r - ov]                                # overlap ov with the plane z = 0
    x[:5, 2] = 1.0 - r[:5] + ov[:5]                      # five against a second wall at z = 1
    b = ModelBuilder()
    b.add_particles(x, r, kind=[1] * n)
    b.add_wall((0, 0, 0), (0, 0, 1), modulus=A1.E_compression, stiffness_factor=1.0)
    b.add_wall((0, 0, 1.0), (0, 0, -1), modulus=A1.E_compression, stiffness_factor=0.5)
    model = b.finalize(mode="quasi-static", skin=1e-5)
    forces = {}
    for parallel in (False, True):
        sv = Solver(model, serial=serial, parallel_walls=parallel)
        sv.step(2)
        forces[parallel] = sv.state.wall_forces()
    expect = [np.sum(A1.E_compression * np.pi * r[5:] * ov[5:]),
              np.sum(0.5 * A1.E_compression * np.pi * r[:5] * ov[:5])]
    assert forces[False] == pytest.approx(expect, rel=1e-9)          # overlaps from positions: round-off
    assert forces[True] == pytest.approx(forces[False], rel=1e-13)


@pytest.mark.parametrize("factor", [1.0, 30.0])
def test_dynamic_time_step_allows_for_stiff_walls(factor):
    """A free bonded pair flies into a wall in dynamic mode with no damping, at the
    automatic time step: the step must allow for the wall's contact stiffness (a wall 30x
    stiffer than the platens would otherwise make the centred differences unstable),
    and the bounce gives back the kinetic energy it took (elastic wall)."""
    b = ModelBuilder()
    # 0.002 R from the wall: ~270 (factor 30: ~1,200) steps of flight before the contact (was
    # 0.02 R, 10 times as many: the contact, and the bounce the test is about, are the same)
    b.add_particles([[0.0, 0.0, 1.002 * R], [0.0, 0.0, 3.002 * R]], R)
    b.add_bonds([[0, 1]], A1)
    b.add_wall((0, 0, 0), (0, 0, 1), stiffness_factor=factor)
    model = b.finalize(mode="dynamic", alpha=0.0)
    kw = factor * A1.E_compression * np.pi * R
    assert model.dt <= 2 * np.sqrt(model.host["mass"][0] / (2 * kw))    # the wall's own limit
    sv = Solver(model)
    v0 = 0.05                                                          # m/s towards the wall
    sv.state.set_velocity([0, 1], [[0, 0, -v0], [0, 0, -v0]])
    ke0 = sv.kinetic_energy()
    gap_steps = int(0.002 * R / (v0 * model.dt))                       # steps to reach the wall
    sv.step(3 * gap_steps)
    v = sv.state.velocities()
    assert np.all(v[:, 2] > 0)                                          # it bounced
    assert sv.kinetic_energy() + sv.elastic_energy() == pytest.approx(ke0, rel=0.1)  # half-step KE: ~omega dt
