"""The shape of the code: the layers, no import cycles, no module over 400 lines, a package root of
a handful of modules, and no switch on a test kind's name outside its LabTest record."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"taichi_gcm": ROOT / "taichi_gcm", "taichi_gcm.render": ROOT / "render"}
MAX_LINES = 400
MAX_ROOT_MODULES = 6          # loose modules in taichi_gcm/ besides __init__ and __main__

# The layers, bottom to top (docs/architecture.md). A module imports modules of its own layer or
# of a layer below, never above: function-local imports count.
LAYERS = [
    ("base", ("taichi_gcm.errors", "taichi_gcm.materials", "taichi_gcm.resources", "taichi_gcm.version")),
    ("engine", ("taichi_gcm.engine",)),
    ("genesis", ("taichi_gcm.genesis",)),
    ("run directory", ("taichi_gcm.rundir",)),
    ("lab-test records", ("taichi_gcm.labtests",)),
    ("analysis", ("taichi_gcm.analysis",)),
    ("runner", ("taichi_gcm.runner",)),
    ("verification", ("taichi_gcm.verification",)),
    ("studies", ("taichi_gcm.studies", "taichi_gcm.data")),
    ("render", ("taichi_gcm.render",)),
    ("interface", ("taichi_gcm.api", "taichi_gcm.cli", "taichi_gcm.__main__", "taichi_gcm")),
]


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg, folder in PACKAGES.items():
        for path in folder.rglob("*.py"):
            if "__pycache__" in path.parts:
                continue
            rel = path.relative_to(folder).with_suffix("").parts
            if pkg == "taichi_gcm" and rel and rel[0] == "render":
                continue
            name = ".".join((pkg,) + tuple(p for p in rel if p != "__init__"))
            mods[name] = path
    return mods


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Every taichi_gcm module ``name`` imports, at module level or inside a function."""
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parts = base[:len(base) - node.level + 1] + (node.module.split(".") if node.module else [])
            else:
                parts = (node.module or "").split(".")
            target = ".".join(parts)
            for alias in node.names:                  # "from . import x" may import a module x
                sub = f"{target}.{alias.name}"
                out.add(sub if sub in known else target)
        elif isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
    return {m for m in out if m in known and m != name}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return comps


def _parents(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def test_no_import_cycles():
    mods = _modules()
    # a package's __init__ importing its own submodules is not a cycle worth reporting
    graph = {m: {t for t in _imports(m, p, set(mods)) if m not in _parents(t)} for m, p in mods.items()}
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_over_400_lines():
    long = {str(p.relative_to(ROOT)): n for p in _modules().values()
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert long == {}


def test_no_switch_on_a_test_kinds_name_outside_its_record():
    """A comparison with "uniaxial", "triaxial" or "brazilian" outside taichi_gcm/labtests means a
    new test kind would touch that file too."""
    names = {"uniaxial", "triaxial", "brazilian"}
    found = []
    for mod, path in _modules().items():
        if mod.startswith("taichi_gcm.labtests"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare):
                consts = [c for c in [node.left, *node.comparators] if isinstance(c, ast.Constant)]
                if any(c.value in names for c in consts):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert found == []


def layer_of(module: str) -> tuple[int, str]:
    """(layer index, the layer's package or module that holds ``module``); the longest prefix wins."""
    best = None
    for i, (_, members) in enumerate(LAYERS):
        for m in members:
            if (module == m or module.startswith(m + ".")) and (best is None or len(m) > len(best[1])):
                best = (i, m)
    if best is None:
        raise AssertionError(f"{module} is in no layer: add it to LAYERS (and docs/architecture.md)")
    return best


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """Imports that go up the layers."""
    out = []
    for mod, targets in graph.items():
        i, _ = layer_of(mod)
        for t in targets:
            j, _ = layer_of(t)
            if j > i:
                out.append(f"{mod} ({LAYERS[i][0]}) imports {t} ({LAYERS[j][0]})")
    return sorted(out)


def test_the_layers_hold():
    mods = _modules()
    graph = {m: {t for t in _imports(m, p, set(mods)) if m not in _parents(t)} for m, p in mods.items()}
    assert len(LAYERS) >= 6
    assert layer_violations(graph) == []


def test_the_layer_check_finds_an_upward_import():
    graph = {"taichi_gcm.engine.solver": {"taichi_gcm.runner.driver"}, "taichi_gcm.runner.driver": {"taichi_gcm.engine"},
             "taichi_gcm.genesis.packing": {"taichi_gcm.rundir.lock"}}
    assert layer_violations(graph) == [
        "taichi_gcm.engine.solver (engine) imports taichi_gcm.runner.driver (runner)",
        "taichi_gcm.genesis.packing (genesis) imports taichi_gcm.rundir.lock (run directory)"]


def test_the_package_root_keeps_a_handful_of_modules():
    loose = sorted(p.name for p in (ROOT / "taichi_gcm").glob("*.py") if p.name not in ("__init__.py", "__main__.py"))
    assert len(loose) <= MAX_ROOT_MODULES, loose
