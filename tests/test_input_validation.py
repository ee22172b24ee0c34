"""Malformed inputs: every bad specimen file, parameter file, assembly file, resume
directory or CLI argument is refused before any work with one clear line on stderr and
exit code 2, and never leaves a run directory that looks finished (in-process CLI)."""
import json
import struct
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.genesis.assembly import FORMAT
from taichi_gcm.rundir.checkpoint import FORMAT_VERSION, HEADER, MAGIC
from taichi_gcm.cli import main
from taichi_gcm.errors import InputError

from input_texts import A1, SPEC, toml  # noqa: E402  (tests/input_texts.py)


def spec_file(**edits):
    return ("spec.toml", toml("specimen", SPEC, **edits))


def param_file(**edits):
    return ("sets.toml", toml("MY-SET", A1, **edits))


def npz_bytes(**arrays):
    import io
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


RUN = ["run", "uniaxial"]
TINY = ["run", "uniaxial", "--assembly", "tiny"]
TRI = ["run", "triaxial", "--assembly", "tiny"]

# id: (argv with {file} for the written file, file (name, content) or None, expected text)
CASES = {
    # --- CLI arguments
    "unknown-parameter-set": (RUN + ["--params", "GCM-Z9"], None, "unknown parameter set 'GCM-Z9'"),
    "negative-confinement": (TRI + ["--confinement", "-5"], None, "--confinement must be >= 0, got -5"),
    "nan-confinement": (TRI + ["--confinement", "nan"], None, "--confinement must be a finite number, got nan"),
    "confinement-in-uniaxial": (TINY + ["--confinement", "5"], None, "only applied in the triaxial test"),
    "confinement-given-in-Pa": (TRI + ["--confinement", "5e6"], None, "implausible: give it in MPa"),
    "confinement-above-strength": (TRI + ["--confinement", "800"], None, "far above the strength scale of GCM-A1"),
    "rate-not-a-number": (TINY + ["--rate", "abc"], None, "--rate must be a number, got 'abc'"),
    "rate-negative": (TINY + ["--rate=-1e-8"], None, "--rate must be > 0, got -1e-8"),
    "rate-infinite": (TINY + ["--rate", "inf"], None, "--rate must be a finite number, got inf"),
    "rate-crushes-specimen": (TINY + ["--rate", "1.0"], None, "would crush the 20 mm specimen in a single step"),
    "unknown-test": (["run", "shear"], None, "invalid choice: 'shear'"),
    "missing-test": (["run"], None, "the following arguments are required: test"),
    "unknown-option": (TINY + ["--confinment", "5"], None, "unrecognized arguments: --confinment"),
    "unknown-layout": (TINY + ["--layout", "gcm7"], None, "unknown local-point layout 'gcm7'"),
    "layout-without-rings": (TINY + ["--layout", "rings(0,4)"], None, "need n_rings >= 1"),
    "layout-too-many-points": (TINY + ["--layout", "rings(20,20)"], None, "400 points per bond"),
    "unknown-specimen-name": (RUN + ["--assembly", "no-such-specimen"], None, "unknown specimen 'no-such-specimen'"),
    "missing-assembly-file": (RUN + ["--assembly", "nowhere.npz"], None, "assembly file nowhere.npz does not exist"),
    "zero-max-steps": (TINY + ["--max-steps", "0"], None, "--max-steps must be a whole number >= 1, got 0"),
    "fractional-max-steps": (TINY + ["--max-steps", "1.5"], None, "--max-steps must be a whole number, got '1.5'"),
    "zero-record-every": (TINY + ["--record-every", "0"], None, "--record-every must be a whole number in [1, 1000000], got 0"),
    "brazilian-on-a-cylinder": (["run", "brazilian", "--assembly", "tiny"], None, "needs a disc specimen; tiny is a cylinder"),
    "alpha-above-one": (TINY + ["--alpha", "1.5"], None, "--alpha must be < 1, got 1.5"),
    "alpha-nan": (TINY + ["--alpha", "nan"], None, "--alpha must be a finite number, got nan"),
    "stop-fraction-in-percent": (TINY + ["--stop-fraction", "70"], None, "--stop-fraction must be < 1, got 70"),
    "max-strain-in-percent": (TINY + ["--max-strain", "2"], None, "--max-strain must be <= 0.5, got 2"),
    "checkpoint-off-sync": (TINY + ["--checkpoint-every", "150"], None, "must be a multiple of --record-every 100"),
    "checkpoint-negative": (TINY + ["--checkpoint-every", "-1"], None, "--checkpoint-every must be a whole number >= 1, got -1"),
    "zero-threads": (TINY + ["--threads", "0"], None, "--threads must be a whole number >= 1, got 0"),
    "assembly-and-specimen": (TINY + ["--specimen", "{file}"], spec_file(), "give either --assembly or --specimen"),
    "out-is-a-file": (TINY + ["--out", "{file}"], ("a-file", "x"), "exists and is not a directory"),
    "campaign-bad-layout": (["table2", "--sets", "GCM-A1", "--assembly", "tiny", "--disc", "tiny-disc",
                             "--layout", "pcm5"], None, "unknown local-point layout 'pcm5'"),
    "campaign-disc-as-cylinder": (["table2", "--sets", "GCM-A1", "--assembly", "tiny-disc", "--disc", "tiny-disc"],
                                  None, "the uniaxial test needs a cylinder specimen; tiny-disc is a disc"),
    # --- specimen files
    "empty-specimen-file": (RUN + ["--specimen", "{file}"], ("spec.toml", ""), "the file is empty"),
    "binary-specimen-file": (RUN + ["--specimen", "{file}"], ("spec.toml", bytes(range(256)) * 4),
                             "binary file, expected TOML text"),
    "not-utf8-specimen-file": (RUN + ["--specimen", "{file}"], ("spec.toml", b"\xff\xfe[specimen]"), "not UTF-8 text"),
    "invalid-toml": (RUN + ["--specimen", "{file}"], ("spec.toml", "[specimen\nname ="), "invalid TOML"),
    "missing-specimen-table": (RUN + ["--specimen", "{file}"], ("spec.toml", 'name = "x"\n'),
                               "[top level] unknown key 'name'"),
    "missing-porosity": (RUN + ["--specimen", "{file}"], spec_file(porosity=None), "missing key 'porosity'"),
    "misspelt-key": (RUN + ["--specimen", "{file}"], spec_file(diamter_mm="10.0"), "did you mean 'diameter_mm'?"),
    "size-as-string": (RUN + ["--specimen", "{file}"], spec_file(diameter_mm='"10"'),
                       "diameter_mm must be a number, got str '10'"),
    "size-in-metres": (RUN + ["--specimen", "{file}"], spec_file(diameter_mm="0.01"), "it looks like metres"),
    "negative-height": (RUN + ["--specimen", "{file}"], spec_file(height_mm="-20.0"), "height_mm must be > 0, got -20"),
    "zero-particle-size": (RUN + ["--specimen", "{file}"], spec_file(d_min_mm="0"), "d_min_mm must be > 0, got 0"),
    "nan-porosity": (RUN + ["--specimen", "{file}"], spec_file(porosity="nan"), "porosity must be finite, got nan"),
    "porosity-in-percent": (RUN + ["--specimen", "{file}"], spec_file(porosity="35"), "outside the packable range"),
    "d-min-above-d-max": (RUN + ["--specimen", "{file}"], spec_file(d_min_mm="3.0"), "is larger than d_max_mm"),
    "unknown-shape": (RUN + ["--specimen", "{file}"], spec_file(shape='"cube"'), "must be 'cylinder' or 'disc'"),
    "stress-in-Pa": (RUN + ["--specimen", "{file}"], spec_file(isotropic_stress_MPa="100000"), "it looks like Pa"),
    "float-seed": (RUN + ["--specimen", "{file}"], spec_file(seed="1.5"), "seed must be an integer"),
    "particles-too-big": (RUN + ["--specimen", "{file}"], spec_file(d_max_mm="6.0"), "too large for the specimen"),
    "disc-for-a-uniaxial-test": (RUN + ["--specimen", "{file}"],
                                 spec_file(shape='"disc"', height_mm=None, thickness_mm="5.0"),
                                 "needs a cylinder specimen"),
    # --- parameter-set files
    "strength-in-Pa": (TINY + ["--params", "{file}:MY-SET"], param_file(sigma_t_MPa="33.5e6"),
                       "sigma_t_MPa = 3.35e+07 is outside the plausible range"),
    "negative-friction": (TINY + ["--params", "{file}:MY-SET"], param_file(mu="-0.1"), "mu must be >= 0"),
    "missing-shear-strength": (TINY + ["--params", "{file}:MY-SET"], param_file(tau_MPa=None), "missing key 'tau_MPa'"),
    "modulus-as-word": (TINY + ["--params", "{file}:MY-SET"], param_file(E_tension_GPa='"fifty"'),
                        "E_tension_GPa must be a number, got str"),
    "unknown-set-in-file": (TINY + ["--params", "{file}:NOPE"], param_file(), "no parameter set 'NOPE'; it has MY-SET"),
    "missing-parameter-file": (TINY + ["--params", "nowhere.toml:X"], None, "nowhere.toml: file not found"),
    # --- assembly files
    "garbage-assembly": (RUN + ["--assembly", "{file}"], ("a.npz", b"\x00garbage" * 50), "not an .npz assembly file (no zip signature)"),
    "foreign-npz": (RUN + ["--assembly", "{file}"], ("a.npz", npz_bytes(a=np.arange(3))),
                    "not a taichi-gcm assembly (no 'format' key)"),
    "corrupt-npz": (RUN + ["--assembly", "{file}"], ("a.npz", npz_bytes(a=np.arange(3))[:60]),
                    "not a readable .npz assembly file"),
    "nan-positions": (RUN + ["--assembly", "{file}"],
                      ("a.npz", npz_bytes(format=np.array(FORMAT), x=np.full((4, 3), np.nan), r=np.ones(4),
                                          edges=np.zeros((0, 2), int),
                                          geometry=np.array(json.dumps({"kind": "cylinder", "diameter": 0.01,
                                                                        "height": 0.02})),
                                          meta=np.array("{}"))),
                      "positions and radii must be finite"),
}

