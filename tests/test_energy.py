"""The energy budget (engine/energy.py) against closed forms, on a bonded pair and on one
particle against a bounded panel.

W (work of what drives the particles and walls, of the panels' edges and of the host's wall
changes) = dE_strain + K + D_damping + D_friction + E_released. The pair (scenes/pair.py): A at
the origin, B on the x axis, both prescribed unless said otherwise; GCM-A1, gcm5 (equal point
weights, so pure tension cracks every point in one step). Steps of 1e-9 m: the boundary term
of the discrete sums is one step's work, ~1/N of the total, which sets the tolerances below.
The panel (``panel_scene``): a prescribed particle at the origin and a panel facing -x whose
plane it overlaps by DELTA.
"""
import math

import numpy as np
import pytest

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.solver import Solver
from taichi_gcm.errors import InputError
from taichi_gcm.verification.pair import make_pair

A1 = parameter_set("GCM-A1")
R = 1e-3
D0 = 2 * R
AREA = math.pi * R ** 2
KN = A1.E_compression * AREA / D0           # eq. 19
KS = A1.eta * KN
FNT = A1.sigma_t * AREA                      # eq. 20
STEP = 1e-9                                  # m per quasi-static step


def drive(sv, n_steps, v_b):
    """Move B at ``v_b`` [m per step] for ``n_steps`` (it keeps that velocity: the budget
    adds the half step of travel that follows the last record)."""
    sv.state.set_velocity([1], [v_b])
    sv.step(n_steps)


def test_elastic_bar_work_is_strain_energy():
    sv = make_pair(A1, energy=True)
    n = 1000
    drive(sv, n, v_b=[-STEP, 0, 0])
    b = sv.energy()
    exact = 0.5 * KN * (n * STEP) ** 2
    assert b["strain_intact"] == pytest.approx(exact, rel=1e-9)
    assert b["boundary_work"] == pytest.approx(exact, rel=1e-5)      # 1e-6: O(1/n^2)
    assert b["damping"] == b["kinetic"] == b["released"] == b["friction_points"] == 0.0
    assert abs(b["residual"]) < 1e-5


def test_bond_pulled_to_failure_releases_its_strain_energy():
    sv = make_pair(A1, energy=True)
    drive(sv, 2000, v_b=[STEP, 0, 0])                 # cracks at FNT / KN = 1.34e-6 m
    ten, she = sv.crack_counts()
    assert (ten, she) == (5, 0)
    b = sv.energy()
    at_crack = 0.5 * FNT ** 2 / KN                    # closed form: all of it is lost at the crack
    # the energy of the step's midpoint, 1/2 Kn U_old U (bonds.law_point): within a step of it
    assert b["released"] == pytest.approx(at_crack, rel=1.0 / 1340)
    assert b["strain_intact"] == b["strain_cracked"] == 0.0
    assert abs(b["residual"]) < 1e-9                 # every joule the driver did is released


def test_frictional_slider_work_is_coulomb_friction():
    sv = make_pair(A1, energy=True)
    drive(sv, 2000, v_b=[STEP, 0, 0])                 # crack in tension, gap 2e-6 m
    drive(sv, 3000, v_b=[-STEP, 0, 0])                # back into contact: U = 1e-6 m
    b0 = sv.energy()
    slide = 5000
    drive(sv, slide, v_b=[0, STEP, 0])
    b = sv.energy()
    fn = KN * 1e-6
    limit = A1.mu * fn
    plastic = slide * STEP - limit / KS               # the slip beyond the elastic part
    assert b["friction_points"] - b0["friction_points"] == pytest.approx(limit * plastic, rel=2e-3)
    x = sv.state.positions()
    fn_now = KN * (D0 - np.linalg.norm(x[1] - x[0]))  # the slide opened the pair by s^2 / 2 d
    stored = 0.5 * fn_now ** 2 / KN + 0.5 * (A1.mu * fn_now) ** 2 / KS
    assert b["strain_cracked"] == pytest.approx(stored, rel=1e-4)
    assert abs(b["residual"]) < 2e-3


