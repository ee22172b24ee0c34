"""Same bits across the engine redesign of issue 14 (laws, schema, Features, State/Model).

The reference digests below were computed on commit 015581c (the tree of issue 14's
evidence, 942101f, plus packaging only), BEFORE the redesign, by running this module
against a worktree of that commit (``PYTHONPATH=<worktree> python -m pytest
tests/test_same_bits.py -s`` with the ``digests`` fixture printing its dict); they are
stored, not recomputed. A
refactoring of the engine must leave every one of them unchanged: the SHA-256 of the
assembly genesis makes, of history.csv and cracks.csv, the key result numbers at full
``repr`` and the state arrays of a checkpoint. Runs: a cracking uniaxial test (gcm5),
the same with the one-point layout, a cracking Brazilian test, a triaxial test with the
servo-driven membrane (10 MPa, ``--membrane fixed --iso-settle inf``: the membrane and the
isotropic stage of those runs, and the panels' hard edges: ``EDGE_BANDS`` holds the same
run with the edge bands of issue 16), and a
checkpoint/resume round trip (which must give the uniaxial run's digest). history.csv is
digested over its first ten columns (``runformat.HISTORY_BASE_COLUMNS``, those it had then):
later columns are appended to every row and leave those bytes as they were.
"""
import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.rundir import checkpoint as C
from taichi_gcm.runner import scene
from taichi_gcm.cli import main

# the runs of before: the paper's literal cracked contact (issue 16 made "surface" the default)
FAST = ["--allow-fast-rate", "--no-render", "--no-progress", "--record-every", "100", "--cracked-contact", "bond",
        "--contact-order", "grid"]
RUNS = {
    "uniaxial": ["uniaxial", "--assembly", "tiny", "--rate", "2e-8", "--max-steps", "3000"],
    "pcm": ["uniaxial", "--assembly", "tiny", "--layout", "pcm", "--rate", "2e-8", "--max-steps", "3000"],
    "brazilian": ["brazilian", "--assembly", "tiny-disc", "--rate", "5e-8", "--max-steps", "2500"],
    "triaxial": ["triaxial", "--assembly", "tiny", "--confinement", "10", "--rate", "4e-8", "--max-steps", "1200",
                 "--membrane", "fixed", "--iso-settle", "inf"],
}
RESULT_KEYS = ("steps", "peak_MPa", "strain_at_peak", "E_GPa", "nu", "E_secant_GPa", "deviator_peak_MPa",
               "sigma_t_MPa", "peak_load_N", "cracks_tension", "cracks_shear", "neighbour_rebuilds",
               "n_particles", "n_bonds")