RESUME_CASES = {
    "resume-missing-directory": (None, "no such run directory"),
    "resume-without-checkpoints": ({}, "no checkpoints in"),
    "resume-foreign-checkpoint": ({"ckpt-0000000100.ckpt": b"PK\x03\x04" + bytes(100)}, "not a taichi-gcm checkpoint"),
    "resume-old-checkpoint": ({"ckpt-0000000100.ckpt": HEADER.pack(MAGIC, 0, 4, bytes(32)) + b"abcd"},
                              "checkpoint format version 0; this taichi-gcm reads version "
                              f"{FORMAT_VERSION} only"),
    "resume-truncated-only-checkpoint": ({"ckpt-0000000100.ckpt": HEADER.pack(MAGIC, FORMAT_VERSION, 99, bytes(32))},
                                         "truncated checkpoint (0 of 99 payload bytes)"),
    "resume-finished-run": ({"result.json": b"{}"}, "the run has finished"),
}

MESSAGES = {}


def listing(path: Path):
    return sorted(str(p.relative_to(path)) for p in path.rglob("*")) if path.exists() else None


def check_refused(argv, capsys, case):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("taichi-gcm: error: ") and "Traceback" not in err, err
    MESSAGES[case] = lines[0]
    return lines[0]


@pytest.mark.parametrize("case", list(CASES))
def test_malformed_input_is_refused_before_any_work(case, tmp_path, capsys, assembly_cache, monkeypatch):
    argv, file, needle = CASES[case]
    monkeypatch.chdir(tmp_path)                      # relative names (nowhere.npz) resolve here
    path = None
    if file is not None:
        path = tmp_path / file[0]
        path.write_bytes(file[1] if isinstance(file[1], bytes) else file[1].encode())
    argv = [a.replace("{file}", str(path)) for a in argv]
    out = tmp_path / "run"
    if "--out" not in argv:
        argv = argv + ["--out", str(out)]
    message = check_refused(argv + ["--no-render", "--no-progress"] if argv[1:] and argv[1] in
                            ("uniaxial", "triaxial", "brazilian") else argv, capsys, case)
    assert needle in message
    if path is not None and case not in ("assembly-and-specimen", "out-is-a-file"):
        assert path.name in message                  # the error names the file
    assert not out.exists()                          # nothing written, not even an empty directory


