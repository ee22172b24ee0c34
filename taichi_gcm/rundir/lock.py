"""Run directories: who may write one, and when an earlier run in it may be replaced.

Two rules keep a result from being lost or mixed with another run's (docs/reliability.md):

* **One writer.** A process that writes a run directory holds an exclusive
  ``fcntl.flock`` on ``RUN_DIR/.taichi-gcm.lock``, a file that names its PID and host.
  A second writer (a run or a resume on the same directory) is refused with the holder's
  PID. The kernel drops a flock when its process dies, so a killed run leaves no lock
  that blocks ``resume``. On a file system without flock the lock file's PID is checked
  instead: alive on this host, or on another host (which cannot be checked), is busy; a
  dead PID on this host is a stale lock and is taken over.
* **No silent overwrite.** A fresh run into a directory that already holds a run (a
  result.json, a history, checkpoints, renders...) is refused unless ``overwrite``; then
  the earlier run's files are removed before the new run starts, so none of them is left
  beside the new results. Files that taichi-gcm does not write are left alone.
"""
from __future__ import annotations

import errno
import os
import shutil
import socket
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from taichi_gcm.errors import InputError

LOCK_NAME = ".taichi-gcm.lock"
# what a run (and `taichi-gcm render`) writes into its directory
RUN_FILES = ("result.json", "history.csv", "membrane.csv", "energy.csv", "cracks.csv", "particles.npz", "run.log",
             "INTERRUPTED.txt", "FAILED.txt", "stress_strain.png", "load_displacement.png", "crack_counts.png",
             "crack_growth.gif", "crack_growth.mp4")
RUN_PATTERNS = ("crack_*.png",)
RUN_DIRS = ("checkpoints", "snapshots", "vtk")
CAMPAIGN_FILES = ("table2.json", "table2.md", "study.json", "study.md", "calibration.json", "calibration.md")
_NO_FLOCK = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL}


class RunDirBusy(InputError):
    """Another process is writing the run directory."""


def run_outputs(run_dir) -> list[str]:
    """Names of the taichi-gcm outputs (a run's or a campaign's) in ``run_dir``."""
    d = Path(run_dir)
    if not d.is_dir():
        return []
    found = [n for n in (*RUN_FILES, *CAMPAIGN_FILES) if (d / n).is_file()]
    found += sorted(p.name for pattern in RUN_PATTERNS for p in d.glob(pattern) if p.name not in found)
    found += [f"{n}/" for n in RUN_DIRS if (d / n).is_dir()]
    return found


def check_fresh(run_dir, overwrite: bool = False, option: str = "--out") -> Path:
    """A directory a fresh run may write: new, empty, or without taichi-gcm outputs;
    with ``overwrite``, also one that holds an earlier run. Raises InputError naming the
    directory and the option otherwise (no file is touched). Whether the path can be
    made at all is ``runner.request.check_out_dir``'s business."""
    out = Path(run_dir)
    found = run_outputs(out)
    if found and not overwrite:
        if any(n in CAMPAIGN_FILES for n in found):
            what = "a campaign"
        else:
            what = "a finished run" if "result.json" in found else "an unfinished run"
        resume = ("; or continue it with: taichi-gcm resume " + str(out)
                  if "result.json" not in found and "checkpoints/" in found else "")
        raise InputError(f"{option} {out} already holds {what} ({', '.join(found[:5])}"
                         f"{', ...' if len(found) > 5 else ''}); pass --overwrite (overwrite=True) to replace "
                         f"it, or choose another directory{resume}")
    return out


def clear_run(run_dir) -> list[str]:
    """Remove an earlier run's outputs from ``run_dir`` (not the lock, not foreign files);
    returns what was removed."""
    d = Path(run_dir)
    removed = [n for n in run_outputs(d) if n not in CAMPAIGN_FILES]
    for name in removed:
        path = d / name.rstrip("/")
        if name.endswith("/"):
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    return removed


# ---------------------------------------------------------------------- the lock
class RunLock:
    """An exclusive lock on one run directory (use ``locked``)."""

    def __init__(self, run_dir: Path, fd: int, created: bool):
        self.dir, self.fd, self.created, self.depth = run_dir, fd, created, 1
        self.path = run_dir / LOCK_NAME

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)   # while held: a waiter on the old file sees it gone
        finally:
            os.close(self.fd)
            self.fd = None
        if self.created:                         # a directory this lock made and nothing wrote
            try:
                self.dir.rmdir()
            except OSError:
                pass


_held: dict[tuple[str, int], RunLock] = {}


@contextmanager
def locked(run_dir, note: str = ""):
    """Hold the run directory's lock (creating the directory) for the ``with`` block.

    Re-entrant within one thread: a caller that holds it (the CLI) and the library it
    calls (run_request, run_lab_test) share one lock. Raises RunDirBusy (an InputError)
    naming the holder's PID and host when another process, or thread, holds it.
    ``note`` goes into the lock file (what the holder is doing).
    """
    run_dir = Path(run_dir)
    key = (os.path.realpath(run_dir), threading.get_ident())
    lock = _held.get(key)
    if lock is not None:
        lock.depth += 1
        try:
            yield lock
        finally:
            lock.depth -= 1
        return
    lock = _acquire(run_dir, note)
    _held[key] = lock
    try:
        yield lock
    finally:
        del _held[key]
        lock.release()


