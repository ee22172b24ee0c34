"""Specimen files, parameter-set files and the Assembly container (no genesis run here)."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.genesis.assembly import FORMAT, Assembly, vessel_of, vessel_volume
from taichi_gcm.errors import InputError
from taichi_gcm.materials import PARAMETER_SETS
from taichi_gcm.genesis.specimen import (NAMED_SPECIMENS, PARAMETER_FILE, SPECIMEN_DIR, SpecimenSpec,
                                 load_parameter_sets, load_specimen, resolve_assembly_spec)

YADE_SPECIMEN = Path("/work/shared/peers/yade/specimen_7800.npz")

GOOD = """\
[specimen]
name = "probe"
shape = "cylinder"
diameter_mm = 31.7
height_mm = 63.4
d_min_mm = 1.50
d_max_mm = 2.49
porosity = 0.35
seed = 1
isotropic_stress_MPa = 0.1
"""

GOOD_DISC = """\
[specimen]
name = "probe-disc"
shape = "disc"
diameter_mm = 31.7
thickness_mm = 15.85
d_min_mm = 1.50
d_max_mm = 2.49
porosity = 0.35
seed = 1
"""


def _write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text) if isinstance(text, str) else path.write_bytes(text)
    return path


def _edit(text, key, value):
    """Replace (value given) or delete (value None) the line of ``key``."""
    lines = []
    for line in text.splitlines():
        if line.split("=")[0].strip() == key:
            if value is not None:
                lines.append(f"{key} = {value}")
        else:
            lines.append(line)
    return "\n".join(lines) + "\n"


def test_good_file_is_converted_to_si(tmp_path):
    spec = load_specimen(_write(tmp_path, GOOD))
    assert spec.shape == "cylinder" and spec.name == "probe"
    assert spec.diameter == pytest.approx(0.0317) and spec.length == pytest.approx(0.0634)
    assert spec.d_min == pytest.approx(1.5e-3) and spec.d_max == pytest.approx(2.49e-3)
    assert spec.isotropic_stress == pytest.approx(0.1e6)
    assert spec.contact_modulus == pytest.approx(50e9)
    assert spec.geometry == {"kind": "cylinder", "diameter": spec.diameter, "height": spec.length,
                             "axis": "z", "centre": [0.0, 0.0, 0.5 * spec.length]}


def test_disc_geometry_convention(tmp_path):
    spec = load_specimen(_write(tmp_path, GOOD_DISC))
    geo = spec.geometry
    assert geo["kind"] == "disc" and geo["thickness"] == pytest.approx(0.01585)
    axis, centre, radius, half = vessel_of(geo)
    assert axis == 1 and np.allclose(centre, [0.0, 0.0, 0.01585])
    assert radius == pytest.approx(0.01585) and half == pytest.approx(0.01585 / 2)
    assert vessel_volume(geo) == pytest.approx(math.pi * 0.01585**2 * 0.01585)


def test_particle_count_matches_the_paper():
    """PC2004's N = 3V(1-n)/(4 pi Rbar^3) gives the paper's ~7,800 and ~15,600."""
    coarse, fine = resolve_assembly_spec("coarse"), resolve_assembly_spec("fine")
    assert abs(coarse.particle_count() - 7800) / 7800 < 0.01
    assert abs(fine.particle_count() - 15600) / 15600 < 0.01
    tiny, small, disc = (resolve_assembly_spec(n) for n in ("tiny", "small", "tiny-disc"))
    assert 200 <= tiny.particle_count() <= 300
    assert 900 <= small.particle_count() <= 1100
    assert 80 <= disc.particle_count() <= 130


@pytest.mark.parametrize("name", sorted(NAMED_SPECIMENS))
def test_named_specimens_load(name):
    spec = resolve_assembly_spec(name)
    assert spec.name == name
    assert spec.shape == ("disc" if "disc" in name or "brazilian" in name else "cylinder")
    if name.startswith("brazilian"):
        assert spec.diameter == pytest.approx(0.0317) and spec.length == pytest.approx(0.0317 / 2)
    if name in ("coarse", "fine"):
        assert (spec.diameter, spec.length) == pytest.approx((0.0317, 0.0634))


def test_resolve_by_path_and_unknown_name(tmp_path):
    path = _write(tmp_path, GOOD)
    assert resolve_assembly_spec(str(path)).name == "probe"
    with pytest.raises(InputError, match="unknown specimen 'medium'.*coarse"):
        resolve_assembly_spec("medium")
    assert SPECIMEN_DIR.is_dir()


BAD_SPECIMENS = [
    # (edit: key, new value or None to delete, added text), expected words in the message
    (("diametre_mm", None, "diametre_mm = 31.7"), ["diametre_mm", "unknown key", "diameter_mm"]),
    (("seed", None, ""), ["seed", "missing"]),
    (("diameter_mm", '"31.7"', ""), ["diameter_mm", "number"]),
    (("porosity", "nan", ""), ["porosity", "finite"]),
    (("d_max_mm", "inf", ""), ["d_max_mm", "finite"]),
    (("height_mm", "-63.4", ""), ["height_mm", "> 0"]),
    (("d_min_mm", "0.0", ""), ["d_min_mm", "> 0"]),
    (("d_min_mm", "2.6", ""), ["d_min_mm", "larger than d_max_mm"]),
    (("porosity", "0.1", ""), ["porosity", "packable"]),
    (("porosity", "0.95", ""), ["porosity", "packable"]),
    (("d_max_mm", "20.0", ""), ["d_max_mm", "too large"]),
    (("diameter_mm", "0.0317", ""), ["diameter_mm", "metres", "31.7 mm"]),
    (("d_min_mm", "0.0015", ""), ["d_min_mm", "metres"]),
    (("seed", "1.5", ""), ["seed", "integer"]),
    (("seed", "true", ""), ["seed", "integer"]),
    (("seed", "-3", ""), ["seed", "[0, 2^32)"]),
    (("shape", '"sphere"', ""), ["shape", "cylinder"]),
    (("thickness_mm", None, "thickness_mm = 10.0"), ["thickness_mm", "does not apply"]),
    (("isotropic_stress_MPa", "100000.0", ""), ["isotropic_stress_MPa", "looks like Pa"]),
    (("contact_modulus_GPa", None, "contact_modulus_GPa = 5e10"), ["contact_modulus_GPa", "looks like Pa"]),
    (("name", '"a/b"', ""), ["name", "letters"]),
    (("porosity", "true", ""), ["porosity", "number"]),
    (("name", "7", ""), ["name", "string"]),
    (("d_max_mm", "[2.49]", ""), ["d_max_mm", "number"]),
]


@pytest.mark.parametrize("edit, words", BAD_SPECIMENS, ids=[f"{e[0]}={e[1]}" for e, _ in BAD_SPECIMENS])
def test_malformed_specimen_raises_input_error(tmp_path, edit, words):
    key, value, extra = edit
    text = _edit(GOOD, key, value)
    if extra:
        text = text.replace("[specimen]\n", f"[specimen]\n{extra}\n")
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_specimen(path)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message, message


@pytest.mark.parametrize("content, words", [
    (b"", ["empty"]),
    (b"   \n\n", ["empty"]),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", ["binary"]),
    (b"\xff\xfe[specimen]", ["UTF-8"]),
    (b"[specimen\nname = 'x'\n", ["invalid TOML"]),
    (b"[specimen]\nname = \n", ["invalid TOML"]),
    (b"# only a comment\n", ["missing table [specimen]"]),
    (GOOD.encode() + b"\n[genesis]\nsteps = 3\n", ["unknown key 'genesis'"]),
    (b"specimen = 3\n", ["[specimen] must be a table"]),
], ids=["empty", "blank", "binary", "not-utf8", "bad-header", "no-value", "no-table", "extra-table",
        "not-a-table"])
def test_unreadable_specimen_files(tmp_path, content, words):
    path = _write(tmp_path, content)
    with pytest.raises(InputError) as info:
        load_specimen(path)
    assert str(path) in str(info.value)
    for word in words:
        assert word in str(info.value)


def test_missing_file_and_disc_without_thickness(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_specimen(tmp_path / "nope.toml")
    path = _write(tmp_path, _edit(GOOD_DISC, "thickness_mm", None))
    with pytest.raises(InputError, match="missing key 'thickness_mm'"):
        load_specimen(path)


def test_parameter_file_agrees_with_materials():
    sets = load_parameter_sets(PARAMETER_FILE)
    assert set(sets) == set(PARAMETER_SETS)
    for name, material in PARAMETER_SETS.items():
        got = sets[name]
        for field in dataclasses.fields(material):           # to the bit: one Table 1, two spellings
            assert getattr(got, field.name) == getattr(material, field.name), (name, field.name)


@pytest.mark.parametrize("edit, words", [
    (("mu = 0.30", "mu = -0.1"), ["GCM-A1", "mu", ">= 0"]),
    (("eta = 0.25", "eta_ratio = 0.25"), ["GCM-A1", "eta_ratio", "unknown key"]),
    (("tau_MPa = 43.5\n", ""), ["GCM-A1", "tau_MPa", "missing"]),
    (("E_tension_GPa = 50.0", "E_tension_GPa = 50e9"), ["GCM-A1", "E_tension_GPa", "looks like Pa"]),
    (("sigma_t_MPa = 33.5", "sigma_t_MPa = 'high'"), ["GCM-A1", "sigma_t_MPa", "number"]),
])
def test_malformed_parameter_file(tmp_path, edit, words):
    text = PARAMETER_FILE.read_text().replace(*edit, 1)
    path = _write(tmp_path, text, "sets.toml")
    with pytest.raises(InputError) as info:
        load_parameter_sets(path)
    assert str(path) in str(info.value)
    for word in words:
        assert word in str(info.value)


# -- Assembly files ------------------------------------------------------------------------

def _toy_assembly():
    x = np.array([[0.0, 0.0, 0.002], [0.002, 0.0, 0.002], [0.0, 0.002, 0.002]])
    return Assembly(x, np.full(3, 1e-3), np.array([[0, 1], [0, 2]]),
                    {"kind": "cylinder", "diameter": 0.01, "height": 0.004}, {"seed": np.int64(3), "p": 0.5})


def test_assembly_roundtrip(tmp_path):
    a = _toy_assembly()
    path = a.save(tmp_path / "sub" / "toy.npz")
    assert path.is_file() and not list(path.parent.glob("*.tmp"))
    b = Assembly.load(path)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.r, b.r) and np.array_equal(a.edges, b.edges)
    assert b.geometry == a.geometry and b.meta == {"seed": 3, "p": 0.5}
    assert b.edges.dtype == np.int64
    with np.load(path) as raw:
        assert str(raw["format"]) == FORMAT


def test_assembly_rejects_foreign_and_corrupt_files(tmp_path):
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.zeros(3), b=np.ones(2))
    with pytest.raises(InputError, match=r"foreign\.npz.*not a taichi-gcm assembly"):
        Assembly.load(foreign)
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"PK\x03\x04 this is not really a zip file")
    with pytest.raises(InputError, match=r"corrupt\.npz"):
        Assembly.load(corrupt)
    text = tmp_path / "text.npz"
    text.write_text("hello")
    with pytest.raises(InputError, match=r"text\.npz"):
        Assembly.load(text)
    wrong = tmp_path / "wrong.npz"
    np.savez(wrong, format=np.array("other-format-9"), x=np.zeros((1, 3)), r=np.ones(1),
             edges=np.zeros((0, 2), int), geometry=np.array("{}"), meta=np.array("{}"))
    with pytest.raises(InputError, match=r"wrong\.npz.*unsupported assembly format"):
        Assembly.load(wrong)
    with pytest.raises(InputError, match="not found"):
        Assembly.load(tmp_path / "missing.npz")


def test_assembly_validates_arrays():
    a = _toy_assembly()
    with pytest.raises(InputError, match="i < j"):
        Assembly(a.x, a.r, np.array([[1, 0]]), a.geometry)
    with pytest.raises(InputError, match="shape"):
        Assembly(a.x[:2], a.r, a.edges, a.geometry)
    with pytest.raises(InputError, match="kind"):
        Assembly(a.x, a.r, a.edges, {"kind": "sphere", "diameter": 1.0})


@pytest.mark.skipif(not YADE_SPECIMEN.is_file(), reason="YADE peer specimen not present")
def test_yade_peer_specimen_loads():
    a = Assembly.load(YADE_SPECIMEN)
    assert a.n_particles == 7800 and a.n_bonds == 55551
    assert a.geometry["kind"] == "cylinder"
    assert a.geometry["diameter"] == pytest.approx(0.0317) and a.geometry["height"] == pytest.approx(0.0634)
    assert np.all(a.edges[:, 0] < a.edges[:, 1])
    assert a.meta["seed"] == 12345


def test_spec_is_frozen_and_hash_fields():
    spec = resolve_assembly_spec("tiny")
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.seed = 3
    other = dataclasses.replace(spec, source="elsewhere.toml")
    assert other == spec and other.cache_fields() == spec.cache_fields()
    assert isinstance(spec, SpecimenSpec)


def test_atomic_write_gives_files_the_usual_mode(tmp_path):
    import os
    import stat

    from taichi_gcm.rundir.writer import atomic_write
    atomic_write(tmp_path / "result.json", b"{}")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE((tmp_path / "result.json").stat().st_mode) == 0o666 & ~mask
    assert (tmp_path / "result.json").read_bytes() == b"{}" and not list(tmp_path.glob(".*.tmp"))
