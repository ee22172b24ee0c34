"""Shared fixtures: Taichi on the CPU backend, f64, initialised once per test session.

Small scenes hold their data in ti.ndarrays (large ones in fields that go with the
scene, tests/test_storage.py), so tests need no ti.reset between them: each
scene's memory goes with it and compiled kernels are shared (a reset would recompile).
"""
import numpy as np
import pytest

from taichi_gcm.engine import backend


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu():
    backend.init(arch="cpu", precision="f64", seed=0)
    yield


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def assembly_cache(tmp_path_factory):
    """A per-session genesis cache: each test assembly is generated once per run."""
    import os
    path = tmp_path_factory.mktemp("assemblies")
    old = os.environ.get("TAICHI_GCM_CACHE")
    os.environ["TAICHI_GCM_CACHE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("TAICHI_GCM_CACHE", None)
    else:
        os.environ["TAICHI_GCM_CACHE"] = old


@pytest.fixture(scope="session")
def tiny(assembly_cache):
    from taichi_gcm.runner.request import load_assembly
    return load_assembly("tiny")


@pytest.fixture(scope="session")
def tiny_disc(assembly_cache):
    from taichi_gcm.runner.request import load_assembly
    return load_assembly("tiny-disc")
