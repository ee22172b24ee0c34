"""The energy budget (engine/energy.py) against closed forms, on a bonded pair.

W (work of what drives the particles and walls) = dE_strain + K + D_damping + D_friction
+ E_released. The pair (scenes/pair.py): A at the origin, B on the x axis, both prescribed
unless said otherwise; GCM-A1, gcm5 (equal point weights, so pure tension cracks every
point in one step). Steps of 1e-9 m: the boundary term of the discrete sums is one step's
work, ~1/N of the total, which sets the tolerances below.
"""
import math

import numpy as np
import pytest

from taichi_gcm.engine.materials import parameter_set
from taichi_gcm.errors import InputError
from taichi_gcm.scenes.pair import make_pair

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
    # the energy of the step's midpoint, 1/2 Kn U_old U (kernels.law_point): within a step of it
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
