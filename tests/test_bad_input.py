"""Malformed invocations of every command (issue 13): each ends with exit code 2, exactly
one line on stderr that names the option or file and the reason, no traceback, and
nothing created or changed on disk (the workspace's files, sizes and mtimes are the
same after the call). All in-process through ``taichi_gcm.cli.main``; one short real run
(tiny specimen, 300 steps, checkpoints) is made once and copied, corrupted, per case.

Placeholders in an argv: ``{ws}`` the case's workspace, ``{run}`` its copy of the run
directory (made when the case names it), ``{f:NAME}`` a file NAME written into the
workspace from FILES.
"""
from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.engine import backend
from taichi_gcm.genesis.assembly import FORMAT
from taichi_gcm.rundir.checkpoint import decode, encode
from taichi_gcm.cli import main
from taichi_gcm.rundir.formats import HISTORY_COLUMNS

import input_texts  # noqa: E402  (tests/input_texts.py)
from input_texts import A1, SPEC  # noqa: E402

CORES_LIMIT = backend.MAX_THREADS_PER_CORE * backend.usable_cores()


def toml(table, base, **edits):
    return input_texts.toml(table, base, **edits).encode()


def spec(**edits):
    return toml("specimen", SPEC, **edits)


def params(**edits):
    return toml("MY-SET", A1, **edits)


def npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


# ------------------------------------------------------------------ fixtures, made once
@pytest.fixture(scope="module")
def base(tmp_path_factory, assembly_cache):
    """A finished tiny uniaxial run with checkpoints, the tiny assemblies' arrays."""
    from taichi_gcm.runner.request import load_assembly
    root = tmp_path_factory.mktemp("bad-input-base")
    run = root / "run"
    assert main(["run", "uniaxial", "--assembly", "tiny", "--max-steps", "300", "--checkpoint-every", "100",
                 "--no-render", "--no-progress", "--out", str(run)]) == 0
    cyl, disc = load_assembly("tiny"), load_assembly("tiny-disc")
    return dict(run=run, cyl=cyl, disc=disc)


def native(a, **over) -> bytes:
    """An assembly file of ``a`` (an Assembly) with arrays replaced (None: removed)."""
    arrays = dict(format=np.array(FORMAT), x=a.x, r=a.r, edges=a.edges,
                  geometry=np.array(json.dumps(a.geometry)), meta=np.array("{}"))
    for key, value in over.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    return npz(**arrays)


def geometry(a, **over):
    return np.array(json.dumps({**a.geometry, **over}))


def moved(a, fn):
    x = a.x.copy()
    fn(x)
    return x


def radii(a, i, value):
    r = a.r.copy()
    r[i] = value
    return r


def with_edges(a, extra=None, replace=None):
    e = a.edges.copy()
    if replace is not None:
        e[0] = replace
    if extra is not None:
        e = np.vstack([e, extra])
    return e


def yade(a, **over):
    arrays = dict(x=a.x, r=a.r, edges=a.edges, diameter=np.array(a.geometry["diameter"]),
                  height=np.array(a.geometry["height"]))
    arrays.update(over)
    return npz(**arrays)


# Files the cases write into their workspace: name -> bytes, or a function of the base fixture.
FILES = {
    # specimen files
    "empty.toml": b"",
    "binary.toml": bytes(range(256)) * 4,
    "latin1.toml": b"\xff\xfe[specimen]",
    "invalid.toml": b"[specimen\nname =",
    "no-table.toml": b'name = "x"\n',
    "only-other-table.toml": b'[sample]\nname = "x"\n',
    "table-is-number.toml": b"specimen = 5\n",
    "no-porosity.toml": spec(porosity=None),
    "no-seed.toml": spec(seed=None),
    "misspelt.toml": spec(diamter_mm="10.0"),
    "size-string.toml": spec(diameter_mm='"10"'),
    "size-bool.toml": spec(diameter_mm="true"),
    "size-metres.toml": spec(diameter_mm="0.01"),
    "size-inf.toml": spec(diameter_mm="inf"),
    "height-negative.toml": spec(height_mm="-20.0"),
    "height-zero.toml": spec(height_mm="0.0"),
    "dmin-zero.toml": spec(d_min_mm="0"),
    "porosity-nan.toml": spec(porosity="nan"),
    "porosity-percent.toml": spec(porosity="35"),
    "dmin-above-dmax.toml": spec(d_min_mm="3.0"),
    "shape-cube.toml": spec(shape='"cube"'),
    "stress-pa.toml": spec(isotropic_stress_MPa="100000"),
    "modulus-pa.toml": spec(contact_modulus_GPa="50e9"),
    "seed-float.toml": spec(seed="1.5"),
    "seed-negative.toml": spec(seed="-1"),
    "seed-huge.toml": spec(seed="99999999999"),
    "particles-big.toml": spec(d_max_mm="6.0"),
    "too-few.toml": spec(d_min_mm="4.5", d_max_mm="4.9", height_mm="10.0"),
    "too-many.toml": spec(diameter_mm="500.0", height_mm="1000.0", d_min_mm="0.5", d_max_mm="0.6"),
    "bad-name.toml": spec(name='"a b/c"'),
    "disc.toml": spec(shape='"disc"', height_mm=None, thickness_mm="5.0"),
    "disc-with-height.toml": spec(shape='"disc"'),
    "disc-no-thickness.toml": spec(shape='"disc"', height_mm=None),
    "cylinder-thickness.toml": spec(thickness_mm="5.0"),
    # 1.6 million particles: bonds x 256 points would need ~100 GiB (estimate)
    "huge.toml": spec(diameter_mm="150.0", height_mm="300.0", d_min_mm="1.5", d_max_mm="1.7"),
    "cyl-spec.toml": spec(),
    # parameter files
    "p-strength-pa.toml": params(sigma_t_MPa="33.5e6"),
    "p-mu-negative.toml": params(mu="-0.1"),
    "p-no-tau.toml": params(tau_MPa=None),
    "p-modulus-word.toml": params(E_tension_GPa='"fifty"'),
    "p-modulus-pa.toml": params(E_compression_GPa="50e9"),
    "p-eta-big.toml": params(eta="50.0"),
    "p-density.toml": params(density_kg_m3="2.65"),
    "p-unknown-key.toml": params(sigma_c_GPa="0.2"),
    "p-gf1-negative.toml": params(G_f1_J_m2="-10.0"),
    "p-gf2-huge.toml": params(G_f2_J_m2="5e7"),
    "p-gf1-word.toml": params(G_f1_J_m2='"lots"'),
    "p-gf2-nan.toml": params(G_f2_J_m2="nan"),
    "p-slit-one.toml": params(slit_fraction="1.0"),
    "p-slit-negative.toml": params(slit_fraction="-0.1"),
    "p-slit-gapped.toml": params(slit_gapped_fraction="1.5"),
    "p-sigma-c-zero.toml": params(sigma_c_MPa="0.0"),
    "p-sigma-c-pa.toml": params(sigma_c_MPa="2e8"),
    "p-nan.toml": params(mu="nan"),
    "p-empty.toml": b"",
    "p-not-table.toml": b"GCM = 3\n",
    "p-ok.toml": params(),
    "p-dotted-name.toml": toml("MY-SET.4", A1),     # [MY-SET.4]: TOML's table MY-SET holding a table '4'
    # assembly files
    "garbage.npz": b"\x00garbage" * 50,
    "zero-bytes.npz": b"",
    "foreign.npz": npz(a=np.arange(3)),
    "cut.npz": lambda b: native(b["cyl"])[:300],
    "other-format.npz": lambda b: native(b["cyl"], format=np.array("taichi-gcm-assembly-0")),
    "no-geometry.npz": lambda b: native(b["cyl"], geometry=None),
    "no-edges.npz": lambda b: native(b["cyl"], edges=None),
    "geometry-not-json.npz": lambda b: native(b["cyl"], geometry=np.array("{kind: cylinder")),
    "geometry-list.npz": lambda b: native(b["cyl"], geometry=np.array("[1, 2]")),
    "geometry-kind.npz": lambda b: native(b["cyl"], geometry=geometry(b["cyl"], kind="sphere")),
    "nan-height.npz": lambda b: native(b["cyl"], geometry=np.array(json.dumps({"kind": "cylinder", "diameter": 0.01,
                                                                           "height": float("nan")}))),
    "zero-height.npz": lambda b: native(b["cyl"], geometry=geometry(b["cyl"], height=0.0)),
    "negative-diameter.npz": lambda b: native(b["cyl"], geometry=geometry(b["cyl"], diameter=-0.01)),
    "string-diameter.npz": lambda b: native(b["cyl"], geometry=geometry(b["cyl"], diameter="10 mm")),
    "no-thickness.npz": lambda b: native(b["disc"], geometry=np.array(json.dumps({"kind": "disc",
                                                                                  "diameter": 0.01}))),
    "meta-not-json.npz": lambda b: native(b["cyl"], meta=np.array("{oops")),
    "meta-list.npz": lambda b: native(b["cyl"], meta=np.array("[]")),
    "x-2d.npz": lambda b: native(b["cyl"], x=b["cyl"].x[:, :2]),
    "x-short.npz": lambda b: native(b["cyl"], x=b["cyl"].x[:-1]),
    "r-column.npz": lambda b: native(b["cyl"], r=b["cyl"].r[:, None]),
    "x-text.npz": lambda b: native(b["cyl"], x=np.full((len(b["cyl"].r), 3), "a")),
    "edges-3.npz": lambda b: native(b["cyl"], edges=np.zeros((4, 3), np.int64)),
    "edges-fraction.npz": lambda b: native(b["cyl"], edges=b["cyl"].edges + 0.5),
    "edges-range.npz": lambda b: native(b["cyl"], edges=with_edges(b["cyl"], replace=[0, 10**6])),
    "edges-negative.npz": lambda b: native(b["cyl"], edges=with_edges(b["cyl"], replace=[-1, 3])),
    "edges-self.npz": lambda b: native(b["cyl"], edges=with_edges(b["cyl"], replace=[4, 4])),
    "edges-unsorted.npz": lambda b: native(b["cyl"], edges=with_edges(b["cyl"], replace=[9, 2])),
    "edges-duplicate.npz": lambda b: native(b["cyl"], edges=with_edges(b["cyl"], extra=b["cyl"].edges[:1])),
    "coincident.npz": lambda b: native(b["cyl"], x=moved(b["cyl"], lambda x: x.__setitem__(7, x[3]))),
    "no-particles.npz": lambda b: native(b["cyl"], x=np.zeros((0, 3)), r=np.zeros(0), edges=np.zeros((0, 2), int)),
    "one-particle.npz": lambda b: native(b["cyl"], x=b["cyl"].x[:1], r=b["cyl"].r[:1], edges=np.zeros((0, 2), int)),
    "nan-x.npz": lambda b: native(b["cyl"], x=moved(b["cyl"], lambda x: x.__setitem__((5, 2), np.nan))),
    "inf-x.npz": lambda b: native(b["cyl"], x=moved(b["cyl"], lambda x: x.__setitem__((5, 0), np.inf))),
    "zero-r.npz": lambda b: native(b["cyl"], r=radii(b["cyl"], 3, 0.0)),
    "negative-r.npz": lambda b: native(b["cyl"], r=radii(b["cyl"], 3, -1e-3)),
    "nan-r.npz": lambda b: native(b["cyl"], r=radii(b["cyl"], 3, np.nan)),
    "cyl.npz": lambda b: native(b["cyl"]),
    "disc.npz": lambda b: native(b["disc"]),
    "yade-nan-height.npz": lambda b: yade(b["cyl"], height=np.array(np.nan)),
    "yade-negative-diameter.npz": lambda b: yade(b["cyl"], diameter=np.array(-0.01)),
    "yade-array-height.npz": lambda b: yade(b["cyl"], height=np.ones(3)),
    # an output path that is a file
    "a-file": b"x",
}

