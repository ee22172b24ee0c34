"""Storage of the hot arrays (fields.py, "Storage"): the same scene run with its hot arrays
in ti.ndarrays and in Taichi fields gives the same bits, through walls, contacts, cracks,
rebuilds and a checkpoint restore; the automatic choice follows the scene's size."""
import gc

import numpy as np
import pytest

from taichi_gcm.rundir import checkpoint as C
from taichi_gcm.engine import schema
from taichi_gcm.errors import InputError
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.model import is_field
from taichi_gcm.runner.scene import SceneSettings, build_scene
from taichi_gcm.engine.solver import FIELDS_FROM, Solver

RATE = 4e-7          # m per step: the tiny cylinder cracks within a few hundred steps


def uniaxial(tiny, storage, layout="gcm5", field_layout=None):
    scene = build_scene("uniaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, parameter_set("GCM-A1"),
                        SceneSettings(layout=layout))
    sv = Solver(scene.model, sync_every=50, storage=storage, field_layout=field_layout)
    sv.state.set_wall_velocity([scene.top], [[0.0, 0.0, -RATE]])
    return scene, sv


def snapshot(sv):
    st = sv.state
    return dict(particle=st.numpy("particle"), bond_vec=st.numpy("bond_vec"), point_f=st.numpy("point_f"),
                point_int=st.numpy("point_int"), walls=st.wall_forces(), cracks=sv.cracks(),
                counts=sv.crack_counts(), rebuilds=sv.rebuilds)


def assert_same(a, b):
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, k
            assert a[k].tobytes() == b[k].tobytes(), k
        else:
            assert a[k] == b[k], k


@pytest.mark.parametrize("layout", ["gcm5", "pcm"])
def test_fields_and_ndarrays_give_the_same_bits(tiny, layout):
    """Also the GPU's element order (soa: particle / bond index innermost), run on the CPU."""
    runs = {}
    for storage, order in (("ndarray", None), ("fields", "aos"), ("fields", "soa")):
        _, sv = uniaxial(tiny, storage, layout, order)
        sv.step(600)
        assert all(is_field(sv.state.nd[k]) == (storage == "fields") for k in schema.HOT_STATE)
        runs[storage, order] = snapshot(sv)
    ref = runs["ndarray", None]
    assert sum(ref["counts"]) > 0 and ref["rebuilds"] > 1     # the run reached cracks and rebuilds
    assert_same(ref, runs["fields", "aos"])
    assert_same(ref, runs["fields", "soa"])


def test_checkpoint_of_a_fields_run_restores_bit_for_bit(tiny):
    # the scenes of the tests before give their fields back (model.to_fields: a free list) and
    # ``whole`` is dropped before ``first`` is built: two sets of fields for three runs (each
    # new set compiles the kernels again), the two that the test after this one reuses
    gc.collect()
    _, whole = uniaxial(tiny, "fields")
    whole.step(500)
    expected = snapshot(whole)
    del whole
    gc.collect()

    _, first = uniaxial(tiny, "fields")
    first.step(300)
    arrays, meta = C.solver_arrays(first)
    ckpt = C.Checkpoint(meta={"solver": meta}, arrays=arrays, path="(memory)")
    _, resumed = uniaxial(tiny, "fields")
    C.restore_solver(resumed, ckpt)
    assert not is_field(resumed.state.nd["particle"])          # restored into ndarrays ...
    resumed.step(200)
    assert is_field(resumed.state.nd["particle"])              # ... moved into fields by the step
    assert_same(expected, snapshot(resumed))


def test_storage_choice_and_memory_report(tiny):
    scene, sv = uniaxial(tiny, None)
    m = scene.model
    work = m.n_bonds * m.n_points + m.n_particles
    assert sv.storage == ("fields" if work >= FIELDS_FROM else "ndarray")
    before = {**m.memory_bytes(), **sv.state.memory_bytes()}
    _, fsv = uniaxial(tiny, "fields")
    fsv.step(1)
    after = {**fsv.model.memory_bytes(), **fsv.state.memory_bytes()}
    assert before == after                                     # same shapes and element types
    assert after["particle"] == m.n_particles * sv.state.nd["particle"].shape[1] * 3 * 8
    with pytest.raises(InputError, match="unknown storage 'gpu'"):
        Solver(m, storage="gpu")
    with pytest.raises(InputError, match="unknown field_layout 'rows'"):
        Solver(m, storage="fields", field_layout="rows")
    assert sv.field_layout == "soa"                            # the default


def test_a_dropped_scenes_fields_serve_the_next_scene_of_the_same_shapes(tiny):
    """No recompilation per scene: the fields of a garbage-collected scene go back to a free
    list and the next scene of the same shapes runs on them, with its own data."""
    import gc
    _, first = uniaxial(tiny, "fields")
    first.step(300)
    expected = snapshot(first)
    used = {k: first.state.nd[k] for k in schema.HOT_STATE}
    del first
    gc.collect()
    _, again = uniaxial(tiny, "fields")
    again.step(300)
    assert all(again.state.nd[k] is used[k] for k in schema.HOT_STATE)     # the very same fields
    assert_same(expected, snapshot(again))                           # refilled: the same run again
    _, alongside = uniaxial(tiny, "fields")                          # both alive: a new set
    alongside.step(1)
    assert all(alongside.state.nd[k] is not used[k] for k in schema.HOT_STATE)
