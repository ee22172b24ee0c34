"""A batch of scenes (engine/batch.py, labtests/batch.py): each scene's run is the same run
alone, bit for bit; what cannot share a kernel is refused, naming what differs."""
import numpy as np
import pytest

from taichi_gcm.engine.batch import Batch, merge
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.solver import Solver
from taichi_gcm.errors import InputError
from taichi_gcm.runner.batch import run_requests
from taichi_gcm.runner.request import RunRequest, run_request
from taichi_gcm.runner.scene import SceneSettings, build_scene

A1 = parameter_set("GCM-A1")


def scene(assembly, test="uniaxial", material=A1, **settings):
    a = assembly
    return build_scene(test, a.x, a.r, a.edges, a.geometry, material, SceneSettings(**settings))


def numbers(res):
    """The result numbers a batch must repeat, at full repr (NaN equal to NaN)."""
    return {q: repr(res.get(q)) for q in SAME}


def outputs(run_dir):
    return {name: (run_dir / name).read_bytes() for name in ("history.csv", "cracks.csv")}


# result numbers a batch must repeat (its diagnostics, rebuilds, storage, memory, wall time, are its own)
SAME = ("steps", "status", "peak_MPa", "strain_at_peak", "E_GPa", "nu", "sigma_t_MPa", "cracks_tension",
        "cracks_shear", "crack_analysis")


@pytest.mark.parametrize("requests", [
    [RunRequest(test="uniaxial", assembly="tiny", max_steps=3000, rate=2e-8, allow_fast_rate=True),
     RunRequest(test="brazilian", assembly="tiny-disc", max_steps=2500, rate=5e-8, allow_fast_rate=True),
     RunRequest(test="uniaxial", assembly="tiny", layout="gcm5", max_steps=2000, rate=4e-8, allow_fast_rate=True)],
    [RunRequest(test="triaxial", assembly="tiny", confinement_MPa=c, max_steps=1200, rate=4e-8, allow_fast_rate=True)
     for c in (5.0, 20.0)],
], ids=["uniaxial-brazilian-rates", "triaxial-confinements"])
def test_each_scene_of_a_batch_is_its_run_alone_bit_for_bit(tmp_path, tiny, tiny_disc, requests):
    """Scenes of other tests, rates and confinements (each its own walls, servo and stop rule)
    stepped together: history.csv, cracks.csv and the result numbers of each are those of the
    same request run alone."""
    alone = []
    for k, req in enumerate(requests):
        res = run_request(req, tmp_path / f"alone-{k}")
        alone.append((res, outputs(tmp_path / f"alone-{k}")))
    got = run_requests(requests, [tmp_path / f"batch-{k}" for k in range(len(requests))])
    for k, (res, files) in enumerate(alone):
        assert not isinstance(got[k], BaseException), got[k]
        assert outputs(tmp_path / f"batch-{k}") == files
        assert numbers(got[k]) == numbers(res)
        assert got[k]["batch"] == dict(scenes=len(requests), index=k)
    assert sum(r["cracks_tension"] + r["cracks_shear"] for r, _ in alone) > 0       # something happened


def test_a_scene_that_finishes_first_rests_while_the_others_go_on(tiny):
    """Scene 0 stops after 400 steps (its own step cap), scene 1 loads on to 1,200: scene 1 is
    its run alone, and scene 0's particles stop where they were when its walls stopped
    (resting, not loaded further)."""
    reqs = [RunRequest(test="uniaxial", assembly="tiny", max_steps=m, rate=2e-8, allow_fast_rate=True)
            for m in (400, 1200)]
    alone = run_request(reqs[1], None)
    got = run_requests(reqs, [None, None])
    assert [r["steps"] for r in got] == [400, 1200]
    assert numbers(got[1]) == numbers(alone)