LONG = "n" * 300                   # a path component longer than NAME_MAX (255)
DEEP = "/".join(["d" * 200] * 25)  # a path longer than PATH_MAX (4096)

RUN = ["run", "uniaxial", "--assembly", "tiny", "--no-render", "--no-progress"]
TRI = ["run", "triaxial", "--assembly", "tiny", "--no-render", "--no-progress"]
BRA = ["run", "brazilian", "--assembly", "tiny-disc", "--no-render", "--no-progress"]
SPECIMEN = ["run", "uniaxial", "--no-render", "--no-progress", "--specimen"]
ASSEMBLY = ["run", "uniaxial", "--no-render", "--no-progress", "--assembly"]
PARAMS = RUN + ["--params"]
OUT = ["--out", "{ws}/out"]

# id -> (argv, fragment the one stderr line must hold)
RUN_CASES = {
    "rate-word": (RUN + ["--rate", "abc"], "--rate must be a number, got 'abc'"),
    "rate-negative": (RUN + ["--rate=-1e-8"], "--rate must be > 0, got -1e-8"),
    "rate-zero": (RUN + ["--rate", "0"], "--rate must be > 0, got 0"),
    "rate-nan": (RUN + ["--rate", "nan"], "--rate must be a finite number, got nan"),
    "rate-inf": (RUN + ["--rate", "inf"], "--rate must be a finite number, got inf"),
    "rate-crushes": (RUN + ["--rate", "1.0"], "would crush the 20 mm specimen"),
    "rate-too-fast": (RUN + ["--rate", "1e-6"], "x the paper's"),
    "alpha-one": (RUN + ["--alpha", "1"], "--alpha must be < 1, got 1"),
    "alpha-above-one": (RUN + ["--alpha", "1.5"], "--alpha must be < 1, got 1.5"),
    "alpha-negative": (RUN + ["--alpha=-0.1"], "--alpha must be >= 0, got -0.1"),
    "alpha-nan": (RUN + ["--alpha", "nan"], "--alpha must be a finite number, got nan"),
    "alpha-word": (RUN + ["--alpha", "high"], "--alpha must be a number, got 'high'"),
    "stop-fraction-zero": (RUN + ["--stop-fraction", "0"], "--stop-fraction must be > 0, got 0"),
    "stop-fraction-one": (RUN + ["--stop-fraction", "1"], "--stop-fraction must be < 1, got 1"),
    "stop-fraction-percent": (RUN + ["--stop-fraction", "70"], "--stop-fraction must be < 1, got 70"),
    "stop-fraction-negative": (RUN + ["--stop-fraction=-0.5"], "--stop-fraction must be > 0, got -0.5"),
    "stop-fraction-nan": (RUN + ["--stop-fraction", "nan"], "--stop-fraction must be a finite number, got nan"),
    "max-strain-zero": (RUN + ["--max-strain", "0"], "--max-strain must be > 0, got 0"),
    "max-strain-negative": (RUN + ["--max-strain=-0.01"], "--max-strain must be > 0, got -0.01"),
    "max-strain-percent": (RUN + ["--max-strain", "2"], "--max-strain must be <= 0.5, got 2"),
    "max-strain-inf": (RUN + ["--max-strain", "inf"], "--max-strain must be a finite number, got inf"),
    "max-steps-zero": (RUN + ["--max-steps", "0"], "--max-steps must be a whole number >= 1, got 0"),
    "max-steps-negative": (RUN + ["--max-steps=-5"], "--max-steps must be a whole number >= 1, got -5"),
    "max-steps-fraction": (RUN + ["--max-steps", "1.5"], "--max-steps must be a whole number, got '1.5'"),
    "max-steps-word": (RUN + ["--max-steps", "many"], "--max-steps must be a whole number, got 'many'"),
    "record-every-zero": (RUN + ["--record-every", "0"], "--record-every must be a whole number in [1, 1000000], got 0"),
    "record-every-huge": (RUN + ["--record-every", "2000000"], "--record-every must be a whole number in [1, 1000000]"),
    "record-every-word": (RUN + ["--record-every", "x"], "--record-every must be a whole number"),
    "checkpoint-off-sync": (RUN + ["--checkpoint-every", "150"], "must be a multiple of --record-every 100"),
    "checkpoint-zero": (RUN + ["--checkpoint-every", "0"], "--checkpoint-every must be a whole number >= 1, got 0"),
    "checkpoint-word": (RUN + ["--checkpoint-every", "often"], "--checkpoint-every must be a whole number"),
    "threads-zero": (RUN + ["--threads", "0"], "--threads must be a whole number >= 1, got 0"),
    "threads-negative": (RUN + ["--threads=-2"], "--threads must be a whole number >= 1, got -2"),
    "threads-word": (RUN + ["--threads", "all"], "--threads must be a whole number, got 'all'"),
    "threads-10000": (RUN + ["--threads", "10000"], f"--threads must be in [1, {CORES_LIMIT}]"),
    "threads-just-above": (RUN + ["--threads", str(CORES_LIMIT + 1)], f"got {CORES_LIMIT + 1}"),
    "arch-unknown": (RUN + ["--arch", "tpu"], "argument --arch: invalid choice: 'tpu'"),
    "confinement-negative": (TRI + ["--confinement=-5"], "--confinement must be >= 0, got -5"),
    "confinement-nan": (TRI + ["--confinement", "nan"], "--confinement must be a finite number, got nan"),
    "confinement-inf": (TRI + ["--confinement", "inf"], "--confinement must be a finite number, got inf"),
    "confinement-word": (TRI + ["--confinement", "ten"], "--confinement must be a number, got 'ten'"),
    "confinement-in-pa": (TRI + ["--confinement", "5e6"], "implausible: give it in MPa"),
    "membrane-unknown": (TRI + ["--membrane", "sideways"], "argument --membrane: invalid choice: 'sideways'"),
    "membrane-empty": (TRI + ["--membrane", ""], "argument --membrane: invalid choice: ''"),
    "rate-control-unknown": (TRI + ["--rate-control", "fast"], "argument --rate-control: invalid choice: 'fast'"),
    "cracked-contact-unknown": (TRI + ["--cracked-contact", "glue"], "argument --cracked-contact: invalid choice: 'glue'"),
    "confinement-above-strength": (TRI + ["--confinement", "800"], "--confinement 800 MPa is far above"),
    "confinement-uniaxial": (RUN + ["--confinement", "5"], "only applied in the triaxial test"),
    "confinement-brazilian": (BRA + ["--confinement", "5"], "only applied in the triaxial test"),
    "layout-unknown": (RUN + ["--layout", "gcm7"], "--layout: unknown local-point layout 'gcm7'"),
    "layout-empty": (RUN + ["--layout", ""], "--layout: unknown local-point layout ''"),
    "layout-one-ring-count": (RUN + ["--layout", "rings(3)"], "--layout: unknown local-point layout 'rings(3)'"),
    "layout-no-rings": (RUN + ["--layout", "rings(0,4)"], "--layout: rings(0, 4): need n_rings >= 1"),
    "layout-two-per-ring": (RUN + ["--layout", "rings(2,2)"], "need n_rings >= 1 and points_per_ring >= 3"),
    "layout-400-points": (RUN + ["--layout", "rings(20,20)"], "rings(20,20) has 400 points per bond, more than 256"),
    "layout-huge": (RUN + ["--layout", "rings(100000,100000)"], "has 10000000000 points per bond"),
    "layout-astronomic": (RUN + ["--layout", "rings:99999999999999:99999999999999"], "points per bond, more than 256"),
    "params-unknown": (PARAMS + ["GCM-Z9"], "unknown parameter set 'GCM-Z9'"),
    "params-empty": (PARAMS + [""], "--params must be a parameter-set name"),
    "params-missing-file": (PARAMS + ["nowhere.toml:X"], "nowhere.toml: file not found"),
    "specimen-unknown": (["run", "uniaxial", "--assembly", "no-such", "--no-render"], "unknown specimen 'no-such'"),
    "assembly-missing-npz": (ASSEMBLY + ["nowhere.npz"], "assembly file nowhere.npz does not exist"),
    "brazilian-on-cylinder": (["run", "brazilian", "--assembly", "tiny", "--no-render"],
                              "the brazilian test needs a disc specimen; tiny is a cylinder"),
    "uniaxial-on-disc": (["run", "uniaxial", "--assembly", "tiny-disc", "--no-render"],
                         "the uniaxial test needs a cylinder specimen; tiny-disc is a disc"),
    "triaxial-on-disc": (["run", "triaxial", "--assembly", "small-disc", "--no-render"],
                         "the triaxial test needs a cylinder specimen; small-disc is a disc"),
    "test-unknown": (["run", "shear"], "argument test: invalid choice: 'shear'"),
    "test-missing": (["run"], "the following arguments are required: test"),
    "option-unknown": (RUN + ["--confinment", "5"], "unrecognized arguments: --confinment"),
    "assembly-and-specimen": (RUN + ["--specimen", "{f:p-ok.toml}"], "give either --assembly or --specimen"),
    "out-is-a-file": (RUN + ["--out", "{f:a-file}"], "a-file: exists and is not a directory"),
    "out-below-a-file": (RUN + ["--out", "{f:a-file}/run"], "a-file is a file, not a directory"),
    "out-name-too-long": (RUN + ["--out", "{ws}/" + LONG], "bytes, longer than the file system allows (255"),
    "out-path-too-long": (RUN + ["--out", "{ws}/" + DEEP], "longer than the file system allows (4096)"),
    "out-unwritable-proc": (RUN + ["--out", "/proc/taichi-gcm-run"], "--out /proc/taichi-gcm-run: cannot write in /proc"),
    "out-unwritable-sys": (RUN + ["--out", "/sys/taichi-gcm-run"], "--out /sys/taichi-gcm-run: cannot write in /sys"),
    "out-empty": (RUN + ["--out", ""], "--out is empty"),
    "scene-too-large": (SPECIMEN + ["{f:huge.toml}", "--layout", "rings(16,16)"],
                        "GiB of memory available"),
    "no-command": ([], "give a command: run, resume"),
    "command-unknown": (["simulate"], "argument command: invalid choice: 'simulate'"),
}

