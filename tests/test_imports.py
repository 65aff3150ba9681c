"""The package's import rule: no cycles between modules, and the top-level units form layers.

Every import counts, the ones inside functions included (they are dependencies all the
same), except those under ``if TYPE_CHECKING:``, which only the type checker runs.
"""

from __future__ import annotations

import ast
import graphlib
from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "d2a_bench"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _runtime_imports(tree: ast.AST) -> list[str]:
    """Absolute d2a_bench modules a file imports, outside ``if TYPE_CHECKING:`` blocks."""
    found: list[str] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("d2a_bench"):
            found.append(node.module)
            found.extend(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            found.extend(alias.name for alias in node.names if alias.name.startswith("d2a_bench"))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def _module_graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in files.items():
        for target in _runtime_imports(ast.parse(path.read_text())):
            if target in files and target != name:
                graph[name].add(target)
    return graph


def _unit(module: str) -> str:
    """The top-level module or sub-package a module belongs to (``d2a_bench.generator.x`` -> generator)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "d2a_bench"


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        return list(exc.args[1])
    return None


def test_no_module_imports_itself_through_others():
    """No import cycle between the package's modules."""
    assert _cycle(_module_graph()) is None


def test_top_level_units_form_layers():
    """Between its top-level modules and sub-packages the package imports only downwards: no unit
    imports one that (through others) imports it, so e.g. the generator never imports the methods
    that use it, nor the suites the evaluation report that reads them."""
    units: dict[str, set[str]] = defaultdict(set)
    for module, targets in _module_graph().items():
        units[_unit(module)] |= {_unit(t) for t in targets if _unit(t) != _unit(module)}
    assert _cycle(units) is None
    assert "methods" not in units["generator"] and "evaluation" not in units["suites"]


def test_the_checker_sees_a_cycle():
    """The check is not vacuous: a two-module loop is reported."""
    assert _cycle({"a": {"b"}, "b": {"a"}}) is not None
    tree = ast.parse("from d2a_bench.x import y\nif TYPE_CHECKING:\n    from d2a_bench.z import w\n")
    assert _runtime_imports(tree) == ["d2a_bench.x", "d2a_bench.x.y"]


FAMILIES = ("d2a_bench.generator.unet", "d2a_bench.generator.cogvideox")
"""The generator's backbones, one sub-package each."""


def _family(module: str) -> str | None:
    return next((f for f in FAMILIES if module == f or module.startswith(f + ".")), None)


def _family_violations(graph: dict[str, set[str]]) -> list[str]:
    """Imports that break the generator's rule: a backbone's code is imported only by the factory
    (``generator.factory``) and its own sub-package; its configuration (plain data) also by
    ``generator.configuration_generator``, which composes both; one backbone never imports the other."""
    found = []
    for module, targets in graph.items():
        for target in targets:
            family = _family(target)
            if family is None or family == _family(module) or module == "d2a_bench.generator.factory":
                continue
            composes = module == "d2a_bench.generator.configuration_generator" and _family(module) is None
            if composes and target.rsplit(".", 1)[-1].startswith("configuration_"):
                continue
            found.append(f"{module} -> {target}")
    return found


def test_the_generator_backbones_meet_only_in_the_factory():
    """Shared generator code, the methods and the CLI import no backbone's code: they go through the
    factory, typed on the pipeline protocol."""
    assert _family_violations(_module_graph()) == []


def test_the_family_check_sees_a_crossing():
    crossing = {"d2a_bench.generator.validation": {"d2a_bench.generator.unet.pipeline_unet"}}
    assert _family_violations(crossing) == [
        "d2a_bench.generator.validation -> d2a_bench.generator.unet.pipeline_unet"
    ]
    allowed = {
        "d2a_bench.generator.factory": {"d2a_bench.generator.cogvideox.training_cogvideox"},
        "d2a_bench.generator.configuration_generator": {"d2a_bench.generator.unet.configuration_unet"},
        "d2a_bench.generator.unet.training_unet": {"d2a_bench.generator.unet.pipeline_unet"},
    }
    assert _family_violations(allowed) == []