def test_undamped_vibration_keeps_kinetic_plus_strain():
    sv = make_pair(A1, free_b=True, mode="dynamic", alpha=0.0, dt_safety=0.02, energy=True)
    st = sv.state
    st.set_velocity([0], [[-0.01, 0.0, 0.0]])        # A pushes into B for a while, then stops
    sv.step(200)
    st.set_velocity([0], [[0.0, 0.0, 0.0]])
    totals = []
    for _ in range(40):
        sv.step(25)
        b = sv.energy()
        totals.append(b["kinetic"] + b["strain_intact"])
        assert b["damping"] == 0.0
    totals = np.array(totals)
    assert totals.min() > 0
    print("vibration: (K + E) varies by", np.ptp(totals) / totals.mean())
    assert np.ptp(totals) / totals.mean() < 2e-3     # O((omega dt)^2) of centred differences
    assert abs(b["residual"]) < 5e-3


def test_energy_needs_its_accumulators():
    sv = make_pair(A1)
    with pytest.raises(InputError, match="energy=True"):
        sv.energy()


@pytest.mark.parametrize("cracked_contact", ["bond", "surface"])
def test_compression_across_gaps_of_a_cracked_gapped_pair(cracked_contact):
    """A pair bonded 2 um apart (surfaces not touching), cracked in tension, then pushed to
    half the gap and to twice the gap: the "bond" reading pushes across the gap (share 1,
    Fn = Kn U), the "surface" reading only beyond it (Fn = Kn (U - gap), share 0)."""
    from taichi_gcm.engine.energy import compression_across_gaps
    gap = 2e-6
    d0 = D0 + gap
    kn = A1.E_compression * AREA / d0
    sv = make_pair(A1, d0=d0, cracked_contact=cracked_contact)
    drive(sv, 2000, [STEP, 0, 0])                      # cracks at 1.34e-6 m
    assert sv.crack_counts() == (5, 0)
    drive(sv, 3000, [-STEP, 0, 0])                     # U = gap / 2
    half = compression_across_gaps(sv)
    drive(sv, 3000, [-STEP, 0, 0])                     # U = 2 gap
    beyond = compression_across_gaps(sv)
    if cracked_contact == "bond":
        assert half["share"] == 1.0 and half["total_N"] == pytest.approx(kn * gap / 2, rel=1e-6)
        assert beyond["share"] == 0.0 and beyond["total_N"] == pytest.approx(kn * 2 * gap, rel=1e-6)
    else:
        assert half["share"] == 0.0 and half["total_N"] == 0.0
        assert beyond["share"] == 0.0 and beyond["total_N"] == pytest.approx(kn * gap, rel=1e-6)


DELTA = 1e-5                                 # the particle's overlap with the panel's plane [m]
K_PANEL = 0.1 * A1.E_compression * math.pi * R    # a membrane panel's k_w (factor 0.1, SPEC §5)


def imbalance(b: dict) -> float:
    """W + W_edge + W_host minus what the budget accounts for [J] (the residual times its
    denominator, which is 0 where the energy a particle got back out is all it was given)."""
    stored = b["strain_intact"] + b["strain_cracked"] + b["strain_contacts"] + b["strain_walls"] - b["strain_initial"]
    spent = b["kinetic"] + b["damping"] + b["friction_points"] + b["friction_contacts"] + b["released"]
    return b["boundary_work"] + b["panel_edge_work"] + b["wall_host_work"] - stored - spent


def panel_scene(y0=0.0, velocity=(0.0, 0.0, 0.0), half2=2 * R, band=0.0):
    """A prescribed particle at (0, y0, 0) moving at ``velocity`` [m per step] and a fixed
    panel facing -x whose plane it overlaps by DELTA, R high (z) and ``half2`` wide (y), with
    an edge band of ``band`` along y (0: a hard edge)."""
    b = ModelBuilder()
    b.add_particles([[0.0, y0, 0.0]], R, kind=[1], velocity=[velocity])
    b.add_wall((R - DELTA, 0.0, 0.0), (-1.0, 0.0, 0.0), modulus=A1.E_compression, stiffness_factor=0.1,
               axis1=(0.0, 0.0, 1.0), half1=R, half2=half2, edge_band=(0.0, band))
    return Solver(b.finalize(mode="quasi-static", energy=True), sync_every=10)