SPECIMEN_CASES = {
    "empty": ("empty.toml", "the file is empty"),
    "binary": ("binary.toml", "binary file, expected TOML text"),
    "not-utf8": ("latin1.toml", "not UTF-8 text"),
    "invalid-toml": ("invalid.toml", "invalid TOML"),
    "no-table": ("no-table.toml", "[top level] unknown key 'name'"),
    "other-table": ("only-other-table.toml", "[top level] unknown key 'sample'"),
    "table-is-number": ("table-is-number.toml", "[specimen] must be a table, got int"),
    "no-porosity": ("no-porosity.toml", "[specimen] missing key 'porosity'"),
    "no-seed": ("no-seed.toml", "[specimen] missing key 'seed'"),
    "misspelt-key": ("misspelt.toml", "did you mean 'diameter_mm'?"),
    "size-string": ("size-string.toml", "diameter_mm must be a number, got str '10'"),
    "size-bool": ("size-bool.toml", "diameter_mm must be a number, got bool"),
    "size-metres": ("size-metres.toml", "it looks like metres"),
    "size-inf": ("size-inf.toml", "diameter_mm must be finite, got inf"),
    "height-negative": ("height-negative.toml", "height_mm must be > 0, got -20"),
    "height-zero": ("height-zero.toml", "height_mm must be > 0, got 0"),
    "dmin-zero": ("dmin-zero.toml", "d_min_mm must be > 0, got 0"),
    "porosity-nan": ("porosity-nan.toml", "porosity must be finite, got nan"),
    "porosity-percent": ("porosity-percent.toml", "outside the packable range"),
    "dmin-above-dmax": ("dmin-above-dmax.toml", "is larger than d_max_mm"),
    "shape-cube": ("shape-cube.toml", "must be 'cylinder' or 'disc'"),
    "stress-in-pa": ("stress-pa.toml", "it looks like Pa"),
    "modulus-in-pa": ("modulus-pa.toml", "contact_modulus_GPa = 5e+10 is outside the plausible range"),
    "seed-float": ("seed-float.toml", "seed must be an integer"),
    "seed-negative": ("seed-negative.toml", "seed must be in [0, 2^32), got -1"),
    "seed-huge": ("seed-huge.toml", "seed must be in [0, 2^32)"),
    "particles-too-big": ("particles-big.toml", "too large for the specimen"),
    "too-few-particles": ("too-few.toml", "(at least 10 needed)"),
    "too-many-particles": ("too-many.toml", "more than the 2000000 NumPy genesis handles"),
    "bad-name": ("bad-name.toml", "[specimen] name must be 1-64 characters"),
    "disc-in-uniaxial": ("disc.toml", "the uniaxial test needs a cylinder specimen"),
    "disc-with-height": ("disc-with-height.toml", "height_mm does not apply to shape = 'disc'"),
    "disc-without-thickness": ("disc-no-thickness.toml", "missing key 'thickness_mm'"),
    "cylinder-with-thickness": ("cylinder-thickness.toml", "thickness_mm does not apply to shape = 'cylinder'"),
}

