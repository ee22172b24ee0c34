"""Run directories: a finished run is never replaced without --overwrite, `--out ""` is
refused, and one process writes a run directory at a time (a second run or a resume is
refused naming the holder's PID; a killed holder's lock does not block a resume)."""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from taichi_gcm.rundir import lock as rundir
from taichi_gcm.cli import main

RUN = ["run", "uniaxial", "--assembly", "tiny", "--record-every", "50", "--no-render", "--no-progress"]


def run(out, steps=300, *extra):
    return main([*RUN, "--max-steps", str(steps), "--out", str(out), *extra])


def result(out):
    return json.loads((Path(out) / "result.json").read_text())


def hold_lock(run_dir):
    """A process that holds ``run_dir``'s lock until killed; returns it once it holds it."""
    proc = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom taichi_gcm.rundir.lock import locked\n"
                             "with locked(sys.argv[1], note='test holder'):\n"
                             "    print('held', flush=True)\n    time.sleep(120)\n", str(run_dir)],
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_finished_run_is_kept_unless_overwrite(tmp_path, assembly_cache, capsys):
    out = tmp_path / "run"
    assert run(out) == 0
    assert (out / "run.log").is_file()                          # written with --no-progress too
    before = (out / "result.json").read_bytes()
    capsys.readouterr()
    assert run(out, 200) == 2
    err = capsys.readouterr().err
    assert str(out) in err and "--overwrite" in err and "finished run" in err
    assert (out / "result.json").read_bytes() == before         # untouched
    (out / "crack_map.png").write_bytes(b"an earlier run's picture")
    (out / "notes.txt").write_text("mine")
    assert run(out, 200, "--overwrite") == 0
    assert result(out)["steps"] == 200
    assert not (out / "crack_map.png").exists()                 # nothing of the earlier run is left
    assert (out / "notes.txt").read_text() == "mine"            # what taichi-gcm did not write stays
    assert not (out / rundir.LOCK_NAME).exists()