def test_host_panel_change_does_the_work_of_the_energy_it_changes():
    """The host moves the panel off the particle, back on, and shrinks it away (between
    steps, Solver.set_wall_geometry): each change's work is the change of the contact's
    energy, k_w DELTA^2 / 2, and the budget closes."""
    sv = panel_scene()
    sv.step(5)
    stored = 0.5 * K_PANEL * DELTA ** 2
    b = sv.energy()
    assert b["strain_walls"] == pytest.approx(stored, rel=1e-12) and b["strain_initial"] == b["strain_walls"]
    assert b["wall_host_work"] == 0.0
    x_w = sv.state.wall_positions()[0]
    sv.set_wall_geometry([0], positions=[x_w + [0.0, 3 * R, 0.0]])      # within its plane, off the particle
    sv.step(5)
    b = sv.energy()
    assert b["strain_walls"] == 0.0 and b["wall_host_work"] == pytest.approx(-stored, rel=1e-12)
    assert abs(b["residual"]) < 1e-12 and imbalance(b) == pytest.approx(0.0, abs=1e-12 * stored)
    sv.set_wall_geometry([0], positions=[x_w], half2=[4 * R])          # back, and wider: pressed again
    b = sv.energy()
    assert b["strain_walls"] == pytest.approx(stored, rel=1e-12) and abs(b["wall_host_work"]) < 1e-12 * stored
    sv.set_wall_geometry([0], half1=[0.5 * R], half2=[0.5 * R])         # resized: still on it
    assert sv.energy()["strain_walls"] == pytest.approx(stored, rel=1e-12)
    sv.set_wall_geometry([0], positions=[x_w + [0.0, 0.0, R]])          # its footprint's edge past the centre
    b = sv.energy()
    assert b["strain_walls"] == 0.0 and b["wall_host_work"] == pytest.approx(-stored, rel=1e-12)
    assert b["panel_edge_work"] == 0.0 and b["boundary_work"] == 0.0


def test_host_panel_change_while_the_particle_presses_on_it_adds_no_imbalance():
    """As above with the particle moving into the panel (``push`` per step): the host's
    work also takes out the half step of approach the step kernel pairs with the force after
    the change, so a step after each change the imbalance is what it was before (the start's
    boundary term, k_w DELTA push / 2, less the end's k_w push^2 / 2 while pressed), where
    leaving that half step out would be k_w DELTA push / 2 off."""
    push = 3e-9
    sv = panel_scene(velocity=(push, 0.0, 0.0))
    sv.step(100)
    start = imbalance(sv.energy())
    assert start == pytest.approx(0.5 * K_PANEL * DELTA * push, rel=1e-3)
    x_w = sv.state.wall_positions()[0]
    for change in (dict(positions=[x_w + [0.0, 3 * R, 0.0]]), dict(positions=[x_w]), dict(half2=[0.5 * R]),
                   dict(half1=[0.1 * R], positions=[x_w + [0.0, 0.0, 1.05 * R]])):
        sv.set_wall_geometry([0], **change)
        sv.step(10)
        assert imbalance(sv.energy()) == pytest.approx(start, abs=K_PANEL * push ** 2)
    b = sv.energy()
    assert b["strain_walls"] == 0.0 and b["wall_host_work"] < 0.0 and b["panel_edge_work"] == 0.0


def test_particle_sliding_across_a_panel_gets_and_gives_back_its_contact_energy():
    """The particle slides along y into the panel's footprint and out at the far side at a
    constant overlap: its contact energy, k_w DELTA^2 / 2, appears at the edge
    (laws.panel_edge_work) and goes at the other; the panel's force is normal to the
    travel, so nothing else does work, and the budget closes at every step."""
    speed, half2 = 1e-7, 1e-4                  # the footprint: |y| < 1e-4 m, 2,000 steps across
    sv = panel_scene(y0=-half2 - 5.5 * speed, velocity=(0.0, speed, 0.0), half2=half2)
    stored = 0.5 * K_PANEL * DELTA ** 2
    sv.step(5)
    assert sv.energy()["panel_edge_work"] == 0.0
    sv.step(1)                                 # it enters in this step: counted before the next one
    b = sv.energy()
    assert b["strain_walls"] == pytest.approx(stored, rel=1e-9)
    assert b["panel_edge_work"] == pytest.approx(stored, rel=1e-9) and abs(b["residual"]) < 1e-9
    sv.step(1000)
    b = sv.energy()
    assert b["panel_edge_work"] == pytest.approx(stored, rel=1e-9) and abs(b["residual"]) < 1e-9
    sv.step(1000)                              # out at the far side
    b = sv.energy()
    assert b["strain_walls"] == 0.0 and abs(b["panel_edge_work"]) < 1e-9 * stored
    assert b["boundary_work"] == 0.0