PARAMS_CASES = {
    "strength-in-pa": ("p-strength-pa.toml", "MY-SET", "sigma_t_MPa = 3.35e+07 is outside the plausible range"),
    "mu-negative": ("p-mu-negative.toml", "MY-SET", "mu must be >= 0"),
    "no-tau": ("p-no-tau.toml", "MY-SET", "[MY-SET] missing key 'tau_MPa'"),
    "modulus-word": ("p-modulus-word.toml", "MY-SET", "E_tension_GPa must be a number, got str"),
    "modulus-in-pa": ("p-modulus-pa.toml", "MY-SET", "it looks like Pa"),
    "eta-out-of-range": ("p-eta-big.toml", "MY-SET", "eta = 50 is outside the plausible range"),
    "density-out-of-range": ("p-density.toml", "MY-SET", "density_kg_m3 = 2.65 is outside the plausible range"),
    "unknown-key": ("p-unknown-key.toml", "MY-SET", "[MY-SET] unknown key 'sigma_c_GPa'; did you mean 'sigma_c_MPa'?"),
    "fracture-energy-negative": ("p-gf1-negative.toml", "MY-SET", "[MY-SET] G_f1_J_m2 must be in [0, 1e+06] J/m2, got -10"),
    "fracture-energy-huge": ("p-gf2-huge.toml", "MY-SET", "[MY-SET] G_f2_J_m2 must be in [0, 1e+06] J/m2, got 5e+07"),
    "fracture-energy-word": ("p-gf1-word.toml", "MY-SET", "[MY-SET] G_f1_J_m2 must be a number, got str"),
    "fracture-energy-nan": ("p-gf2-nan.toml", "MY-SET", "[MY-SET] G_f2_J_m2 must be finite, got nan"),
    "slit-fraction-one": ("p-slit-one.toml", "MY-SET", "[MY-SET] slit_fraction must be in [0, 1), got 1"),
    "slit-fraction-negative": ("p-slit-negative.toml", "MY-SET", "[MY-SET] slit_fraction must be in [0, 1), got -0.1"),
    "slit-gapped-above-one": ("p-slit-gapped.toml", "MY-SET",
                              "[MY-SET] slit_gapped_fraction must be in [0, 1], got 1.5"),
    "cap-zero": ("p-sigma-c-zero.toml", "MY-SET", "[MY-SET] sigma_c_MPa must be > 0, got 0"),
    "cap-in-pa": ("p-sigma-c-pa.toml", "MY-SET", "sigma_c_MPa = 2e+08 is outside the plausible range"),
    "mu-nan": ("p-nan.toml", "MY-SET", "mu must be finite, got nan"),
    "empty-file": ("p-empty.toml", "MY-SET", "the file is empty"),
    "not-a-table": ("p-not-table.toml", "GCM", "[GCM] must be a table, got int"),
    "dotted-set-name": ("p-dotted-name.toml", "MY-SET",
                        "[MY-SET.4] is read as a table '4' inside [MY-SET]: TOML splits table names at dots"),
    "unknown-set": ("p-ok.toml", "NOPE", "no parameter set 'NOPE'; it has MY-SET"),
}

ASSEMBLY_CASES = {
    "garbage": ("garbage.npz", "not an .npz assembly file (no zip signature)"),
    "zero-bytes": ("zero-bytes.npz", "not an .npz assembly file (no zip signature)"),
    "foreign-npz": ("foreign.npz", "not a taichi-gcm assembly (no 'format' key)"),
    "cut-mid-file": ("cut.npz", "not a readable .npz assembly file"),
    "other-format": ("other-format.npz", "unsupported assembly format 'taichi-gcm-assembly-0'"),
    "no-geometry": ("no-geometry.npz", "missing array(s) geometry"),
    "no-edges": ("no-edges.npz", "missing array(s) edges"),
    "geometry-not-json": ("geometry-not-json.npz", "corrupt assembly file (JSONDecodeError"),
    "geometry-not-object": ("geometry-list.npz", "geometry must be a JSON object, got list"),
    "geometry-kind": ("geometry-kind.npz", "geometry kind must be one of ('cylinder', 'disc'), got 'sphere'"),
    "nan-height": ("nan-height.npz", "geometry height of the cylinder must be finite and > 0 [m], got nan"),
    "zero-height": ("zero-height.npz", "geometry height of the cylinder must be finite and > 0 [m], got 0.0"),
    "negative-diameter": ("negative-diameter.npz", "geometry diameter of the cylinder must be finite and > 0"),
    "string-diameter": ("string-diameter.npz", "geometry diameter of the cylinder must be a number [m], got '10 mm'"),
    "disc-no-thickness": ("no-thickness.npz", "geometry thickness of the disc must be a number [m], got None"),
    "meta-not-json": ("meta-not-json.npz", "corrupt assembly file (JSONDecodeError"),
    "meta-not-object": ("meta-list.npz", "meta must be a JSON object, got list"),
    "x-two-columns": ("x-2d.npz", "x has shape (246, 2), expected (246, 3)"),
    "x-one-short": ("x-short.npz", "x has shape (245, 3), expected (246, 3)"),
    "r-column": ("r-column.npz", "r has shape (246, 1), expected (N,)"),
    "x-text": ("x-text.npz", "x must be numbers, got dtype <U1"),
    "edges-three-columns": ("edges-3.npz", "edges has shape (4, 3), expected (M, 2)"),
    "edges-fractional": ("edges-fraction.npz", "edges must be whole particle indices"),
    "edges-out-of-range": ("edges-range.npz", "edge 0 is [0, 1000000]"),
    "edges-negative": ("edges-negative.npz", "edge 0 is [-1, 3]"),
    "edges-self-loop": ("edges-self.npz", "edge 0 is [4, 4]"),
    "edges-unsorted": ("edges-unsorted.npz", "edge 0 is [9, 2]"),
    "edges-duplicate": ("edges-duplicate.npz", "duplicate edges: the pair"),
    "coincident-particles": ("coincident.npz", "coincident particles: 3 and 7 have the same centre"),
    "no-particles": ("no-particles.npz", "0 particles; a specimen needs at least 2"),
    "one-particle": ("one-particle.npz", "1 particle; a specimen needs at least 2"),
    "nan-position": ("nan-x.npz", "x of particle 5 is"),
    "inf-position": ("inf-x.npz", "x of particle 5 is [inf"),
    "zero-radius": ("zero-r.npz", "r of particle 3 is 0.0"),
    "negative-radius": ("negative-r.npz", "r of particle 3 is -0.001"),
    "nan-radius": ("nan-r.npz", "r of particle 3 is nan"),
    "yade-nan-height": ("yade-nan-height.npz", "geometry height of the cylinder must be finite and > 0"),
    "yade-negative-diameter": ("yade-negative-diameter.npz", "geometry diameter of the cylinder must be finite"),
    "yade-array-height": ("yade-array-height.npz", "corrupt assembly file"),
}