def holder(run_dir) -> dict:
    """What the lock file of ``run_dir`` says: pid, host, since, note (empty if none)."""
    try:
        text = (Path(run_dir) / LOCK_NAME).read_text()
    except (OSError, UnicodeDecodeError):
        return {}
    return _parse(text)


def _parse(text: str) -> dict:
    info = {}
    for line in text.splitlines():
        key, _, value = line.partition(" ")
        info[key] = value.strip()
    try:
        info["pid"] = int(info["pid"])
    except (KeyError, ValueError):
        info.pop("pid", None)
    return info


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:                       # someone else's process: alive
        return True
    return True


def _busy(run_dir: Path, info: dict) -> RunDirBusy:
    pid = info.get("pid", "unknown")
    host = info.get("host", "unknown host")
    since = f" since {info['since']}" if info.get("since") else ""
    doing = f" ({info['note']})" if info.get("note") else ""
    return RunDirBusy(f"{run_dir} is being written by PID {pid} on {host}{since}{doing}: one process "
                      f"writes a run directory at a time; wait for it, stop it, or choose another directory "
                      f"(lock file {run_dir / LOCK_NAME})")


def _flock(fd: int) -> bool:
    """Take the flock; False where the file system has none. BlockingIOError if held."""
    import fcntl
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise
    except OSError as exc:
        if exc.errno in _NO_FLOCK:
            return False
        raise
    return True


def _acquire(run_dir: Path, note: str) -> RunLock:
    created = not run_dir.exists()
    path = run_dir / LOCK_NAME
    me = socket.gethostname()
    for _ in range(100):
        try:
            run_dir.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise InputError(f"{run_dir}: cannot write its lock file {path} ({exc.strerror or exc})") from None
        try:
            if not _flock(fd):
                # no flock here: trust the PID in the file (a small race between two starts
                # remains; documented)
                info = _parse(os.pread(fd, 4096, 0).decode(errors="replace"))
                if "pid" in info and info["pid"] != os.getpid() and (
                        info.get("host") != me or pid_alive(info["pid"])):
                    raise _busy(run_dir, info)
        except BlockingIOError:
            info = _parse(os.pread(fd, 4096, 0).decode(errors="replace"))
            os.close(fd)
            raise _busy(run_dir, info) from None
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:                                   # not unlinked by a releasing holder meanwhile
            since = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            text = f"pid {os.getpid()}\nhost {me}\nsince {since}\n" + (f"note {note}\n" if note else "")
            os.ftruncate(fd, 0)
            os.pwrite(fd, text.encode(), 0)
            return RunLock(run_dir, fd, created)
        os.close(fd)
    raise RunDirBusy(f"{run_dir}: could not take the lock {path} (it keeps being replaced)")


@contextmanager
def claim_fresh(run_dir, overwrite: bool = False, note: str = ""):
    """Hold the lock of ``run_dir`` for a fresh run: refused (InputError) while another
    process writes it or, unless ``overwrite``, when it holds an earlier run, whose files
    ``overwrite`` removes first. Checked under the lock: a run that finished a moment
    ago is seen."""
    with locked(run_dir, note) as lock:
        check_fresh(run_dir, overwrite)
        clear_run(run_dir)
        yield lock


# ---------------------------------------------------------------------- campaigns
def check_campaign_dir(out_dir, overwrite: bool = False, option: str = "--out") -> Path:
    """A campaign directory (table2, study): new, or a campaign's (restarted: its finished
    runs are reused), not a single run's directory unless ``overwrite``."""
    out = Path(out_dir)
    found = [n for n in run_outputs(out) if n not in CAMPAIGN_FILES]
    if found and not overwrite:
        raise InputError(f"{option} {out} holds a run ({', '.join(found[:5])}), not a campaign; pass --overwrite "
                         "(overwrite=True) to write the campaign there anyway, or choose another directory")
    return out


def stale_results(run_dirs, overwrite: bool = False) -> None:
    """Refuse (InputError, every one named) campaign run directories that hold a finished
    run of other settings (the campaign reuses the ones of its own), unless ``overwrite``.
    An unfinished run there is the campaign's own, stopped midway, and is redone."""
    stale = [str(d) for d in run_dirs if (Path(d) / "result.json").is_file()]
    if stale and not overwrite:
        raise InputError(f"{len(stale)} run director{'y holds' if len(stale) == 1 else 'ies hold'} a finished run "
                         f"of other settings: {', '.join(stale[:4])}{', ...' if len(stale) > 4 else ''}; pass "
                         "--overwrite (overwrite=True) to redo them, or choose another --out")
