"""The adaptive loading controller (labtests/adaptive.py), as a function of what a record measures."""
import pytest

from taichi_gcm.errors import InputError
from taichi_gcm.labtests.adaptive import AdaptiveRate


def test_quiet_records_speed_up_to_the_cap():
    ctl, m, latched = AdaptiveRate(max_multiple=8.0, growth=2.0), 1.0, False
    seen = []
    for _ in range(5):
        m, latched = ctl.next(m, latched, 0, 100.0, 100.5)
        seen.append(m)
    assert seen == [2.0, 4.0, 8.0, 8.0, 8.0] and not latched


def test_an_unbalanced_record_slows_down_not_below_the_base_rate():
    ctl = AdaptiveRate(growth=2.0, imbalance=0.02)
    assert ctl.next(8.0, False, 0, 100.0, 95.0) == (4.0, False)      # 5% mismatch
    assert ctl.next(1.0, False, 0, 100.0, 50.0) == (1.0, False)


def test_the_first_crack_latches_the_base_rate():
    ctl = AdaptiveRate()
    m, latched = ctl.next(8.0, False, 3, 100.0, 100.0)
    assert (m, latched) == (1.0, True)
    # quiet again later: it stays at the base rate
    assert ctl.next(m, latched, 0, 100.0, 100.0) == (1.0, True)


def test_no_load_yet_is_not_unbalanced():
    assert AdaptiveRate(growth=1.5).next(1.0, False, 0, 0.0, 0.0) == (1.5, False)


@pytest.mark.parametrize("bad", [dict(max_multiple=0.5), dict(growth=1.0), dict(imbalance=0.0)])
def test_impossible_settings_are_refused(bad):
    with pytest.raises(InputError, match="adaptive rate"):
        AdaptiveRate(**bad).validate()


# -- the isotropic stage waits for the creep to stop (driver._iso_creep) -------------------
class _Stub:
    """The parts of a triaxial Driver that ``_iso_creep`` reads: two platens (walls 0, 1), and
    four panels (walls 2-5) facing the axis, moved by the test."""

    def __init__(self, rate, height, radius, record_every):
        import numpy as np
        from types import SimpleNamespace
        from taichi_gcm.runner.driver import Driver
        self.np = np
        n = np.array([[-1.0, 0, 0], [1.0, 0, 0], [0, -1.0, 0], [0, 1.0, 0]])     # inward normals
        self.walls = np.zeros((6, 3))
        self.walls[1, 2] = height
        self.walls[2:] = -n * radius
        self.d = object.__new__(Driver)
        self.d.scene = SimpleNamespace(membrane=np.arange(2, 6), top=1, bottom=0, height0=height,
                                    model=SimpleNamespace(host={"wall_n": np.vstack([np.zeros((2, 3)), n])}))
        self.d.solver = SimpleNamespace(state=SimpleNamespace(wall_positions=lambda: self.walls.copy()))
        self.d.settings = SimpleNamespace(record_every=record_every)
        self.d.rate, self.d.radius, self.d.iso_track = rate, radius, None
        self.n = n

    def record(self, inward_step, gap_step):
        """Panels move inwards and the top platen down by these [m] since the last record."""
        self.walls[2:] += self.n * inward_step
        self.walls[1, 2] -= gap_step
        return self.d._iso_creep()


def test_iso_creep_is_the_strain_rate_over_the_loading_rate():
    rate, height, radius, every = 2.5e-9, 0.02, 0.005, 100
    s = _Stub(rate, height, radius, every)
    loading = rate / height                                   # axial strain per step of the loading
    # panels creeping inwards at 30% of the loading's strain rate (the `small` 10 MPa defect)
    lateral = 0.3 * loading * radius * every
    first = [s.record(lateral, 0.0) for _ in range(5)]
    assert all(c == float("inf") for c in first)              # the window is not full yet
    assert s.record(lateral, 0.0) == pytest.approx(0.3, rel=1e-9)
    # the platen creeping at 5% and the panels at rest: the larger of the two, the axial one
    for _ in range(5):
        s.record(0.0, 0.05 * loading * height * every)
    assert s.record(0.0, 0.05 * loading * height * every) == pytest.approx(0.05, rel=1e-9)
    # at rest: settled below the default tolerance
    for _ in range(6):
        c = s.record(0.0, 0.0)
    assert c == 0.0


def test_iso_settle_must_be_positive():
    from taichi_gcm.labtests.loading import LoadSettings
    with pytest.raises(InputError, match="iso_settle"):
        LoadSettings(confinement=1e7, iso_settle=0.0).validate("triaxial")


def test_each_test_runs_at_its_measured_default_and_a_given_rate_is_fixed():
    """Defaults of issue 15 (docs/performance.md): the cylinder tests at 2x the paper's rate,
    fixed; the disc at the paper's rate, adaptive; a rate given is a fixed rate unless told."""
    from taichi_gcm.labtests import BRAZILIAN, TRIAXIAL, UNIAXIAL
    from taichi_gcm.labtests.loading import LoadSettings
    ld = LoadSettings()
    for lab in (UNIAXIAL, TRIAXIAL):
        assert ld.rate_for(lab) == 2.0 * lab.rate and ld.rate_control_for(lab) == "fixed"
    assert ld.rate_for(BRAZILIAN) == BRAZILIAN.rate and ld.rate_control_for(BRAZILIAN) == "adaptive"
    assert LoadSettings(rate=1e-9).rate_control_for(BRAZILIAN) == "fixed"
    assert LoadSettings(rate=1e-9, rate_control="adaptive").rate_control_for(BRAZILIAN) == "adaptive"
    assert LoadSettings(rate_control="fixed").rate_control_for(BRAZILIAN) == "fixed"
    written = ld.resolved(BRAZILIAN)
    assert (written.rate, written.rate_control) == (BRAZILIAN.rate, "adaptive")


def test_a_run_records_the_rate_and_control_it_ran_with(tmp_path, tiny_disc):
    from taichi_gcm.runner.request import RunRequest, check_request, run_request
    req = RunRequest(test="brazilian", assembly="tiny-disc", max_steps=300)
    assert (check_request(req).load.rate, check_request(req).load.rate_control) == (0.75e-9, "adaptive")
    res = run_request(req, tmp_path / "run")
    assert res["rate_control"] == res["load_settings"]["rate_control"] == "adaptive"
    assert res["load_settings"]["rate"] == res["rate_m_per_step"] == 0.75e-9


def test_a_softening_set_runs_at_the_papers_rate_unless_told():
    """The fast defaults were measured with the brittle law; GCM-G3 (softening, cap) reads q_u
    +3.6 % at 4x on coarse (docs/granite.md): its tests default to the paper's rate, fixed."""
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.labtests import BRAZILIAN, UNIAXIAL
    from taichi_gcm.labtests.loading import LoadSettings
    g3, a1 = parameter_set("GCM-G3"), parameter_set("GCM-A1")
    assert g3.softening and not a1.softening
    ld = LoadSettings()
    assert ld.resolved(UNIAXIAL, g3).rate == UNIAXIAL.rate and ld.resolved(UNIAXIAL, a1).rate == 2 * UNIAXIAL.rate
    assert ld.rate_control_for(BRAZILIAN, g3) == "fixed" and ld.rate_control_for(BRAZILIAN, a1) == "adaptive"
    assert LoadSettings(rate_control="adaptive").rate_control_for(BRAZILIAN, g3) == "adaptive"