TESTS_ON_ASSEMBLY = {
    "disc-assembly-in-uniaxial": (["run", "uniaxial", "--assembly", "{f:disc.npz}", "--no-render"],
                                  "the uniaxial test needs a cylinder specimen; {ws}/disc.npz is a disc"),
    "disc-assembly-in-triaxial": (["run", "triaxial", "--assembly", "{f:disc.npz}", "--no-render"],
                                  "the triaxial test needs a cylinder specimen; {ws}/disc.npz is a disc"),
    "cylinder-assembly-in-brazilian": (["run", "brazilian", "--assembly", "{f:cyl.npz}", "--no-render"],
                                       "the brazilian test needs a disc specimen; {ws}/cyl.npz is a cylinder"),
    "cylinder-specimen-in-brazilian": (["run", "brazilian", "--specimen", "{f:cyl-spec.toml}", "--no-render"],
                                       "the brazilian test needs a disc specimen; {ws}/cyl-spec.toml is a cylinder"),
    "rate-crushes-assembly": (["run", "uniaxial", "--assembly", "{f:cyl.npz}", "--rate", "1.0", "--no-render"],
                              "would crush the 20 mm specimen"),
}

ALL_RUN = dict(RUN_CASES)
ALL_RUN.update({f"specimen-file-{k}": (SPECIMEN + [f"{{f:{f}}}"], m) for k, (f, m) in SPECIMEN_CASES.items()})
ALL_RUN.update({f"params-file-{k}": (PARAMS + [f"{{f:{f}}}:{s}"], m) for k, (f, s, m) in PARAMS_CASES.items()})
ALL_RUN.update({f"assembly-file-{k}": (ASSEMBLY + [f"{{f:{f}}}"], m) for k, (f, m) in ASSEMBLY_CASES.items()})
ALL_RUN.update(TESTS_ON_ASSEMBLY)

CAMPAIGN = ["table2", "--assembly", "tiny", "--disc", "tiny-disc"]
STUDY = ["study", "--assembly", "tiny", "--disc", "tiny-disc", "--quick"]
OTHER_CASES = {
    # table2
    "table2-sets-comma": (CAMPAIGN + ["--sets", ","], "--sets names no parameter set"),
    "table2-sets-twice": (CAMPAIGN + ["--sets", "GCM-A1,GCM-A1"], "--sets names GCM-A1 more than once"),
    "table2-sets-unknown": (CAMPAIGN + ["--sets", "GCM-Z9"], "unknown parameter set 'GCM-Z9'"),
    "table2-confinements-word": (CAMPAIGN + ["--sets", "GCM-A1", "--confinements", "five"], "--confinements must be"),
    "table2-confinements-empty": (CAMPAIGN + ["--sets", "GCM-A1", "--confinements", ","], "--confinements needs"),
    "table2-confinements-negative": (CAMPAIGN + ["--sets", "GCM-A1", "--confinements", "5,-10"],
                                     "--confinements needs at least one confinement > 0"),
    "table2-confinements-nan": (CAMPAIGN + ["--sets", "GCM-A1", "--confinements", "5,nan"],
                                "--confinements must be finite confinements > 0 MPa, got 5, nan"),
    "table2-confinements-inf": (CAMPAIGN + ["--sets", "GCM-A1", "--confinements", "inf"],
                                "--confinements must be finite confinements > 0 MPa, got inf"),
    "table2-workers-zero": (CAMPAIGN + ["--workers", "0"], "--workers must be > 0, got 0"),
    "table2-workers-10000": (CAMPAIGN + ["--sets", "GCM-A1", "--workers", "10000"],
                             f"--workers must be in [1, {CORES_LIMIT}]"),
    "table2-scheduler-nobody": (CAMPAIGN + ["--sets", "GCM-A1", "--scheduler", "tcp://127.0.0.1:1"],
                                "--scheduler tcp://127.0.0.1:1: no scheduler answers there"),
    "table2-scheduler-no-port": (CAMPAIGN + ["--sets", "GCM-A1", "--scheduler", "tcp://localhost"],
                                 "--scheduler 'tcp://localhost': expected an address such as tcp://HOST:8786"),
    "table2-scheduler-bad-port": (CAMPAIGN + ["--sets", "GCM-A1", "--scheduler", "127.0.0.1:99999"],
                                  "expected an address such as tcp://HOST:8786"),
    "table2-layout": (CAMPAIGN + ["--sets", "GCM-A1", "--layout", "pcm5"], "--layout: unknown local-point layout"),
    "table2-disc-as-cylinder": (["table2", "--sets", "GCM-A1", "--assembly", "tiny-disc", "--disc", "tiny-disc"],
                                "the uniaxial test needs a cylinder specimen; tiny-disc is a disc"),
    "table2-cylinder-as-disc": (["table2", "--sets", "GCM-A1", "--assembly", "tiny", "--disc", "tiny"],
                                "the brazilian test needs a disc specimen; tiny is a cylinder"),
    "table2-rate-negative": (CAMPAIGN + ["--rate=-1"], "--rate must be > 0, got -1"),
    "table2-brazilian-rate-word": (CAMPAIGN + ["--brazilian-rate", "slow"], "--brazilian-rate must be a number"),
    "table2-out-file": (CAMPAIGN + ["--sets", "GCM-A1", "--out", "{f:a-file}"], "exists and is not a directory"),
    "table2-out-below-file": (CAMPAIGN + ["--sets", "GCM-A1", "--out", "{f:a-file}/t2"], "is a file, not a directory"),
    "table2-bad-assembly-file": (["table2", "--sets", "GCM-A1", "--assembly", "{f:nan-height.npz}", "--disc",
                                  "tiny-disc"], "nan-height.npz: geometry height"),
    # study
    "study-params": (STUDY + ["--params", "GCM-Z9"], "unknown parameter set 'GCM-Z9'"),
    "study-assembly-missing": (["study", "--assembly", "nowhere.npz", "--quick"], "assembly file nowhere.npz does not exist"),
    "study-assembly-corrupt": (["study", "--assembly", "{f:coincident.npz}", "--disc", "tiny-disc", "--quick"],
                               "coincident.npz: assembly: coincident particles"),
    "study-assembly-is-disc": (["study", "--assembly", "tiny-disc", "--quick"], "needs a cylinder specimen"),
    "study-disc-is-cylinder": (["study", "--assembly", "tiny", "--disc", "tiny", "--quick"], "needs a disc specimen"),
    "study-resolution-unknown": (STUDY + ["--resolutions", "tiny,no-such"], "unknown specimen 'no-such'"),
    "study-rates-comma": (STUDY + ["--rates", ","], "--rates names no rate multiple"),
    "study-rates-word": (STUDY + ["--rates", "fast"], "--rates: expected comma-separated numbers"),
    "study-rates-negative": (STUDY + ["--rates", "2,-1"], "--rates: every value must be > 0"),
    "study-rates-too-fast": (STUDY + ["--rates", "100"], "x the paper's"),
    "study-layouts-unknown": (STUDY + ["--layouts", "pcm;gcm7"], "--layouts: unknown local-point layout 'gcm7'"),
    "study-layouts-empty": (STUDY + ["--layouts", ";"], "--layouts names no layout"),
    "study-layouts-huge": (STUDY + ["--layouts", "rings(1000,1000)"], "--layouts: local-point layout rings(1000,1000)"),
    "study-alphas-one": (STUDY + ["--alphas", "0.5,1.5"], "--alphas: damping must be in (0, 1)"),
    "study-reference-layout": (STUDY + ["--reference", "0.5:gcm9"], "--reference: unknown local-point layout 'gcm9'"),
    "study-reference-rate": (STUDY + ["--reference", "slow:gcm5"], "--reference: expected comma-separated numbers"),
    "study-base-rate-zero": (STUDY + ["--base-rate", "0"], "--base-rate must be > 0, got 0"),
    "study-out-file": (STUDY + ["--out", "{f:a-file}"], "exists and is not a directory"),
    "study-out-too-long": (STUDY + ["--out", "{ws}/" + LONG], "longer than the file system allows"),
    # cube
    "cube-n-side-zero": (["cube", "--n-side", "0"], "--n-side must be > 0, got 0"),
    "cube-n-side-one": (["cube", "--n-side", "1"], "--n-side must be a whole number >= 2"),
    "cube-n-side-huge": (["cube", "--n-side", "1000"], "--n-side 1000 makes 1,000,000,000 particles"),
    "cube-n-side-word": (["cube", "--n-side", "six"], "--n-side must be a whole number, got 'six'"),
    "cube-layout": (["cube", "--layout", "gcm7"], "--layout: unknown local-point layout 'gcm7'"),
    "cube-layout-huge": (["cube", "--layout", "rings(100000,100000)"], "--layout: local-point layout rings("),
    "cube-params": (["cube", "--params", "GCM-Z9"], "unknown parameter set 'GCM-Z9'"),
    "cube-steps-zero": (["cube", "--steps", "0"], "--steps must be > 0, got 0"),
    "cube-rate-negative": (["cube", "--rate=-1e-8"], "--rate must be > 0"),
    "cube-out-file": (["cube", "--n-side", "3", "--out", "{f:a-file}"], "a-file: exists and is not a directory"),
    "cube-out-proc": (["cube", "--n-side", "3", "--out", "/proc/cube"], "--out /proc/cube: cannot write in /proc"),
    # stability
    "stability-case-unknown": (["stability", "--cases", "moduli,bogus"], "--cases: unknown case(s) bogus"),
    "stability-cases-comma": (["stability", "--cases", ","], "--cases: unknown case(s) (none named)"),
    "stability-size": (["stability", "--size", "huge"], "argument --size: invalid choice: 'huge'"),
    "stability-out-file": (["stability", "--cases", "moduli", "--out", "{f:a-file}"], "exists and is not a directory"),
    "stability-out-below-file": (["stability", "--cases", "moduli", "--out", "{f:a-file}/s"], "is a file, not a"),
    # genesis
    "genesis-unknown": (["genesis", "no-such"], "unknown specimen 'no-such'"),
    "genesis-out-directory": (["genesis", "tiny", "--out", "{ws}"], "is an existing directory; give a file name"),
    "genesis-out-below-file": (["genesis", "tiny", "--out", "{f:a-file}/a.npz"], "a-file is a file, not a directory"),
    "genesis-out-suffix": (["genesis", "tiny", "--out", "{ws}/assembly.dat"], "must name a .npz file"),
    "genesis-out-too-long": (["genesis", "tiny", "--out", "{ws}/" + LONG + ".npz"], "longer than the file system"),
    "genesis-out-proc": (["genesis", "tiny", "--out", "/proc/tiny.npz"], "--out /proc/tiny.npz: cannot write in /proc"),
    "genesis-seed-negative": (["genesis", "tiny", "--seed=-1"], "--seed must be an integer in [0, 2^32), got -1"),
    "genesis-seed-word": (["genesis", "tiny", "--seed", "one"], "argument --seed: invalid int value: 'one'"),
    "genesis-seed-on-file": (["genesis", "{f:cyl.npz}", "--seed", "3"], "--seed does not apply to an existing"),
    "genesis-bad-file": (["genesis", "{f:edges-duplicate.npz}"], "edges-duplicate.npz: assembly: duplicate edges"),
    "genesis-zero-height": (["genesis", "{f:zero-height.npz}"], "zero-height.npz: geometry height"),
    "genesis-one-particle": (["genesis", "{f:one-particle.npz}"], "one-particle.npz: assembly: 1 particle"),
    "genesis-bad-specimen": (["genesis", "{f:porosity-percent.toml}"], "porosity-percent.toml: [specimen] porosity"),
}

