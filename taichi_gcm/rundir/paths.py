"""Output paths, checked before any work: can a directory or file be made where asked?

A run that has computed for an hour must not fail at its first write, and a refused
invocation must leave nothing behind, so every ``--out`` is checked up front against
what the file system will do: the length of each path component and of the whole
path, what already exists there (a file where a directory is wanted, a directory
where a file is wanted, a file above it) and whether the deepest existing directory
takes a new entry. The last is a probe (an empty temporary directory made and removed
at once), because ``os.access`` says yes to root even where the file system says no.

Pure Python, no Taichi: the render layer uses it too.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

_NAME_MAX, _PATH_MAX = 255, 4096          # POSIX defaults where pathconf cannot say


def _limits(directory: Path) -> tuple[int, int]:
    try:
        return os.pathconf(directory, "PC_NAME_MAX"), os.pathconf(directory, "PC_PATH_MAX")
    except (OSError, ValueError, AttributeError):
        return _NAME_MAX, _PATH_MAX


def out_problem(path, want: str = "dir") -> str | None:
    """Why ``path`` cannot be written as a directory (``want="dir"``) or a file
    (``want="file"``), or None when it can. Creates nothing (the probe is removed)."""
    text = os.fspath(path)
    if not text.strip():
        return "is empty"
    if "\0" in text:
        return "contains a NUL character"
    path = Path(os.path.abspath(text))
    ancestor = next((p for p in (path, *path.parents) if _exists(p)), Path(path.anchor))
    name_max, path_max = _limits(ancestor if ancestor.is_dir() else ancestor.parent)
    for part in path.parts[1:]:
        size = len(os.fsencode(part))
        if size > name_max:
            return (f"the name {part[:24]}... is {size} bytes, longer than the file system allows "
                    f"({name_max} bytes)")
    if len(os.fsencode(str(path))) >= path_max:
        return f"the path is {len(os.fsencode(str(path)))} bytes, longer than the file system allows ({path_max})"
    if ancestor == path:
        if want == "dir" and not path.is_dir():
            return "exists and is not a directory"
        if want == "file" and path.is_dir():
            return "is an existing directory; give a file name"
    if not ancestor.is_dir():
        return f"{ancestor} is a file, not a directory"
    probe_in = path if (want == "dir" and ancestor == path) else ancestor
    if ancestor == path and want == "file":
        probe_in = path.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".taichi-gcm-probe-", dir=probe_in))
    except OSError as exc:
        return f"cannot write in {probe_in} ({exc.strerror or exc})"
    return None


def _exists(path: Path) -> bool:
    try:
        os.lstat(path)
        return True
    except OSError:
        return False
