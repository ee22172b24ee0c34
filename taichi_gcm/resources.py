"""Where the package's data lives once installed: ``importlib.resources``, never ``__file__``.

The repository keeps the design card's top-level folders (``specimens/``, ``render/``);
``pyproject.toml`` installs them as ``taichi_gcm.specimens`` and ``taichi_gcm.render``, so a
wheel, an sdist and an editable install all find the same files by package name.
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def package_dir(package: str) -> Path:
    """The directory of an installed (or editable) data package, as a real path.

    Wheels are unpacked on install, so the package's files are ordinary files; a zipped
    install (not supported) would be refused here rather than later.
    """
    path = Path(str(files(package)))
    if not path.is_dir():
        raise RuntimeError(f"package data {package!r} is not a directory on disk ({path}); "
                           "install taichi-gcm from a wheel or a source tree, not a zip")
    return path