CRACK_ROW = "12,3,tension,200,0.001,0.002,0.01,1,0,0,0.0005\n"
# render: id -> (argv after "render", files to change in the run copy {name: bytes or None}, fragment)
RENDER_CASES = {
    "views-unknown": (["{run}", "--views", "front,back"], {}, "--views: unknown view(s) back"),
    "views-comma": (["{run}", "--views", ","], {}, "--views: unknown view(s) (none)"),
    "views-empty": (["{run}", "--views", ""], {}, "--views: unknown view(s) (none)"),
    "size-word": (["{run}", "--size", "big"], {}, "--size must look like 1200x900, got 'big'"),
    "size-one-side": (["{run}", "--size", "1200x"], {}, "--size must look like 1200x900"),
    "size-negative": (["{run}", "--size=-5x10"], {}, "--size must look like 1200x900"),
    "size-zero": (["{run}", "--size", "0x0"], {}, "--size 0x0: width and height must be in [16, 8192] px"),
    "size-tiny": (["{run}", "--size", "12x900"], {}, "--size 12x900: width and height must be in"),
    "size-huge": (["{run}", "--size", "100000x100"], {}, "--size 100000x100: width and height must be in"),
    "until-word": (["{run}", "--until", "later"], {}, "--until must be 'peak' or a step number >= 0, got 'later'"),
    "until-negative": (["{run}", "--until=-3"], {}, "--until must be 'peak' or a step number >= 0, got '-3'"),
    "until-fraction": (["{run}", "--until", "1.5"], {}, "--until must be 'peak' or a step number"),
    "frames-zero": (["{run}", "--animate", "--frames", "0"], {}, "--frames must be in [2, 1000], got 0"),
    "frames-one": (["{run}", "--animate", "--frames", "1"], {}, "--frames must be in [2, 1000], got 1"),
    "frames-huge": (["{run}", "--animate", "--frames", "5000"], {}, "--frames must be in [2, 1000], got 5000"),
    "frames-word": (["{run}", "--frames", "many"], {}, "argument --frames: invalid int value: 'many'"),
    "option-unknown": (["{run}", "--colour", "red"], {}, "unrecognized arguments: --colour red"),
    "no-run-dir": ([], {}, "the following arguments are required: RUN_DIR"),
    "run-dir-missing": (["{ws}/nowhere"], {}, "run directory not found: {ws}/nowhere"),
    "run-dir-is-file": (["{f:a-file}"], {}, "run directory not found: {ws}/a-file"),
    "history-missing": (["{run}", "--plots"], {"history.csv": None}, "history.csv: missing"),
    "history-empty": (["{run}", "--plots"], {"history.csv": b""}, "history.csv: the file is empty"),
    "history-header-only": (["{run}", "--plots"], {"history.csv": "head:1"}, "history.csv: no data rows"),
    "history-cut-mid-row": (["{run}", "--plots"], {"history.csv": "cut:-7"}, "history.csv: the last line"),
    "history-cut-in-a-number": (["{run}", "--plots"], {"history.csv": "cut:-3"}, "cut mid-row"),
    "history-missing-column": (["{run}", "--plots"], {"history.csv": b"step,axial_strain\n1,0.1\n"},
                               "history.csv: header lacks column(s) lateral_strain"),
    "history-nan": (["{run}", "--plots"], {"history.csv": "nan:2"}, "history.csv: column axial_stress_MPa has NaN"),
    "history-not-utf8": (["{run}", "--plots"], {"history.csv": b"\xff\xfe\x00step\n"}, "history.csv: not a text CSV"),
    "history-word": (["{run}", "--plots"], {"history.csv": "word:2"}, "history.csv: unreadable row"),
    "history-for-peak": (["{run}", "--views", "front", "--until", "peak"], {"history.csv": b""},
                         "history.csv: the file is empty"),
    "history-for-animation": (["{run}", "--animate"], {"history.csv": "head:1"}, "history.csv: no data rows"),
    "cracks-missing": (["{run}", "--views", "front"], {"cracks.csv": None}, "cracks.csv: missing"),
    "cracks-empty": (["{run}", "--views", "front"], {"cracks.csv": b""}, "cracks.csv: the file is empty"),
    "cracks-cut-mid-row": (["{run}", "--views", "front"], {"cracks.csv": "crack-cut"}, "cracks.csv: the last line"),
    "cracks-bad-mode": (["{run}", "--views", "front"], {"cracks.csv": "crack:tension=melted"},
                        "cracks.csv: mode must be tension or shear, got 'melted'"),
    "cracks-zero-normal": (["{run}", "--views", "front"], {"cracks.csv": "crack:1,0,0=0,0,0"},
                           "cracks.csv: a crack has a zero normal (row 2)"),
    "cracks-zero-radius": (["{run}", "--views", "front"], {"cracks.csv": "crack:0.0005\n=0\n"},
                           "cracks.csv: bond radius rb must be positive"),
    "cracks-for-animation": (["{run}", "--animate"], {"cracks.csv": b""}, "cracks.csv: the file is empty"),
    "result-missing": (["{run}", "--plots"], {"result.json": None}, "result.json: missing"),
    "result-empty": (["{run}", "--plots"], {"result.json": b""}, "result.json: not valid JSON"),
    "result-cut": (["{run}", "--plots"], {"result.json": "cut:-40"}, "result.json: not valid JSON"),
    "result-list": (["{run}", "--plots"], {"result.json": b"[1, 2]"}, "result.json: expected a JSON object, got list"),
    "result-test": (["{run}", "--plots"], {"result.json": "json:test=shear"}, "result.json: 'test' must be uniaxial"),
    "result-no-geometry": (["{run}", "--plots"], {"result.json": "json:geometry=None"},
                           "result.json: missing 'geometry' object"),
    "result-nan-height": (["{run}", "--views", "front"], {"result.json": "json:height=nan"},
                          "result.json: geometry 'height' must be a positive number [m], got nan"),
    "particles-missing": (["{run}", "--vtk"], {"particles.npz": None}, "particles.npz: missing"),
    "particles-empty": (["{run}", "--vtk"], {"particles.npz": b""}, "particles.npz: not a readable .npz archive"),
    "particles-cut": (["{run}", "--vtk"], {"particles.npz": "cut:-100"}, "particles.npz: not a readable .npz"),
    "particles-no-bonds": (["{run}", "--vtk"], {"particles.npz": "npz:bonds=None"},
                           "particles.npz: missing array(s) bonds"),
    "particles-short-x": (["{run}", "--vtk"], {"particles.npz": "npz:x=short"},
                          "particles.npz: 'r' has shape (246,), expected (245,)"),
    "snapshot-bad": (["{run}", "--vtk"], {"snapshots/step_00000100.npz": b"PK\x03\x04broken"},
                     "step_00000100.npz: not a readable .npz archive"),
    "out-is-file": (["{run}", "--plots", "--out", "{f:a-file}"], {}, "--out {ws}/a-file: exists and is not a directory"),
    "out-below-file": (["{run}", "--plots", "--out", "{f:a-file}/pics"], {}, "a-file is a file, not a directory"),
    "out-too-long": (["{run}", "--plots", "--out", "{ws}/" + LONG], {}, "longer than the file system allows"),
    "out-proc": (["{run}", "--plots", "--out", "/proc/pics"], {}, "--out /proc/pics: cannot write in /proc"),
    "out-empty": (["{run}", "--plots", "--out", ""], {}, "--out '': is empty"),
}


