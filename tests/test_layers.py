"""The package's imports follow the flow storyboard -> tweening -> scene -> render ->
output: no module imports from a layer above its own, and no import cycle exists
(imports inside functions count; those under `if TYPE_CHECKING:` do not)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "animator"

#: Modules anyone may import; they import only each other.
FOUNDATION = ("animator.errors", "animator.runtime", "animator.properties",
              "animator.frames", "animator.progress", "animator.version")
#: The flow, top first: a layer may import its own modules, the layers below it and
#: the foundation.
FLOW = ("animator.storyboard", "animator.tweening", "animator.scene", "animator.render",
        "animator.output")


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


MODULES = _modules()


def _type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports_of(path: Path) -> set[str]:
    """The animator modules a file imports, anywhere in it but TYPE_CHECKING blocks."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "animator":
                    found.add(alias.name)
        elif isinstance(node, ast.ImportFrom) and node.module and \
                node.module.split(".")[0] == "animator":
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in MODULES else node.module)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(), str(path)))
    return {m for m in found if m in MODULES}


GRAPH = {name: imports_of(path) - {name} for name, path in MODULES.items()}


def layer(module: str) -> int | None:
    """A module's place in the flow (0 = storyboard), or None outside it."""
    for i, prefix in enumerate(FLOW):
        if module == prefix or module.startswith(prefix + "."):
            return i
    return None


def test_the_graph_is_read():
    assert "animator.tweening.compile" in GRAPH["animator.api"]
    assert "animator.properties" in GRAPH["animator.storyboard.sections"]
    assert len(MODULES) > 40


@pytest.mark.parametrize("module", sorted(FOUNDATION))
def test_the_foundation_imports_only_the_foundation(module):
    assert GRAPH[module] <= set(FOUNDATION), GRAPH[module] - set(FOUNDATION)


@pytest.mark.parametrize("module", sorted(m for m in MODULES if layer(m) is not None))
def test_no_module_imports_from_a_layer_above_it(module):
    own = layer(module)
    upward = []
    for target in GRAPH[module]:
        if target in FOUNDATION:
            continue
        there = layer(target)
        if there is None or there < own:
            upward.append(target)
    assert not upward, f"{module} imports {sorted(upward)}, above it in {FLOW}"


def test_there_is_no_import_cycle():
    done: set[str] = set()

    def walk(node: str, path: list[str]) -> None:
        if node in path:
            cycle = path[path.index(node):] + [node]
            pytest.fail("import cycle: " + " -> ".join(cycle))
        if node in done:
            return
        for target in sorted(GRAPH[node]):
            walk(target, path + [node])
        done.add(node)

    for module in sorted(GRAPH):
        walk(module, [])
