"""A lab test with the energy budget and adaptive loading (one tiny run): energy.csv and
result.json carry the budget, which closes to the peak; the platen runs faster than the
base rate only before the first crack; the share of compression carried across gaps. Two
tiny triaxials whose budget closes through the membrane's work (issue 16)."""
import json

import numpy as np
import pytest

from taichi_gcm.rundir.reader import read_history
from taichi_gcm.cli import main
from taichi_gcm.rundir.formats import ENERGY_COLUMNS, ENERGY_TERMS

RATE = 1e-8


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny):
    out = tmp_path_factory.mktemp("energy") / "run"
    assert main(["run", "uniaxial", "--assembly", "tiny", "--rate", str(RATE), "--energy", "--rate-control",
                 "adaptive", "--no-render", "--no-progress", "--threads", "1", "--out", str(out)]) == 0
    return out


def test_energy_file_and_result(run):
    res = json.loads((run / "result.json").read_text())
    e = np.genfromtxt(run / "energy.csv", delimiter=",", names=True)
    assert e.dtype.names == ENERGY_COLUMNS
    assert set(res["energy"]["terms_J"]) == set(ENERGY_TERMS)
    assert res["energy"]["terms_J"]["boundary_work"] == pytest.approx(e["boundary_work_J"][-1], rel=1e-9)
    h = read_history(run)
    ipk = int(np.argmax(h["axial_stress_MPa"]))
    late = e["boundary_work_J"] > 0.01 * e["boundary_work_J"][-1]
    # closed to the peak (docs/engine.md: the brittle crack's undone half step grows it after)
    assert np.nanmax(np.abs(e["residual"][late][: ipk + 1 - np.argmax(late)])) < 0.01
    assert np.array_equal(h["energy_residual"][1:], e["residual"][1:])
    # every term that must be there after cracking is
    t = res["energy"]["terms_J"]
    assert t["released"] > 0 and t["damping"] > 0 and t["friction_points"] > 0 and t["strain_intact"] > 0


def test_adaptive_loading_is_fast_only_before_the_first_crack(run):
    h = read_history(run)
    res = json.loads((run / "result.json").read_text())
    cracks = h["cracks_tension"] + h["cracks_shear"]
    first = int(np.argmax(cracks > 0))
    rate = h["platen_rate_m_per_step"]
    assert rate[:first].max() > 2 * RATE                      # it sped up while quiet
    assert np.all(rate[first + 1:] == RATE)                   # and ran at the base rate from the first crack
    assert res["rate_control"] == "adaptive" and res["adaptive_loading"]["records_faster"] > 0
    # the strain advanced by the speeds it ran at
    assert h["platen_disp_m"][-1] == pytest.approx(np.sum(rate[1:]) * 100, rel=1e-6)


def test_compression_across_gaps_is_reported(run):
    res = json.loads((run / "result.json").read_text())
    share = res["gap_compression_share"]
    # the default "surface" reading pushes only where the surfaces touch (the "bond" reading's
    # share, > 0, is tested on a gapped pair in tests/test_energy.py)
    assert res["cracked_contact"] == "surface" and share == dict(share, at_peak=0.0, max=0.0, end=0.0)


# (confinement MPa, membrane, loading steps): at 4x the paper's rate, each is run past where
# the budget of before (panels with hard edges, no panel or host work) first missed by more
# than 1%: 9,400 loading steps (following membrane, 10 MPa, just past the peak; -1,800% at the
# end) and 5,300 (fixed, 40 MPa: a panel between particles gave one of them the energy of
# its whole overlap at each slide onto it, before the peak; -96%)
TRIAXIALS = [("10", "follow", 10_000), ("40", "fixed", 7_000)]


@pytest.mark.parametrize("confinement, membrane, steps", TRIAXIALS)
def test_triaxial_budget_closes_with_the_membrane_work(tmp_path, tiny, confinement, membrane, steps):
    out = tmp_path / "run"
    assert main(["run", "triaxial", "--assembly", "tiny", "--confinement", confinement, "--membrane", membrane,
                 "--rate", str(RATE), "--max-steps", str(steps), "--iso-settle", "inf", "--energy", "--no-render",
                 "--no-progress", "--threads", "1", "--out", str(out)]) == 0
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    assert e.dtype.names == ENERGY_COLUMNS
    work = e["boundary_work_J"] + e["panel_edge_work_J"] + e["wall_host_work_J"] + e["mass_scaling_J"]
    late = work > 0.01 * work[-1]
    assert np.nanmax(np.abs(e["residual"][late])) < 0.01
    # the panels' edge bands let a particle onto a panel with its travel: their work is a few
    # per cent of the platens' (with hard edges, up to 17 times it)
    assert abs(e["panel_edge_work_J"][-1]) < 0.05 * e["boundary_work_J"][-1]
    # a following membrane's panels are moved by the host at every record, a fixed one's never
    assert (e["wall_host_work_J"][-1] != 0.0) == (membrane == "follow")