# stored on commit 015581c, before the redesign (see the module docstring)
REFERENCE = {
    'assembly.tiny': '5dde91e73698360f4d28d13053aa8fa5423c452d3c69acf7994237e00832ffab',
    'assembly.tiny-disc': '11551c3146934338a6cc65ca130262b7caaf09a9abdda724f798c282d1238382',
    'checkpoint.state': '2151af8618515f7a4f01259877d8eb0640839814907f568531fb1cce4ac67671',
    'uniaxial': {
        'history.csv': 'fb7cb538db1083ddc06059e85fff1f377f0f84165ecdcfc7142e9bc8ea411d76',
        'cracks.csv': '6df0283799c29c9b82129cc0ad1f163696dca673763c2d27700277cbd154787b',
        'result': {
            'steps': '3000', 'peak_MPa': '161.41799244533857', 'strain_at_peak': '0.002999996827327075',
            'E_GPa': '55.72125465652271', 'nu': '0.15064528038838318', 'E_secant_GPa': '55.112617176564996',
            'deviator_peak_MPa': '161.41799244533857', 'cracks_tension': '486', 'cracks_shear': '13',
            'neighbour_rebuilds': '1', 'n_particles': '246', 'n_bonds': '1392',
        },
    },
    'pcm': {
        'history.csv': 'ecaa4f3b2deb1878734dfa8d19ad57092f04fe7ae28d4963364fb96098d4b987',
        'cracks.csv': '82482b1c688c47362c132fed27d16e71d8fef26644fa1fb09dfddddffc09e994',
        'result': {
            'steps': '3000', 'peak_MPa': '156.7881255565339', 'strain_at_peak': '0.002999996827327075',
            'E_GPa': '55.09573883804263', 'nu': '0.15252479314218134', 'E_secant_GPa': '54.4921060803768',
            'deviator_peak_MPa': '156.7881255565339', 'cracks_tension': '56', 'cracks_shear': '1',
            'neighbour_rebuilds': '2', 'n_particles': '246', 'n_bonds': '1392',
        },
    },
    'brazilian': {
        'history.csv': 'e16d40f6fc5e6bc7aa333923f50010431287518154cc2433cf803264f02c89bc',
        'cracks.csv': 'bd3679cc00d81c5fa52e2d4105a9a03b7046eb0e257594839684110473e9d176',
        'result': {
            'steps': '1900', 'peak_MPa': '24.084862243183274', 'strain_at_peak': '0.006666666666627075',
            'sigma_t_MPa': '24.084862243183274', 'peak_load_N': '2723.9337462926433', 'cracks_tension': '526',
            'cracks_shear': '145', 'neighbour_rebuilds': '2', 'n_particles': '106',
            'n_bonds': '538',
        },
    },
    'triaxial': {
        'history.csv': 'e7bd713b6b0b4e906f45d5fe57b7ed1be5ff08ad5a59553ac5d125ec24f63fa1',
        'cracks.csv': '80d332d02bfec97de2cf33fd508fc5257923378d4e0ef9edf1b38b08dbb988c6',
        'result': {
            'steps': '9400', 'peak_MPa': '143.00565453019874', 'strain_at_peak': '0.002400333239179909',
            'E_GPa': '54.94163631752793', 'nu': '0.12414579112376092', 'E_secant_GPa': '55.13669491235245',
            'deviator_peak_MPa': '133.00565453019874', 'cracks_tension': '7', 'cracks_shear': '0',
            'neighbour_rebuilds': '3', 'n_particles': '246', 'n_bonds': '1392',
        },
    },
}
REFERENCE["checkpointed"] = REFERENCE["resumed"] = REFERENCE["uniaxial"]   # the same run
# the triaxial run above is made with the membrane panels' hard edges of before (their edge
# bands set to 0, runner.scene.PANEL_EDGE_BAND); with the edge bands of issue 16 (a panel's
# force ramps to 0 over its overlap with its neighbours) the same run gives these, stored on
# the commit that made them (docs/engine.md, "Walls")
EDGE_BANDS = {
    'history.csv': 'a7a32421f1756156c9b52a4b4f00f8eee1d4eef102829d30acdfafd05daaf941',
    'cracks.csv': '7b0f8df4827d42600fa737711aaa93c9b24c56949981026fefa790be7f3a7839',
}


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


LEGACY_COLUMNS = 10          # history.csv's columns when the digests were stored


def legacy_history(data: bytes) -> bytes:
    """history.csv cut to its first LEGACY_COLUMNS fields on every line, re-joined with ","
    and the line's own ending, exactly as written (a file of those columns is unchanged)."""
    out = []
    for line in data.splitlines(keepends=True):
        body = line.rstrip(b"\r\n")
        out.append(b",".join(body.split(b",")[:LEGACY_COLUMNS]) + line[len(body):])
    return b"".join(out)


def digest_run(run_dir) -> dict:
    """sha256 of history.csv (its legacy columns) and cracks.csv, and the key result numbers
    at full repr."""
    run_dir = Path(run_dir)
    res = json.loads((run_dir / "result.json").read_text())
    return {"history.csv": sha(legacy_history((run_dir / "history.csv").read_bytes())),
            "cracks.csv": sha((run_dir / "cracks.csv").read_bytes()),
            "result": {k: repr(res[k]) for k in RESULT_KEYS if k in res}}


def digest_assembly(a) -> str:
    h = hashlib.sha256()
    for array in (a.x, a.r, a.edges):
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


