"""The stability suite's small cases (taichi_gcm.verification.suite), each in quasi-static and
dynamic mode: stable and correct against a closed form or invariant, or stopped at once
with a clear error. The dynamic time-step test (0.98 and 1.02 of the exact critical
step of a pair) is the ``critical_step`` case; tests/test_invariants.py covers the
automatic step on a free cluster, undamped energy and 3x the critical step."""
import numpy as np
import pytest

from taichi_gcm.verification import suite
from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.errors import InputError
from taichi_gcm.engine.model import DYNAMIC, QUASI_STATIC


def assert_rows(rows):
    assert rows, "a case returned no rows"
    bad = [f"{r['check']}: {r['outcome']} value={r['value']:.3g} limit={r['limit']:.3g} {r['note']}"
           for r in rows if not r["ok"]]
    assert not bad, "\n".join(bad)


CASES = ["moduli", "radius_ratio", "near_coincident", "long_edges", "zero_damping", "unbonded",
         "fragments", "fast_rate", "confinement"]


@pytest.mark.parametrize("mode", [QUASI_STATIC, DYNAMIC])
@pytest.mark.parametrize("case", CASES)
def test_small_case(case, mode):
    assert_rows(suite.CASES[case](mode, "small"))


def test_time_step_just_below_and_above_the_exact_critical_step():
    rows = suite.case_critical_step(DYNAMIC)
    assert_rows(rows)
    assert sum(r["outcome"].startswith("caught") for r in rows) == 2     # pcm and gcm5 at 1.02
    assert sum(r["outcome"] == "stable, correct" for r in rows) == 2     # and at 0.98


def test_exact_critical_step_is_above_the_automatic_bound():
    """The builder's automatic step (a lower bound) stays below the exact one."""
    for layout in ("pcm", "gcm5"):
        b = ModelBuilder()
        b.add_particles([[0, 0, 0], [2 * suite.R, 0, 0]], suite.R, kind=[1, 0])
        b.add_bonds([[0, 1]], suite.ELASTIC, layout=layout)
        m = b.finalize(mode=DYNAMIC, dt_safety=1.0)
        assert m.dt < suite.pair_critical_dt(suite.ELASTIC, layout) < 2.5 * m.dt


def test_pair_stiffness_matches_the_closed_forms():
    Kmat = suite.pair_stiffness(suite.ELASTIC, "gcm5")
    kn = suite.ELASTIC.E_compression * np.pi * suite.R ** 2 / (2 * suite.R)
    assert Kmat[0, 0] == pytest.approx(kn) and Kmat[1, 1] == pytest.approx(suite.ELASTIC.eta * kn)
    assert Kmat[3, 3] == pytest.approx(suite.ELASTIC.eta * kn * suite.R ** 2 * 0.8)     # twist, sum w r^2 = 0.8
    assert np.allclose(Kmat, Kmat.T)


@pytest.mark.parametrize("safety", [0.0, 1.5, float("nan")])
def test_dt_safety_outside_0_1_is_refused(safety):
    b = ModelBuilder()
    b.add_particles([[0, 0, 0], [2 * suite.R, 0, 0]], suite.R)
    b.add_bonds([[0, 1]], suite.ELASTIC)
    with pytest.raises(InputError, match="dt_safety"):
        b.finalize(mode=DYNAMIC, dt_safety=safety)


def test_suite_writes_json_and_markdown(tmp_path):
    rows = suite.run_suite(["critical_step"], out_dir=tmp_path, modes=(QUASI_STATIC,))
    assert len(rows) == 1 and rows[0]["outcome"] == "n/a"
    import json
    doc = json.loads((tmp_path / "stability.json").read_text())
    assert doc["total"] == 1 and doc["memory"]["per_bond_point"] == pytest.approx(32.0)
    assert "| critical_step |" in (tmp_path / "stability.md").read_text()
    with pytest.raises(InputError, match="unknown stability case"):
        suite.run_suite(["nope"])