def resume_files(edit):
    """A checkpoint edit: a function (meta, arrays) -> None applied to both checkpoints."""
    return edit


def drop(*path):
    def edit(meta, arrays):
        target = meta
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]
    return edit


def drop_array(name):
    return lambda meta, arrays: arrays.pop(name)


def set_meta(value, *path):
    def edit(meta, arrays):
        target = meta
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return edit


def first_state(meta, arrays):
    arrays.pop(next(k for k in arrays if k.startswith("state/")))


def short_history_row(meta, arrays):
    meta["history"][0] = meta["history"][0][:3]


def coincident_assembly(meta, arrays):
    x = arrays["assembly/x"].copy()
    x[1] = x[0]
    arrays["assembly/x"] = x


def other_digest(meta, arrays):
    meta["model_digest"]["bond_const"] = "0" * 64


# resume: id -> (checkpoint edit or a special setup, extra argv, fragment)
RESUME_CASES = {
    "missing-directory": ("no-dir", [], "no such run directory"),
    "directory-is-file": ("file", [], "no such run directory"),
    "finished": ("finished", [], "the run has finished (result.json exists)"),
    "no-checkpoints": ("no-ckpt", [], "no checkpoints in"),
    "foreign-checkpoint": ("foreign", [], "not a taichi-gcm checkpoint"),
    "truncated-checkpoints": ("truncated", [], "truncated checkpoint"),
    "threads-10000": (None, ["--threads", "10000"], f"--threads must be in [1, {CORES_LIMIT}]"),
    "no-driver": (drop("driver"), [], "incomplete checkpoint: meta lacks 'driver'"),
    "no-recipe": (drop("recipe"), [], "incomplete checkpoint: meta lacks 'recipe'"),
    "no-history": (drop("history"), [], "incomplete checkpoint: meta lacks 'history'"),
    "no-material": (drop("recipe", "material"), [], "recipe 'material' missing or not a dict"),
    "no-state-layout": (drop("solver", "state_layout"), [], "solver 'state_layout' missing or empty"),
    "no-driver-scalar": (drop("driver", "peak"), [], "driver lacks 'peak'"),
    "no-state-array": (first_state, [], "incomplete checkpoint: array 'state/"),
    "no-assembly-x": (drop_array("assembly/x"), [], "array(s) assembly/x missing"),
    "no-reconstructed": (drop_array("solver/reconstructed"), [], "array 'solver/reconstructed' missing"),
    "step-word": (set_meta("300", "step"), [], "meta 'step' must be of type int, got str"),
    "solver-step-differs": (set_meta(999, "solver", "step"), [], "solver step 999 differs"),
    "history-row-short": (short_history_row, [], f"history row 0 is not {len(HISTORY_COLUMNS)} numbers"),
    "assembly-coincident": (coincident_assembly, [], "stored assembly: coincident particles: 0 and 1"),
    "material-unknown-key": (set_meta({"E": 1}, "recipe", "material"), [], "incomplete checkpoint (TypeError"),
    "sync-every-differs": (set_meta(50, "solver", "sync_every"), [], "written with sync_every 50"),
    "model-differs": (other_digest, [], "the Model rebuilt from the checkpoint differs"),
}


# ------------------------------------------------------------------ the workspace
def snapshot(root: Path) -> dict:
    """Every file and directory under ``root``: (size, mtime_ns) of files, None for directories."""
    out = {}
    for p in sorted(root.rglob("*")):
        st = p.lstat()
        out[str(p.relative_to(root))] = None if p.is_dir() else (st.st_size, st.st_mtime_ns)
    return out


