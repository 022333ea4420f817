"""The import graph of nogo: no cycle, every import of nogo's own modules at the top of the module except
for modules that pull in a heavy optional dependency, and every module importable alone."""

import ast
import functools
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

import nogo

SRC = Path(nogo.__file__).parent
HEAVY = {"torch", "stable_baselines3", "casadi", "matplotlib", "ray", "scipy", "numba"}
"""Optional or slow-to-import dependencies: imported only where and when they are needed."""


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _targets(node, importer: str) -> list[str]:
    """The modules an import statement loads (``from a import b`` loads a.b where that is a module)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = node.module or ""
    if node.level:
        package = importer if MODULES[importer].name == "__init__.py" else importer.rpartition(".")[0]
        for _ in range(node.level - 1):
            package = package.rpartition(".")[0]
        base = f"{package}.{base}" if base else package
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]


def imports(name: str) -> tuple[set[str], set[str]]:
    """(top-level imports, imports inside functions) of module ``name``, as module names."""
    top, local = _parsed_imports(name)
    return set(top), set(local)


@functools.cache
def _parsed_imports(name: str) -> tuple[frozenset[str], frozenset[str]]:
    """:func:`imports`, each module parsed once per test run."""
    tree = ast.parse(MODULES[name].read_text())
    top, local = set(), set()

    def visit(node, in_function: bool):
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                (local if inside else top).update(_targets(child, name))
            visit(child, inside)

    visit(tree, False)
    return frozenset(top), frozenset(local)


def graph(with_local: bool = True) -> dict[str, set[str]]:
    """Edges between nogo's modules by their imports (with the packages an import initialises, for an importer
    outside them): the top-level ones, and, ``with_local``, those inside functions too, except an import that
    defers a heavy dependency (of a module that imports one at its top, directly or through others)."""
    edges = {}
    heavy = heavy_modules(graph(with_local=False)) if with_local else set()
    for name in MODULES:
        top, local = imports(name)
        out = set()
        for target in top | ({t for t in local if t not in heavy} if with_local else set()):
            if not target.startswith("nogo"):
                continue
            parts = target.split(".")
            for i in range(1, len(parts) + 1):
                pkg = ".".join(parts[:i])
                if pkg in MODULES and (pkg == target or not name.startswith(pkg + ".")) and pkg != name:
                    out.add(pkg)
        edges[name] = out
    return edges


def package_graph(edges) -> dict[str, set[str]]:
    """The same edges between nogo's first-level packages and modules (nogo.planners, nogo.rl, nogo.result)."""
    def top(name: str) -> str:
        return ".".join(name.split(".")[:2])
    out: dict[str, set[str]] = {}
    for name, targets in edges.items():
        out.setdefault(top(name), set()).update(top(t) for t in targets if top(t) != top(name))
    return out


def heavy_modules(edges) -> set[str]:
    """nogo modules that import a heavy dependency at their top level, directly or through others."""
    heavy = {n for n in MODULES if any(t.split(".")[0] in HEAVY for t in imports(n)[0])}
    changed = True
    while changed:
        changed = False
        for n, out in edges.items():
            if n not in heavy and out & heavy:
                heavy.add(n)
                changed = True
    return heavy


def test_no_import_cycle():
    find_cycle(graph())


def test_no_cycle_between_packages():
    find_cycle(package_graph(graph()))


def find_cycle(edges: dict[str, set[str]]) -> None:
    state: dict[str, int] = {}

    def visit(n, path):
        state[n] = 1
        for m in edges[n]:
            if state.get(m) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*path[path.index(m):], m]))
            if m not in state:
                visit(m, [*path, m])
        state[n] = 2

    for n in edges:
        if n not in state:
            visit(n, [n])


def test_a_known_cycle_is_caught(monkeypatch):
    """The cycle check itself can fail: a graph with a cycle is refused."""
    edges = graph()
    edges["nogo.scenario"] = edges["nogo.scenario"] | {"nogo.result"}
    monkeypatch.setattr(sys.modules[__name__], "graph", lambda: edges)
    with pytest.raises(AssertionError, match="import cycle"):
        test_no_import_cycle()


def test_a_cycle_through_a_function_local_import_is_caught(monkeypatch):
    real = imports

    def with_local_cycle(name):
        top, local = real(name)
        return top, local | ({"nogo.planners.base"} if name == "nogo.result" else set())

    monkeypatch.setattr(sys.modules[__name__], "imports", with_local_cycle)
    with pytest.raises(AssertionError, match="import cycle"):
        test_no_import_cycle()


@pytest.mark.slow  # a fresh interpreter per module: about 2 s
def test_local_imports_of_nogo_modules_only_where_they_pull_in_a_heavy_dependency():
    heavy = heavy_modules(graph(with_local=False))
    for name in MODULES:
        _, local = imports(name)
        light = sorted(t for t in local if t.startswith("nogo") and t not in heavy)
        assert not light, f"{name} imports {light} inside a function: import them at the top"


def test_the_core_imports_no_heavy_dependency():
    heavy = heavy_modules(graph(with_local=False))
    for name in ("nogo", "nogo.scenario", "nogo.result", "nogo.vehicles.step", "nogo.planners", "nogo.planners.base",
                 "nogo.planners.agent", "nogo.rl.agent", "nogo.rl.rollout", "nogo.rl.config", "nogo.maps.runner",
                 "nogo.cli", "nogo.envs"):
        assert name not in heavy, name


@pytest.mark.slow
def test_every_module_imports_alone():
    """Each module in a fresh interpreter of its own, two at a time (one a core)."""
    code = "import importlib, sys\nfor m in sys.argv[1:]:\n    importlib.import_module(m)\n"
    names = [name for name in MODULES if not name.endswith("__main__")]
    with ThreadPoolExecutor(2) as pool:
        runs = pool.map(lambda name: subprocess.run([sys.executable, "-c", code, name], capture_output=True,
                                                    text=True), names)
        for name, r in zip(names, runs, strict=False):
            assert r.returncode == 0, f"{name}: {r.stderr[-500:]}"


def test_the_readme_layout_lists_the_packages_so_that_imports_point_down():
    readme = (SRC.parents[1] / "README.md").read_text()
    block = readme[readme.index("## Layout"):].split("```")[1]
    order = [".".join(Path(line.split()[0]).with_suffix("").parts[1:]) for line in block.splitlines()
             if line.startswith("src/nogo/")]
    edges = package_graph(graph())
    listed = {name for name in edges if name.count(".") == 1 and not name.endswith(("__main__", "version"))}
    assert listed <= set(order), f"not in the README's layout: {sorted(listed - set(order))}"
    for i, name in enumerate(order):
        up = [m for m in edges.get(name, ()) if m in order[:i]]
        assert not up, f"{name} imports {up}, listed above it"
