"""The package layout: no run-time import cycle, and no import from a higher layer (robot < core < app)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("robot", "core", "app")
LAYER = {name: rank for rank, name in enumerate(PACKAGES)}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


class _ImportVisitor(ast.NodeVisitor):
    """Collects the project modules imported by one file (``from pkg import sub`` of a submodule counts as sub)."""

    def __init__(self, package: str, known: set[str], runtime_only: bool) -> None:
        self.package, self.known, self.runtime_only = package, known, runtime_only
        self.found: set[str] = set()

    def visit_If(self, node: ast.If) -> None:
        if not (self.runtime_only and _is_type_checking(node)):
            for child in node.body:
                self.visit(child)
        for child in node.orelse:
            self.visit(child)

    def visit_Import(self, node: ast.Import) -> None:
        self.found.update(a.name for a in node.names if a.name in self.known)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = node.module or ""
        if node.level:
            parts = self.package.split(".")[: len(self.package.split(".")) - node.level + 1]
            base = ".".join(p for p in [*parts, base] if p)
        submodules = {f"{base}.{a.name}" for a in node.names} & self.known
        self.found.update(submodules)
        if base in self.known and len(submodules) < len(node.names):  # a name of the package itself
            self.found.add(base)


def _imports(path: Path, known: set[str], runtime_only: bool) -> set[str]:
    """The project modules that ``path`` imports, at run time only or with type-checking imports too."""
    module = _module_name(path) if path.is_relative_to(ROOT) else path.stem
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    visitor = _ImportVisitor(package, known, runtime_only)
    visitor.visit(ast.parse(path.read_text(encoding="utf-8")))
    return visitor.found - {module}


def _graph(runtime_only: bool) -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(path, set(modules), runtime_only) for name, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    result: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                result.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return result


def test_no_run_time_import_cycle() -> None:
    assert _cycles(_graph(runtime_only=True)) == []


def test_no_import_from_a_higher_layer() -> None:
    """robot needs nothing from core or app, core nothing from app, type-checking imports included."""
    bad = [
        f"{module} imports {target}"
        for module, targets in _graph(runtime_only=False).items()
        for target in targets
        if LAYER[target.split(".")[0]] > LAYER[module.split(".")[0]]
    ]
    assert bad == []


def test_the_checks_see_a_cycle_and_an_upward_import(tmp_path: Path) -> None:
    """The checks above can fail: a planted cycle and a planted robot → core import are found."""
    graph = _graph(runtime_only=True)
    graph["core.plan.params"] = graph["core.plan.params"] | {"core.pipeline"}
    assert any("core.plan.params" in c and "core.pipeline" in c for c in _cycles(graph))
    planted = tmp_path / "planted.py"
    planted.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from core.plan import params\n")
    assert _imports(planted, set(_modules()), runtime_only=False) == {"core.plan.params"}
    assert _imports(planted, set(_modules()), runtime_only=True) == set()


@pytest.mark.parametrize("package", ["core", "core.plan", "core.refs", "core.dynamics", "core.resonance", "robot"])
def test_every_package_states_its_surface(package: str) -> None:
    import importlib

    module = importlib.import_module(package)
    assert module.__all__, package
    assert all(hasattr(module, name) for name in module.__all__)


#: Longest function allowed in core/ [lines, docstring included]: "about 80", so that each reads at once.
MAX_FUNCTION_LINES = 85


def test_core_functions_read_at_once() -> None:
    long = [
        f"{path.relative_to(ROOT)}:{node.lineno} {node.name} has {node.end_lineno - node.lineno + 1} lines"
        for path in sorted((ROOT / "core").rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and node.end_lineno is not None
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert long == []


def test_the_pipeline_imports_without_the_viewer_s_and_the_identification_s_libraries() -> None:
    """`core` and `robot` leave yourdfpy (with trimesh, about 1 s) and scipy.signal (about 0.6 s) to the viewer
    and the resonance identification: each census worker and every command imports the pipeline."""
    code = (
        "import sys, core, robot, core.census; r = robot.load('compliant_biped'); "
        "print(sorted(m for m in ('yourdfpy', 'trimesh', 'scipy.signal') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "[]"
    viewer = "import sys, robot; robot.load('compliant_biped').urdf; print('yourdfpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", viewer], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "True"  # a control: the probe sees yourdfpy once the viewer loads it


def test_check_s_fix_search_imports_without_the_gui_library() -> None:
    """`hop-designer check --fixes` searches the sliders' values with the app's fix search (app.hints, the slider
    specifications, the fixes' text): none of it is GUI code, so the command leaves viser (about 0.3 s) alone."""
    probe = "import sys, app.cli, app.commands.check, app.compute, app.hints, app.specs, app.fix; print('viser' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "False"
    control = "import sys, app.controls; print('viser' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", control], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "True"  # a control: the probe sees viser once the GUI's controls import it
