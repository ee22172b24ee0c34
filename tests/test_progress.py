"""Progress fitted to where it goes: a tqdm bar on a terminal, plain periodic lines in a
file or pipe (no carriage return, no escape code), and the same lines in run.log."""
import io
import os
import re
import select
import sys

from taichi_gcm.runner import progress as P
from taichi_gcm.cli import main

ESCAPES = re.compile("[\r\x1b]")


def test_redirected_stderr_gets_plain_periodic_lines_and_run_log_the_same(tmp_path, assembly_cache, monkeypatch):
    out = tmp_path / "run"
    with open(tmp_path / "stderr.txt", "w") as fh:
        monkeypatch.setattr(sys, "stderr", fh)
        assert main(["run", "uniaxial", "--assembly", "tiny", "--max-steps", "300", "--record-every", "50",
                     "--no-render", "--out", str(out)]) == 0
        monkeypatch.undo()
    err = (tmp_path / "stderr.txt").read_text()
    assert not ESCAPES.search(err), repr(err[:200])
    lines = [l for l in err.splitlines() if l.startswith("[uniaxial ")]
    assert len(lines) >= 5                                   # one per 10 % of the step cap reached
    assert "100% of cap" in lines[-1] and "step 300" in lines[-1]
    log = (out / "run.log").read_text().splitlines()
    assert "start uniaxial" in log[0] and "pid" in log[0] and "taichi-gcm" in log[0]
    assert "end step cap at step 300" in log[-1] and "result.json written" in log[-1]
    assert [l.split(" ", 1)[1] for l in log[1:-1]] == lines   # the same lines, with the time of day
    assert not ESCAPES.search("\n".join(log))


def test_plain_lines_come_every_interval_while_the_fraction_is_unknown(monkeypatch):
    now = [1000.0]
    monkeypatch.setattr(P.time, "time", lambda: now[0])
    stream = io.StringIO()
    bar = P.Progress("triaxial", stream=stream, interval_s=10.0)
    for i in range(10):                                      # 4 s apart, isotropic: no fraction
        bar.show(f"isotropic step {i}")
        now[0] += 4.0
    bar.done("finished")
    lines = stream.getvalue().splitlines()
    assert [l.rsplit(" ", 1)[-1] for l in lines] == ["0", "3", "6", "9"]   # t = 0, 12, 24, 36 (+ the last)
    assert lines[1].startswith("[triaxial 0:00:12] ")


def test_a_terminal_gets_a_live_tqdm_bar(tmp_path):
    master, slave = os.openpty()
    with os.fdopen(slave, "w") as tty:
        bar = P.Progress("uniaxial", stream=tty, log_path=tmp_path / "run.log")
        assert bar.tty
        bar.show("step 100  stress 5.0 MPa", fraction=0.25, force=True)
        bar.show("step 200  stress 9.0 MPa", fraction=0.5, force=True)
        bar.done("finished")
    shown = b""
    while select.select([master], [], [], 0.2)[0]:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        shown += chunk
    os.close(master)
    text = shown.decode()
    assert "\r" in text and "50%|" in text and "stress 9.0 MPa" in text      # tqdm redraws one line
    log = (tmp_path / "run.log").read_text()
    assert "50% of cap  step 200" in log and not ESCAPES.search(log)          # plain in the log