def digest_checkpoint_state(path) -> str:
    """sha256 of every state array (name, dtype, shape, bytes) of a checkpoint file."""
    ckpt = C.read(path)
    h = hashlib.sha256()
    for name in sorted(k for k in ckpt.arrays if k.startswith("state/") or k.startswith("solver/")):
        a = np.ascontiguousarray(ckpt.arrays[name])
        h.update(f"{name}{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def run(name, out, *extra):
    assert main(["run", *RUNS[name], *FAST, "--out", str(out), *extra]) == 0
    return digest_run(out)


@pytest.fixture(scope="module")
def digests(tmp_path_factory, tiny, tiny_disc):
    base = tmp_path_factory.mktemp("same_bits")
    got = {"assembly.tiny": digest_assembly(tiny), "assembly.tiny-disc": digest_assembly(tiny_disc)}
    for name in RUNS:
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(scene, "PANEL_EDGE_BAND", (0.0, 0.0))        # the hard edges of before
            got[name] = run(name, base / name)
    got["triaxial.edge-bands"] = run("triaxial", base / "edge-bands")
    # checkpoint round trip: the same uniaxial run with checkpoints, its result and the
    # newest checkpoint removed, resumed from the one before
    ck = base / "checkpointed"
    got["checkpointed"] = run("uniaxial", ck, "--checkpoint-every", "1000")
    files = C.checkpoint_files(ck / C.CKPT_DIR)
    got["checkpoint.state"] = digest_checkpoint_state(files[1][1])
    (ck / "result.json").unlink()
    files[0][1].unlink()
    assert main(["resume", str(ck), "--no-progress", "--no-render"]) == 0
    got["resumed"] = digest_run(ck)
    return got


@pytest.mark.parametrize("key", ["assembly.tiny", "assembly.tiny-disc", *RUNS, "checkpointed",
                                 "checkpoint.state", "resumed"])
def test_same_bits_as_before_the_redesign(digests, key):
    assert digests[key] == REFERENCE[key]


def test_membrane_edge_bands_change_the_triaxial_run_as_stored(digests):
    got = digests["triaxial.edge-bands"]
    assert {k: got[k] for k in EDGE_BANDS} == EDGE_BANDS and got != REFERENCE["triaxial"]


def test_checkpoints_and_resume_change_nothing(digests):
    assert digests["checkpointed"] == digests["uniaxial"] == digests["resumed"]


# --- the defaults a user runs, digested before the package's move into one package per concept
# (the `surface` reading, contact order by index, the following membrane with the panels' edge
# bands, the Brazilian test's adaptive loading at the paper's rate, a softening-law set and the
# energy budget). Stored on commit 4dd7c8d, before the move, by running this module against a
# worktree of that commit with SAME_BITS_DUMP=<file> (the fixture writes its dict there); every
# file is digested whole.
QUICK = ["--no-render", "--no-progress", "--record-every", "100"]
DEFAULT_RUNS = {
    "default.uniaxial": ["uniaxial", "--assembly", "tiny", "--rate", "2e-8", "--allow-fast-rate",
                         "--max-steps", "3000"],
    "default.triaxial": ["triaxial", "--assembly", "tiny", "--confinement", "10", "--rate", "4e-8",
                         "--allow-fast-rate", "--max-steps", "1200"],
    "default.brazilian": ["brazilian", "--assembly", "tiny-disc", "--rate", "1e-8", "--allow-fast-rate",
                          "--rate-control", "adaptive", "--max-steps", "4000"],
    "default.softening": ["uniaxial", "--assembly", "tiny", "--params", "GCM-G3", "--rate", "2e-8",
                          "--allow-fast-rate", "--max-steps", "3000"],
    "default.energy": ["uniaxial", "--assembly", "tiny", "--rate", "2e-8", "--allow-fast-rate",
                       "--max-steps", "2000", "--energy"],
}
RUN_FILES = ("history.csv", "cracks.csv", "energy.csv", "membrane.csv")
REFERENCE_DEFAULTS = {'default.brazilian': {'cracks.csv': '542223413fe79b7fab446653c339e17a1b9f150a32357277ba6a9dbe26f4bb93',
                       'history.csv': '2fbda779cacd4465a39a6e9cad9fd79edc7d0f27c8b72b5dfc8c6b25c23fa4e2',
                       'result': {'cracks_shear': '10',
                                  'cracks_tension': '16',
                                  'n_bonds': '538',
                                  'n_particles': '106',
                                  'neighbour_rebuilds': '2',
                                  'peak_MPa': '12.382718967978741',
                                  'peak_load_N': '1400.452521885684',
                                  'sigma_t_MPa': '12.382718967978741',
                                  'steps': '4000',
                                  'strain_at_peak': '0.0036783854166748627'}},
 'default.energy': {'cracks.csv': 'ad8b614931b686005f929b70c96036d08ddbaa4468cc1d86bb2cfd4a5e70527d',
                    'energy.csv': '36e358a9d5d7e59a417ecdcbd72eacf11123df548e6c24b34d62abb765a1afcb',
                    'history.csv': '4715b4ef44333c515bba47681d520b40c12fe9c404d5aae1bb70d2904fe6c578',
                    'result': {'E_GPa': '55.14849436485057',
                               'E_secant_GPa': '54.91587603407925',
                               'cracks_shear': '0',
                               'cracks_tension': '9',
                               'deviator_peak_MPa': '110.51774877276794',
                               'n_bonds': '1392',
                               'n_particles': '246',
                               'neighbour_rebuilds': '1',
                               'nu': '0.14731932587992672',
                               'peak_MPa': '110.51774877276794',
                               'steps': '2000',
                               'strain_at_peak': '0.0019999978848847166'}},
 'default.softening': {'cracks.csv': '351188ba8b527e0d039c54677bbdc5e885c6ccda12eb9392ace00683c799f012',
                       'history.csv': '1c1b8aec74790c02c50b5736c7941411233485a08051cf2c1955dfaac10d31d5',
                       'result': {'E_GPa': '58.563751629267806',
                                  'E_secant_GPa': '62.49277236960884',
                                  'cracks_shear': '0',
                                  'cracks_tension': '2079',
                                  'deviator_peak_MPa': '150.73113275507464',
                                  'n_bonds': '1392',
                                  'n_particles': '246',
                                  'neighbour_rebuilds': '1',
                                  'nu': '0.2682242434969885',
                                  'peak_MPa': '150.73113275507464',
                                  'steps': '3000',
                                  'strain_at_peak': '0.002999996827327075'}},
 'default.triaxial': {'cracks.csv': '322687a7066a695a6a94d0890982039e57d54c592649a121f7343492749d6b3f',
                      'history.csv': 'c276551d1da08c8e9fcc4105b0733fa463c6537b2882bbb74e04f28ec9b4f94a',
                      'membrane.csv': 'd0eedd4045622c342be41b700f20030fd6cf27098276f689454aa901eba7fc2d',
                      'result': {'E_GPa': '55.52534557013488',
                                 'E_secant_GPa': '55.19289342865288',
                                 'cracks_shear': '0',
                                 'cracks_tension': '6',
                                 'deviator_peak_MPa': '133.1817241757609',
                                 'n_bonds': '1392',
                                 'n_particles': '246',
                                 'neighbour_rebuilds': '7',
                                 'nu': '0.07250787193254547',
                                 'peak_MPa': '143.1817241757609',
                                 'steps': '2100',
                                 'strain_at_peak': '0.0024003352416662035'}},
 'default.uniaxial': {'cracks.csv': '6df0283799c29c9b82129cc0ad1f163696dca673763c2d27700277cbd154787b',
                      'history.csv': 'adcf555d7999844b8614a0188976b5b1c9531c5f50766acc01fb18e7e12d13ad',
                      'result': {'E_GPa': '55.72125465652271',
                                 'E_secant_GPa': '55.112617176564996',
                                 'cracks_shear': '13',
                                 'cracks_tension': '486',
                                 'deviator_peak_MPa': '161.41799244533857',
                                 'n_bonds': '1392',
                                 'n_particles': '246',
                                 'neighbour_rebuilds': '1',
                                 'nu': '0.15064528038838318',
                                 'peak_MPa': '161.41799244533857',
                                 'steps': '3000',
                                 'strain_at_peak': '0.002999996827327075'}}}


def digest_run_whole(run_dir) -> dict:
    """sha256 of every file a run writes that holds its numbers, and the key result numbers."""
    run_dir = Path(run_dir)
    res = json.loads((run_dir / "result.json").read_text())
    out = {name: sha((run_dir / name).read_bytes()) for name in RUN_FILES if (run_dir / name).exists()}
    out["result"] = {k: repr(res[k]) for k in RESULT_KEYS if k in res}
    return out


@pytest.fixture(scope="module")
def default_digests(tmp_path_factory, tiny, tiny_disc):
    import os
    base = tmp_path_factory.mktemp("same_bits_defaults")
    got = {}
    for name, args in DEFAULT_RUNS.items():
        assert main(["run", *args, *QUICK, "--out", str(base / name)]) == 0
        got[name] = digest_run_whole(base / name)
    if os.environ.get("SAME_BITS_DUMP"):
        Path(os.environ["SAME_BITS_DUMP"]).write_text(json.dumps(got, indent=1, sort_keys=True))
    return got


@pytest.mark.parametrize("key", list(DEFAULT_RUNS))
def test_same_bits_at_the_defaults(default_digests, key):
    assert default_digests[key] == REFERENCE_DEFAULTS[key]