def test_particle_sliding_across_an_edge_band_gets_its_energy_with_its_travel():
    """As above on a panel whose force ramps down over the outer half of its half width
    (laws.panel_weight): the contact energy comes in over the band, each step's share
    counted as the panel's work (k_w DELTA^2 (w1 - w0) / 2), and goes at the far side; the
    budget closes to round-off at every record."""
    speed, half2 = 1e-7, 1e-4
    sv = panel_scene(y0=-half2 - 0.5 * speed, velocity=(0.0, speed, 0.0), half2=half2, band=0.5)
    stored = 0.5 * K_PANEL * DELTA ** 2
    sv.step(150)
    b = sv.energy()
    q = 149.5 * speed / (0.5 * half2)          # 0.3 of the band in: w = q^2 (3 - 2 q)
    assert b["strain_walls"] == pytest.approx(q * q * (3 - 2 * q) * stored, rel=1e-9)
    assert b["panel_edge_work"] == pytest.approx(b["strain_walls"], rel=1e-12)
    worst = 0.0
    for _ in range(20):
        sv.step(100)
        worst = max(worst, abs(imbalance(sv.energy())))
    b = sv.energy()
    assert b["strain_walls"] == 0.0 and abs(b["panel_edge_work"]) < 1e-9 * stored
    assert worst < 1e-12 * stored


def test_particle_entering_a_panel_while_pressing_closes_at_every_step():
    """As above, and it also moves into the panel (``push`` per step), so the overlap
    changes in the steps it enters and leaves: the edge work there (k_w DELTA_0 DELTA_1 / 2,
    not the energy after the step) and the work of what drives it close the budget, to
    k_w push^2 / 2 while it is pressed (the budget's last half step takes the force of the
    step before, as for any contact) and to round-off once it has left."""
    speed, half2, push = 1e-7, 1e-4, 3e-9
    sv = panel_scene(y0=-half2 - 0.5 * speed, velocity=(push, speed, 0.0), half2=half2)
    stored = 0.5 * K_PANEL * DELTA ** 2
    gaps = []
    for _ in range(25):
        sv.step(100)
        gaps.append(imbalance(sv.energy()))
    b = sv.energy()
    assert b["strain_walls"] == 0.0 and b["panel_edge_work"] < -stored     # it left deeper than it came
    assert b["boundary_work"] > 0.0                                         # it was pushed into the panel
    assert np.allclose(gaps[:20], -0.5 * K_PANEL * push ** 2, rtol=1e-4, atol=0)
    assert np.max(np.abs(gaps[21:])) < 1e-12 * stored


def test_scaled_masses_changing_under_a_moving_particle_are_counted():
    """Quasi-static masses follow the contact stiffness (eq. 17-18): a free particle B,
    bonded to A, rattles against a wall after A has pushed it, and each step the wall
    contact comes or goes its mass changes by 0.25 (1 + alpha) 2 k_w dt^2 under the velocity
    the last step left. The kernel's mass-scaling term is the sum of (m_n - m_n-1) v^2 / 2
    recomputed here from the positions and velocities, step by step."""
    from taichi_gcm.engine import columns
    alpha, gap = 0.7, 2e-7
    b = ModelBuilder()
    b.add_particles([[0.0, 0.0, 0.0], [D0, 0.0, 0.0]], R, kind=[1, 0])
    b.add_bonds([[0, 1]], A1, layout="gcm5")
    b.add_wall((D0 + R + gap, 0.0, 0.0), (-1.0, 0.0, 0.0), modulus=A1.E_compression)
    sv = Solver(b.finalize(mode="quasi-static", alpha=alpha, energy=True), sync_every=1)
    kt_bonds = sv.model.nd["particle_const"].to_numpy()[1, columns.PC_KT_BONDS]
    k_w = A1.E_compression * math.pi * R
    sv.state.set_velocity([0], [[1e-7, 0.0, 0.0]])
    expected, mass_before, touches = 0.0, None, 0
    for n in range(400):
        if n == 10:
            sv.state.set_velocity([0], [[0.0, 0.0, 0.0]])
        x, v = sv.state.positions()[1], sv.state.velocities()[1]
        touching = x[0] + R > D0 + R + gap
        mass = 0.25 * (1.0 + alpha) * (kt_bonds + 2.0 * k_w * touching)
        if mass_before is not None:
            expected += 0.5 * (mass - mass_before) * v.dot(v)
            touches += touching
        mass_before = mass
        sv.step(1)
    got = sv.energy()["mass_scaling"]
    assert touches > 5 and abs(expected) > 1e-9
    assert got == pytest.approx(expected, rel=1e-9)