def test_engine_batch_repeats_each_scene_alone(tiny):
    """Solver level: three seeds' uniaxial scenes, platens driven by hand, 1,500 steps; each
    view's particles (all but the rebuild reference row), walls and crack events equal alone's
    (two of the scenes alone overflow their crack log, the batch's larger one does not)."""
    from taichi_gcm.engine import columns
    speeds = (4e-8, 6e-8, 5e-8)

    def drive(sv, sc, v):
        sv.state.set_wall_velocity([sc.bottom, sc.top], [[0.0, 0.0, 0.0], [0.0, 0.0, -v]])

    alone = []
    for seed, v in enumerate(speeds):
        sc = scene(tiny, seed=seed)
        sv = Solver(sc.model, sync_every=100)
        drive(sv, sc, v)
        sv.step(1500)
        alone.append((sv.state.numpy("particle"), sv.state.wall_forces(), sv.cracks(), sv.crack_counts()))
    scenes = [scene(tiny, seed=seed) for seed in range(3)]
    batch = Batch([sc.model for sc in scenes], sync_every=100)
    for k, (sc, v) in enumerate(zip(scenes, speeds)):
        drive(batch.view(k), sc, v)
    batch.step(1500)
    physical = [row for row in range(alone[0][0].shape[1]) if row != columns.P_XREF]
    for k, (particle, walls, cracks, counts) in enumerate(alone):
        view = batch.view(k)
        assert np.array_equal(view.state.numpy("particle")[:, physical], particle[:, physical])
        assert np.array_equal(view.state.wall_forces(), walls)
        got = view.cracks()
        assert view.crack_counts() == counts
        assert np.array_equal(got[["bond", "point", "mode", "step"]], cracks[["bond", "point", "mode", "step"]])
        # where a log overflowed (alone: its smaller log) the events are rebuilt from the point
        # states with the geometry of the sync ('approx'); every exact record is the same
        exact = ~(got["approx"] | cracks["approx"])
        assert np.array_equal(got[exact], cracks[exact])
    assert sum(c[3][0] for c in alone) > 0


def test_merge_keeps_each_scene_to_its_own_particles(tiny, tiny_disc):
    """The merged Model: bonds and walls shifted to their scene's particles, groups set, the
    CSR incidence of each particle its own bonds."""
    a, b = scene(tiny), scene(tiny_disc, test="brazilian")
    model, off = merge([a.model, b.model])
    n, m = a.model.n_particles, a.model.n_bonds
    assert model.n_particles == n + b.model.n_particles and model.n_bonds == m + b.model.n_bonds
    assert np.array_equal(model.host["bonds"][m:], b.model.host["bonds"] + n)
    assert np.array_equal(np.bincount(model.host["particle_group"]), [n, b.model.n_particles])
    assert np.array_equal(model.host["wall_group"], [0] * a.model.n_walls + [1] * b.model.n_walls)
    csr = model.nd["csr"].to_numpy()
    start, codes = csr[: model.n_particles + 1], csr[model.n_particles + 1:]
    i = n + 5                                            # a particle of scene 1: its bonds, shifted
    mine = codes[start[i]:start[i + 1]] >> 1
    assert len(mine) and np.all(np.any(model.host["bonds"][mine] == i, axis=1)) and np.all(mine >= m)


@pytest.mark.parametrize("change, what", [
    (dict(material=A1.with_(mu=0.6)), "contact material"),
    (dict(layout="pcm"), "compiled feature set"),
    (dict(contact_order="grid"), "contact_order"),
    (dict(energy=True), "compiled feature set"),
])
def test_scenes_that_cannot_share_a_kernel_are_refused(tiny, change, what):
    with pytest.raises(InputError, match=what):
        Batch([scene(tiny).model, scene(tiny, **change).model])


def test_a_batch_needs_one_record_interval(tmp_path, tiny):
    reqs = [RunRequest(test="uniaxial", assembly="tiny", max_steps=200, record_every=e) for e in (100, 50)]
    with pytest.raises(InputError, match="record every"):
        run_requests(reqs, [tmp_path / "a", tmp_path / "b"])