def test_an_empty_out_is_refused(tmp_path, assembly_cache, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert run("") == 2
    assert "--out is empty" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []                       # not written to the default directory


def test_an_unfinished_run_is_refused_and_resume_is_suggested(tmp_path, capsys):
    out = tmp_path / "run"
    (out / "checkpoints").mkdir(parents=True)
    (out / "history.csv").write_text("step\n0\n")
    assert run(out) == 2
    err = capsys.readouterr().err
    assert "unfinished run" in err and f"taichi-gcm resume {out}" in err
    assert (out / "history.csv").read_text() == "step\n0\n"


def test_a_second_run_on_the_same_out_is_refused_with_the_first_ones_pid(tmp_path, assembly_cache, capsys):
    out = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-m", "taichi_gcm", *RUN, "--max-steps", "1500",
                              "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not (out / rundir.LOCK_NAME).exists() and first.poll() is None and time.time() < deadline:
            time.sleep(0.02)
        assert first.poll() is None, first.communicate()
        assert run(out, 300) == 2
        err = capsys.readouterr().err
        assert f"PID {first.pid}" in err and socket.gethostname() in err and str(out) in err
    finally:
        _, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    res = result(out)
    rows = (out / "history.csv").read_text().splitlines()
    assert res["steps"] == 1500 and len(rows) == 1 + 1 + 1500 // 50   # one run's history, not two mixed
    assert res["provenance"]["command"][-1] == str(out)


@pytest.fixture(scope="module")
def resumable(tmp_path_factory, assembly_cache):
    """A finished run with checkpoints; copy them into a fresh directory to resume it."""
    src = tmp_path_factory.mktemp("src")
    assert run(src, 300, "--checkpoint-every", "100") == 0
    return src


def unfinished_copy(src, dst):
    shutil.copytree(src / "checkpoints", dst / "checkpoints")
    return dst


def test_a_resume_while_the_run_is_written_is_refused_and_a_killed_holders_lock_is_not(resumable, tmp_path,
                                                                                       capsys):
    out = unfinished_copy(resumable, tmp_path / "run")
    holder = hold_lock(out)
    try:
        assert main(["resume", str(out), "--no-render", "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert f"PID {holder.pid}" in err and "test holder" in err
        assert not (out / "history.csv").exists()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert rundir.holder(out)["pid"] == holder.pid              # the dead holder's lock file is still there
    assert main(["resume", str(out), "--no-render", "--no-progress"]) == 0
    assert result(out)["steps"] == result(resumable)["steps"]
    assert not (out / rundir.LOCK_NAME).exists()


def dead_pid():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_without_flock_the_pid_in_the_lock_file_decides(tmp_path, monkeypatch):
    """File systems without flock: a live PID on this host or any PID on another host is
    busy; a dead PID on this host is a stale lock, taken over."""
    monkeypatch.setattr(rundir, "_flock", lambda fd: False)
    lock = tmp_path / rundir.LOCK_NAME
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        for pid, host in ((sleeper.pid, socket.gethostname()), (dead_pid(), "elsewhere.example")):
            lock.write_text(f"pid {pid}\nhost {host}\n")
            with pytest.raises(rundir.RunDirBusy, match=f"PID {pid} on {host}"):
                with rundir.locked(tmp_path):
                    pass
    finally:
        sleeper.kill()
        sleeper.wait()
    lock.write_text(f"pid {dead_pid()}\nhost {socket.gethostname()}\n")
    with rundir.locked(tmp_path):
        assert rundir.holder(tmp_path)["pid"] == os.getpid()
    assert not lock.exists()


def test_the_lock_is_reentrant_in_a_thread_and_exclusive_across_threads(tmp_path):
    import threading
    with rundir.locked(tmp_path):
        with rundir.locked(tmp_path):                           # the CLI, then the library it calls
            pass
        assert (tmp_path / rundir.LOCK_NAME).exists()
        errors = []
        t = threading.Thread(target=lambda: errors.append(_try_lock(tmp_path)))
        t.start()
        t.join()
        assert isinstance(errors[0], rundir.RunDirBusy)
    assert not (tmp_path / rundir.LOCK_NAME).exists()


def _try_lock(path):
    try:
        with rundir.locked(path):
            return None
    except rundir.RunDirBusy as exc:
        return exc


def test_a_campaign_keeps_a_finished_run_of_other_settings_unless_overwrite(tmp_path, assembly_cache,
                                                                           monkeypatch):
    from taichi_gcm.studies import campaign
    from taichi_gcm.studies.campaign import CampaignSettings, plan, run_campaign, run_dir_name
    from taichi_gcm.errors import InputError
    monkeypatch.setattr(campaign, "_execute_all", lambda *a: pytest.fail("a run started"))   # refused before
    settings = CampaignSettings(sets=("GCM-A1",), confinements_MPa=(10.0,), assembly="tiny", disc="tiny-disc",
                                rate=1e-8, brazilian_rate=1e-8)
    other = tmp_path / run_dir_name(plan(settings)[0])
    other.mkdir()
    (other / "result.json").write_text(json.dumps(dict(test="uniaxial", status="post-peak", rate_m_per_step=5e-9)))
    with pytest.raises(InputError, match=f"finished run of other settings: {other}.*--overwrite"):
        run_campaign(settings, tmp_path, log=lambda *_: None)
    assert json.loads((other / "result.json").read_text())["rate_m_per_step"] == 5e-9
    assert not (tmp_path / rundir.LOCK_NAME).exists()


@pytest.mark.parametrize("command", ["table2", "study"])
def test_a_campaign_into_a_single_runs_directory_is_refused(resumable, command, capsys, monkeypatch):
    from taichi_gcm.studies import campaign, study
    started = lambda *a, **k: pytest.fail("the campaign started")                # refused before
    monkeypatch.setattr(campaign, "load_assembly", started)
    monkeypatch.setattr(study, "_measure", started)
    assert main([command, "--out", str(resumable)]) == 2
    err = capsys.readouterr().err
    assert "not a campaign" in err and "--overwrite" in err
    assert not (resumable / "table2.json").exists() and not (resumable / "study.json").exists()
