"""The package's import graph: no cycle between stages, and the low stages stay low.

Each module belongs to the stage named by its first component under ``quadnav``
(``quadnav.planners.astar`` → ``planners``; the package root is ``quadnav``).
Every ``import`` counts, at module level or inside a function (a lazy import
still ties the stages together), except those under ``if TYPE_CHECKING:``,
which never run.
"""

from __future__ import annotations

import ast
import functools
import subprocess
import sys
from pathlib import Path

import pytest

import quadnav

PACKAGE = Path(quadnav.__file__).parent
ROOT = "quadnav"

# The pipeline, bottom up: each stage may import only stages before it. A stage
# not listed (a new package) is held to the no-cycle test alone.
PIPELINE = ("errors", "io", "kernel_cache", ROOT, "limits", "processes", "worlds", "grid",
            "sensing", "navigation", "planners", "worldgen", "plots", "flight", "envs",
            "agents", "experiments", "bench", "cli")


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__main__":
            continue  # runs the CLI when imported
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


MODULES = _modules()


def _stage(module: str) -> str:
    parts = module.split(".")
    return ROOT if len(parts) == 1 else parts[1]


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(module: str, path: Path) -> set[str]:
    """The ``quadnav`` modules that ``module`` imports anywhere outside TYPE_CHECKING."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            names.add(source)
            # ``from quadnav import worldgen`` imports the subpackage quadnav.worldgen.
            names.update(f"{source}.{a.name}" for a in node.names
                         if f"{source}.{a.name}" in MODULES)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {n for n in names if n == ROOT or n.startswith(ROOT + ".")}


@functools.cache
def _stage_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        here = _stage(module)
        graph.setdefault(here, set())
        for imported in _imports(module, path):
            there = _stage(imported)
            if there != here:
                graph[here].add(there)
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 = on the current path, 2 = done
    stack: list[str] = []

    def dfs(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state and (cycle := dfs(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := dfs(node)):
            return cycle
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_the_parser_sees_lazy_imports_and_skips_type_checking(tmp_path):
    source = tmp_path / "m.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from quadnav.planners import astar\n"
        "def f():\n    from quadnav.grid import VoxelGrid\n"
        "from . import world\n"
        "from .. import io\n"
    )
    assert _imports("quadnav.worlds.m", source) == {
        "quadnav.grid", "quadnav.worlds", "quadnav.worlds.world", "quadnav", "quadnav.io"}


def test_the_stage_graph_has_no_cycle():
    graph = _stage_graph()
    assert {"worlds", "grid", "planners", "worldgen"} <= set(graph)
    cycle = _find_cycle(graph)
    assert cycle is None, f"import cycle between stages: {' → '.join(cycle or [])}"


@pytest.mark.parametrize("stage", PIPELINE)
def test_each_stage_imports_only_the_stages_below_it(stage):
    graph = _stage_graph()
    if stage not in graph:
        pytest.skip(f"no stage {stage!r} in this tree")
    below = set(PIPELINE[: PIPELINE.index(stage)])
    assert graph[stage] <= below, (
        f"{stage} imports {sorted(graph[stage] - below)}; the order is {' → '.join(PIPELINE)}")


def test_worlds_loads_neither_grid_planners_nor_gymnasium():
    code = ("import sys, quadnav.worlds; "
            "print(sorted(m for m in ('quadnav.grid', 'quadnav.planners', 'quadnav.worldgen', "
            "'gymnasium', 'numba', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.slow  # about 5 s on an idle machine: one fresh import of every module
def test_every_module_imports_on_its_own():
    # Each module is imported into a fresh set of quadnav modules (third-party
    # ones stay loaded), so a cycle that only bites in one import order shows.
    script = (
        "import importlib, sys\n"
        f"for name in {sorted(MODULES)!r}:\n"
        "    for loaded in [m for m in sys.modules if m.split('.')[0] == 'quadnav']:\n"
        "        del sys.modules[loaded]\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except ImportError as exc:\n"
        "        print(f'{name}: {exc}')\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout == ""


def test_the_full_command_line_parser_loads_no_torch():
    # `quadnav --help` builds every command's options, the generalist's settings included.
    code = ("import sys; from quadnav.cli import build_parser; build_parser(); "
            "print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"
