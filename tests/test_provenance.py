"""result.json says what made it (versions, git commit), how it was asked for (command
line or API call), with which material values, and on which arch it really ran."""
import json
import platform
import shutil
import socket
import subprocess
from dataclasses import asdict
from pathlib import Path

import numpy as np
import taichi as ti

import taichi_gcm
from taichi_gcm.engine import backend
from taichi_gcm.rundir import provenance
from taichi_gcm.cli import main
from taichi_gcm.materials import parameter_set

ARGS = ["run", "uniaxial", "--assembly", "tiny", "--params", "GCM-B2", "--max-steps", "200", "--record-every",
        "50", "--no-render", "--no-progress"]


def source_commit():
    root = Path(taichi_gcm.__file__).resolve().parent.parent
    if shutil.which("git") is None or not (root / ".git").exists():
        return None
    return subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_result_json_records_versions_command_material_and_machine(tmp_path, assembly_cache):
    argv = [*ARGS, "--out", str(tmp_path / "run")]
    assert main(argv) == 0
    res = json.loads((tmp_path / "run" / "result.json").read_text())
    prov = res["provenance"]
    assert prov["taichi_gcm"] == taichi_gcm.__version__
    assert prov["git_commit"] == source_commit()
    assert prov["taichi"] == ".".join(map(str, ti.__version__))
    assert prov["numpy"] == np.__version__ and prov["python"] == platform.python_version()
    assert prov["command"] == ["taichi-gcm", *argv]
    assert prov["material"] == asdict(parameter_set("GCM-B2"))      # every value, not only the name
    assert prov["material"]["E_tension"] != prov["material"]["E_compression"]
    cfg = ti.lang.impl.current_cfg()
    assert prov["taichi_arch"] == cfg.arch.name and prov["arch"] == "cpu"
    assert prov["threads"] == cfg.cpu_max_num_threads
    assert prov["host"] == socket.gethostname() and prov["started_utc"].endswith("Z")
    assert res["params"] == "GCM-B2" and res["settings"]["arch"] == "cpu"   # the old keys stay


def test_the_arch_that_ran_is_recorded_not_the_one_asked_for(tmp_path, assembly_cache, monkeypatch):
    """`--arch cuda` on a machine without a GPU: Taichi runs on the CPU, and says so."""
    from taichi_gcm.runner.request import RunRequest, run_request
    monkeypatch.setitem(backend._state, "arch", "cuda")              # asked for cuda; Taichi runs x64
    res = run_request(RunRequest(test="uniaxial", assembly="tiny", max_steps=100), tmp_path / "run")
    prov = res["provenance"]
    assert prov["arch_requested"] == "cuda" and prov["arch"] == "cpu" and res["settings"]["arch"] == "cpu"
    assert prov["command"]["api"].startswith("taichi_gcm.runner.request.run_request(RunRequest(test='uniaxial'")


def test_no_git_is_no_failure(monkeypatch):
    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")
    monkeypatch.setattr(subprocess, "run", no_git)
    provenance.software.cache_clear()
    try:
        soft = provenance.software()
        assert soft["git_commit"] is None and soft["taichi_gcm"] == taichi_gcm.__version__
    finally:
        provenance.software.cache_clear()


def test_a_resumed_run_keeps_the_first_segments_provenance_and_lists_the_resume(tmp_path, assembly_cache):
    full = tmp_path / "full"
    first = [*ARGS, "--checkpoint-every", "100", "--out", str(full)]
    assert main(first) == 0
    out = tmp_path / "resumed"
    (out / "checkpoints").mkdir(parents=True)
    name = "ckpt-0000000100.ckpt"
    (out / "checkpoints" / name).write_bytes((full / "checkpoints" / name).read_bytes())
    again = ["resume", str(out), "--no-render", "--no-progress"]
    assert main(again) == 0
    a, b = (json.loads((d / "result.json").read_text()) for d in (full, out))
    assert b["provenance"]["command"] == ["taichi-gcm", *first]
    (resume,) = b["provenance"].pop("resumes")
    assert resume["command"] == ["taichi-gcm", *again] and resume["from_step"] == 100
    assert resume["arch"] == "cpu" and resume["host"] == socket.gethostname()
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b                                   # the same run, started by the same command
