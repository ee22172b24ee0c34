"""The README's Python snippets run as written (imports, names, calls), so that moving a module
cannot break the user's guide silently. Long runs are shortened where the snippet starts them:
the lab test gets a step cap, the batch of triaxials is checked and not run."""
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def snippets() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def snippet_with(*words) -> str:
    found = [s for s in snippets() if all(w in s for w in words)]
    assert len(found) == 1, f"the README has {len(found)} Python snippets with {words}"
    return found[0]


def test_the_readme_has_its_snippets():
    assert len(snippets()) >= 3


def test_the_api_snippet_runs(tmp_path, monkeypatch, assembly_cache):
    import taichi_gcm
    from taichi_gcm import api
    real = api.run_test
    monkeypatch.setattr(api, "run_test", lambda *a, **k: real(*a, **k, max_steps=1500))
    monkeypatch.chdir(tmp_path)
    ns = {}
    exec(snippet_with("run_test(", "load_result("), ns)
    assert ns["again"].result == ns["res"].result
    assert (tmp_path / "runs" / "demo" / "stress_strain.png").is_file()
    assert ns["res"].steps == 1500 and taichi_gcm.run_test is api.run_test


def test_the_engine_snippet_runs():
    from taichi_gcm.verification.cube import lattice_cube
    x, r, edges = lattice_cube(3, seed=2)
    x = x + [0.0, 0.0, 1.05 * r.max() - x[:, 2].min()]     # resting just above the snippet's platen at z = 0
    ns = {"x": x, "r": r, "edges": edges}
    exec(snippet_with("ModelBuilder", "Solver("), ns)
    assert ns["solver"].state is not None


def test_the_batch_snippet_names_real_requests(monkeypatch, tmp_path):
    from taichi_gcm.runner import batch
    from taichi_gcm.runner.request import check_request
    seen = {}

    def check_only(reqs, outs):
        seen["checked"] = [check_request(q) for q in reqs]
        seen["outs"] = outs
        return [None] * len(reqs)

    monkeypatch.setattr(batch, "run_requests", check_only)
    monkeypatch.chdir(tmp_path)
    exec(snippet_with("run_requests"), {})
    assert len(seen["checked"]) == len(seen["outs"]) == 3