def prepare(argv, ws: Path, base) -> list[str]:
    """``argv`` with placeholders filled, files written into ``ws``."""
    out = []
    for arg in argv:
        while "{f:" in arg:
            start = arg.index("{f:")
            name = arg[start + 3:arg.index("}", start)]
            content = FILES[name]
            (ws / name).write_bytes(content(base) if callable(content) else content)
            arg = arg[:start] + str(ws / name) + arg[arg.index("}", start) + 1:]
        out.append(arg.replace("{ws}", str(ws)).replace("{run}", str(ws / "run")))
    return out


def refused(argv, capsys, ws: Path, fragment: str, prefix="taichi-gcm: error: ") -> str:
    before = snapshot(ws)
    rc = main(argv)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].strip(), f"expected one line on stderr, got {err!r}"
    assert "Traceback" not in err
    assert lines[0].startswith(prefix), lines[0]
    assert fragment.replace("{ws}", str(ws)) in lines[0], lines[0]
    assert snapshot(ws) == before, "the refused invocation changed the workspace"
    return lines[0]


@pytest.fixture
def ws(tmp_path, monkeypatch, assembly_cache):
    """An empty workspace, the working directory (relative names and the default runs/ land here)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


# ------------------------------------------------------------------ the cases
@pytest.mark.parametrize("case", list(ALL_RUN))
def test_run_refuses_malformed_input(case, ws, base, capsys):
    argv, fragment = ALL_RUN[case]
    argv = prepare(argv, ws, base)
    if argv and argv[0] == "run" and "--out" not in argv:
        argv += ["--out", str(ws / "out")]
    line = refused(argv, capsys, ws, fragment)
    if case.startswith(("specimen-file-", "params-file-", "assembly-file-")):     # the error names the file
        name = next(a.split("{f:")[1].split("}")[0] for a in ALL_RUN[case][0] if "{f:" in a)
        assert str(ws / name) in line, line


@pytest.mark.parametrize("case", list(OTHER_CASES))
def test_other_commands_refuse_malformed_input(case, ws, base, capsys):
    argv, fragment = OTHER_CASES[case]
    argv = prepare(argv, ws, base)
    if argv[0] in ("table2", "study", "stability") and "--out" not in argv:
        argv += ["--out", str(ws / "out")]
    refused(argv, capsys, ws, fragment)


def _render_run(base, ws: Path, changes: dict) -> None:
    run = ws / "run"
    shutil.copytree(base["run"], run, ignore=shutil.ignore_patterns("checkpoints"))
    for name, how in changes.items():
        path = run / name
        text = path.read_bytes() if path.exists() else b""
        if how is None:
            path.unlink()
            continue
        if isinstance(how, bytes):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(how)
            continue
        kind, _, arg = how.partition(":")
        if kind == "cut":
            path.write_bytes(text[:int(arg)])
        elif kind == "head":
            path.write_bytes(b"".join(text.splitlines(keepends=True)[:int(arg)]))
        elif kind in ("nan", "word"):
            lines = text.decode().splitlines(keepends=True)
            cells = lines[int(arg)].split(",")
            cells[4] = "nan" if kind == "nan" else "abc"
            lines[int(arg)] = ",".join(cells)
            path.write_text("".join(lines))
        elif kind == "crack-cut":
            path.write_bytes(text + (CRACK_ROW * 2).encode()[:-8])
        elif kind == "crack":
            old, new = arg.split("=")
            path.write_bytes(text + CRACK_ROW.replace(old, new).encode())
        elif kind == "json":
            res = json.loads(text)
            key, value = arg.split("=")
            value = {"None": None, "nan": float("nan")}.get(value, value)
            (res["geometry"] if key == "height" else res)[key] = value
            if value is None:
                res.pop(key)
            path.write_text(json.dumps(res))
        elif kind == "npz":
            with np.load(path) as z:
                arrays = {k: z[k] for k in z.files}
            key, value = arg.split("=")
            if value == "None":
                arrays.pop(key)
            else:
                arrays[key] = arrays[key][:-1]
            path.write_bytes(npz(**arrays))


@pytest.mark.parametrize("case", list(RENDER_CASES))
def test_render_refuses_malformed_input(case, ws, base, capsys):
    argv, changes, fragment = RENDER_CASES[case]
    if any("{run}" in a for a in argv):
        _render_run(base, ws, changes)
    argv = prepare(["render", *argv], ws, base)
    refused(argv, capsys, ws, fragment, prefix="taichi-gcm render: error: ")


def _resume_dir(base, ws: Path, setup) -> Path:
    run = ws / "run"
    if setup == "no-dir":
        return run
    if setup == "file":
        run.write_text("x")
        return run
    shutil.copytree(base["run"], run)
    ckpts = sorted((run / "checkpoints").glob("ckpt-*.ckpt"))
    assert len(ckpts) == 2
    (run / "INTERRUPTED.txt").write_text("run interrupted at step 200\n")
    if setup != "finished":
        (run / "result.json").unlink()
    if setup == "no-ckpt":
        shutil.rmtree(run / "checkpoints")
    for path in ckpts:
        if setup == "foreign":
            path.write_bytes(b"PK\x03\x04" + bytes(100))
        elif setup == "truncated":
            path.write_bytes(path.read_bytes()[:-1000])
        elif callable(setup):
            ckpt = decode(path.read_bytes(), path)
            meta = {k: v for k, v in ckpt.meta.items() if k not in ("kind", "format_version")}
            setup(meta, ckpt.arrays)
            path.write_bytes(encode(meta, ckpt.arrays))      # a valid checksum over the damaged content
    return run


@pytest.mark.parametrize("case", list(RESUME_CASES))
def test_resume_refuses_before_touching_the_run(case, ws, base, capsys):
    setup, extra, fragment = RESUME_CASES[case]
    run = _resume_dir(base, ws, setup)
    history = (run / "history.csv").read_bytes() if (run / "history.csv").is_file() else None
    line = refused(["resume", str(run), "--no-render", "--no-progress", *extra], capsys, ws, fragment)
    assert "resuming from" not in line
    if history is not None:                                   # spelled out: the damage the issue saw
        assert (run / "history.csv").read_bytes() == history
        assert (run / "INTERRUPTED.txt").is_file()
    if callable(setup):
        assert "ckpt-" in line                                # names the checkpoint file


def test_scene_too_large_for_the_memory_left_is_refused_with_both_numbers(ws, base, capsys, monkeypatch):
    """The estimate against what is available: a tiny run on a machine with 1 MiB free."""
    from taichi_gcm.engine import memory
    monkeypatch.setattr(memory, "available_bytes", lambda: 2**20)
    line = refused(RUN + ["--out", str(ws / "out")], capsys, ws, "needs about")
    assert "tiny: a scene of" in line and "more than the 0.000977 GiB of memory available" in line


def test_memory_constants_are_not_below_the_measurement():
    """The estimate's bytes per particle, bond and bond point are at least what the
    engine allocates (memory_layout measures it), and not stale by more than 2x."""
    from taichi_gcm.engine import memory
    from taichi_gcm.verification.memory import memory_layout
    measured = memory_layout()
    for key, declared in (("per_particle", memory.BYTES_PER_PARTICLE), ("per_bond", memory.BYTES_PER_BOND),
                          ("per_bond_point", memory.BYTES_PER_BOND_POINT)):
        assert measured[key] <= declared + 1e-6 <= 2 * measured[key] + 1e-6, (key, measured[key], declared)


def test_enough_malformed_invocations():
    total = len(ALL_RUN) + len(OTHER_CASES) + len(RENDER_CASES) + len(RESUME_CASES) + 1
    assert total >= 200, total
