"""The package as a user installs it: the wheel carries what a run reads, under one namespace.

An editable install (what the suite runs on) finds files in the source tree, so these tests read
the built wheel itself; CI also installs that wheel into a fresh virtual environment and runs the
main job from outside the repository (``.ci/run``).
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import taichi_gcm

ROOT = Path(__file__).resolve().parents[1]

if sys.version_info >= (3, 11):
    import tomllib
else:                                                        # pragma: no cover
    import tomli as tomllib


def _pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _source_dir(package: str, package_dir: dict) -> Path:
    """Where ``package`` lives in the repository, after setuptools' package-dir mapping."""
    for prefix in sorted(package_dir, key=len, reverse=True):
        if package == prefix or package.startswith(prefix + "."):
            rest = package[len(prefix):].lstrip(".").split(".") if package != prefix else []
            return ROOT / package_dir[prefix] / Path(*rest) if rest else ROOT / package_dir[prefix]
    return ROOT / Path(*package.split("."))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    # Built from a copy: setuptools builds in-tree, and a stale build/ would leak old files into it.
    src = tmp_path_factory.mktemp("src") / "taichi-gcm"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", "build", "dist", "runs", "*.egg-info",
                                                              "__pycache__", ".pytest_cache"))
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(out)],
                   check=True, capture_output=True, cwd=out)
    (path,) = out.glob("taichi_gcm-*.whl")
    return zipfile.ZipFile(path)


def test_every_code_folder_is_a_listed_package():
    tool = _pyproject()["tool"]["setuptools"]
    listed = set(tool["packages"])
    mapped = {_source_dir(p, tool.get("package-dir", {})).resolve() for p in listed}
    found = {init.parent.resolve() for top in ("taichi_gcm", "render", "specimens")
             for init in (ROOT / top).rglob("__init__.py") if "__pycache__" not in init.parts}
    assert found - mapped == set(), "folders with __init__.py that the wheel would leave out"
    assert all(d.is_dir() for d in mapped), "packages listed in pyproject.toml with no folder"


def test_the_wheel_carries_the_specimens_parameter_sets_and_study(wheel):
    from taichi_gcm.genesis.specimen import NAMED_SPECIMENS, PARAMETER_FILE

    names = set(wheel.namelist())
    for file in list(NAMED_SPECIMENS.values()) + [PARAMETER_FILE.name]:
        assert f"taichi_gcm/specimens/{file}" in names
    assert {"taichi_gcm/data/study.json", "taichi_gcm/data/study-coarse.json"} <= names
    assert "taichi_gcm/render/__init__.py" in names and "taichi_gcm/__main__.py" in names


def test_the_wheel_puts_nothing_but_taichi_gcm_on_the_path(wheel):
    tops = {n.split("/")[0] for n in wheel.namelist() if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"taichi_gcm"}
    meta = next(n for n in wheel.namelist() if n.endswith(".dist-info/METADATA"))
    text = wheel.read(meta).decode()
    assert f"Version: {taichi_gcm.__version__}" in text
    assert "License" in text and "Author" in text and "Project-URL" in text


def test_no_top_level_render_module_outside_the_repository(tmp_path):
    code = "import importlib.util; print(importlib.util.find_spec('render'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert out.stdout.strip() == "None"


def test_version_from_the_command_and_python_m(tmp_path, capsys):
    from taichi_gcm.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"taichi-gcm {taichi_gcm.__version__}"
    out = subprocess.run([sys.executable, "-m", "taichi_gcm", "--version"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.strip() == f"taichi-gcm {taichi_gcm.__version__}"


def test_data_is_found_by_package_name_not_by_source_path():
    from taichi_gcm.genesis.specimen import SPECIMEN_DIR
    from taichi_gcm.labtests.bounds import STUDY_FILE

    assert SPECIMEN_DIR.samefile(ROOT / "specimens")
    assert STUDY_FILE.is_file() and STUDY_FILE.parent.samefile(ROOT / "taichi_gcm" / "data")
    src = "\n".join(p.read_text() for p in (ROOT / "taichi_gcm").rglob("*.py"))
    assert "parents[1] / \"specimens\"" not in src and "\"docs\" / \"study" not in src
