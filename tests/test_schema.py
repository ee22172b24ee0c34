"""The packed arrays as schema.py declares them: every allocated array is declared, with
its shape, dtype and vector width; the docs table and the memory report come from the
declaration; the data modules do not import the kernel module; f32 is refused."""
import ast
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.engine import backend, schema as S
from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.errors import InputError
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.memory import declared_layout, memory_layout
from taichi_gcm.engine.model import is_field, vector_width
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.engine.solver import Solver

ROOT = Path(__file__).resolve().parents[1]


def test_column_constants_are_the_kernels_layout():
    assert (S.BC_KN, S.BC_KTH_B, S.BC_GAP, S.BC_WC1, S.BC_FNC, S.N_BOND_CONST) == (0, 9, 10, 11, 13, 14)
    assert (S.PT_U, S.PT_FT, S.PT_D, S.PT_WP, S.N_POINT_F) == (0, 2, 3, 4, 5)
    assert (S.P_X, S.P_XREF, S.P_FEXT, S.P_E, S.P_E0, S.P_EW, S.N_PARTICLE) == (0, 5, 6, 7, 8, 9, 10)
    assert (S.WL_PARTIAL, S.WL_WORK, S.N_WALL_LOAD, 2 * S.WALL_CHUNKS) == (4, 132, 133, 128)
    assert (S.B_E, S.N_BOND_VEC, S.CV_E, S.N_CONTACT_VEC) == (5, 6, 6, 7)
    assert (S.FL_CONTACT_OVERFLOW, S.N_FLAGS, S.LOG_COLS, S.WC_BAND1, S.N_WALL_CONST) == (11, 12, 10, 4, 6)
    assert S.HOT_MODEL == ("bond_ab", "bond_const", "layout", "particle_const", "particle_kind", "csr")
    assert S.HOT_STATE == ("particle", "bond_vec", "point_f", "point_int")


@pytest.mark.parametrize("extras", [{}, dict(contacts=True, external_forces=True, servo=True), "surface",
                                    "softening"])
def test_every_array_is_allocated_as_declared(extras):
    x, r, edges = lattice_cube(3, seed=2)
    b = ModelBuilder()
    b.add_particles(x, r)
    surface, softening = extras == "surface", extras == "softening"
    extras = {} if surface or softening else extras
    material = parameter_set("GCM-A2").with_(G_f1=100.0) if softening else parameter_set("GCM-A2")
    b.add_bonds(edges, material, layout="gcm5", cracked_contact="surface" if surface else "bond")
    if extras:
        b.add_wall((0, 0, -1e-3), (0, 0, 1))
    m = b.finalize(**extras)
    sv = Solver(m)
    sv.step(2)
    st = sv.state
    for owner, arrays in (("model", m.nd), ("state", st.nd)):
        assert set(arrays) == {a.name for a in S.ARRAYS if a.owner == owner}
        for name, nd in arrays.items():
            spec = S.BY_NAME[name]
            assert not is_field(nd) and vector_width(nd) == spec.vec, name
            assert str(nd.dtype) == spec.dtype, name
    sizes = dict(m.sizes, L=st.nd["log"].shape[0], C=st.nd["contact_pair"].shape[0],
                 Q=(st.nd["wall_lists"].shape[0] - m.n_walls - m.n_particles - 2) // 2)
    for name in ("particle_const", "csr", "bond_const", "layout", "wall_const", "particle", "bond_vec",
                 "point_f", "point_int", "wall_load", "flags", "log", "contact_pair", "contact_vec"):
        nd = m.nd[name] if name in m.nd else st.nd[name]
        assert tuple(nd.shape) == S.shape(name, sizes, m.features), name
    assert st.nd["particle"].shape[1] == (S.P_FEXT + 1 if extras else S.P_XREF)
    law = "gcm-bilinear-surface" if surface else "gcm-softening-bilinear" if softening else "gcm-bilinear"
    assert sv.features.bond_law.name == law and sv.features.serial and sv.features.bilinear
    assert m.features.as_dict()["bond_law"] == law
    assert m.nd["bond_const"].shape[1] == (S.BC_WC1 if surface else S.BC_FNC if softening else S.BC_GAP)
    assert st.nd["point_f"].shape[2] == (S.N_POINT_F if softening else S.PT_D)


def test_docs_table_is_the_schema():
    text = (ROOT / "docs" / "engine.md").read_text()
    assert S.markdown_table() in text, "regenerate: python -c 'import taichi_gcm.engine.schema as s; print(s.markdown_table())'"


def test_memory_report_is_the_declaration():
    measured, declared = memory_layout(), declared_layout()
    for key, value in declared.items():
        assert measured[key] == pytest.approx(value, abs=1e-6), key


def test_data_modules_do_not_import_the_kernels():
    import importlib
    for name in ("engine.schema", "engine.model", "engine.builder", "engine.features", "engine.fields",
                 "engine.laws", "labtests.checkpoint", "engine.memory"):
        tree = ast.parse(Path(importlib.import_module(f"taichi_gcm.{name}").__file__).read_text())
        imported = {alias.name for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))
                    for alias in node.names} | {node.module or "" for node in ast.walk(tree)
                                                 if isinstance(node, ast.ImportFrom)}
        leaves = {m.rsplit(".", 1)[-1] for m in imported}
        assert "kernels" not in leaves and "contacts" not in leaves, name


def test_f32_is_refused_with_the_reason():
    with pytest.raises(InputError, match="engine is f64.*future work"):
        backend.init(precision="f32")
    assert backend.current_settings()["precision"] == "f64"