@pytest.mark.parametrize("case", list(RESUME_CASES))
def test_unusable_resume_directory_is_refused(case, tmp_path, capsys):
    files, needle = RESUME_CASES[case]
    run_dir = tmp_path / "run"
    if files is not None:
        run_dir.mkdir()
        for name, data in files.items():
            target = run_dir / name if name == "result.json" else run_dir / "checkpoints" / name
            target.parent.mkdir(exist_ok=True)
            target.write_bytes(data)
    before = listing(run_dir)
    message = check_refused(["resume", str(run_dir), "--no-render", "--no-progress"], capsys, case)
    assert needle in message
    assert listing(run_dir) == before                # untouched
    assert files is not None and "result.json" in files or not (run_dir / "result.json").exists()


def test_each_malformed_input_has_its_own_message():
    cases = list(CASES) + list(RESUME_CASES)
    if set(MESSAGES) != set(cases):
        pytest.skip("runs with the whole malformed-input set only")
    assert len(cases) >= 30
    by_message = {}
    for case, message in MESSAGES.items():
        by_message.setdefault(message, []).append(case)
    assert [c for c in by_message.values() if len(c) > 1] == []


def test_membrane_with_more_panels_than_the_specimen_can_fill_is_refused(tiny):
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.runner.scene import MIN_PANEL_PARTICLES, SceneSettings, build_scene
    args = ("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, parameter_set("GCM-A1"))
    with pytest.raises(InputError, match=r"32 x 16 panels on 246 particles.*use fewer panels"):
        build_scene(*args, SceneSettings(membrane_sectors=32, membrane_levels=16))
    cover = build_scene(*args).info["membrane_particles_per_panel"]      # the default 16 x 8
    assert cover["median"] >= MIN_PANEL_PARTICLES and cover["max"] >= cover["median"] >= cover["min"] >= 0
    assert cover["outer_particles"] < len(tiny.r)
