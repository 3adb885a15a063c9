"""The package's import graph: data flows one way, and no private name crosses a package."""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

import fpro

ROOT = Path(fpro.__file__).parent

#: Layers from the bottom up: a package may import only from its own layer or below.
LAYERS = (
    {"errors", "io", "blas"},
    {"geometry"},
    {"manufacturing"},
    {"cad"},
    {"scene"},
    {"refine", "env", "validate", "report"},
    {"search"},
    {"agents"},
    {"methods"},
    {"route"},
    {"layout"},
    {"route_all"},
    {"bench", "sweep", "distributed"},
    {"cli", "__main__", "fpro"},
)
RANK = {name: rank for rank, layer in enumerate(LAYERS) for name in layer}


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "fpro"


def _imports() -> list[tuple[str, str, str]]:
    """(importing module, imported module, imported name) of every fpro import."""
    found = []
    for file in ROOT.rglob("*.py"):
        parts = file.relative_to(ROOT).with_suffix("").parts
        module = ".".join(("fpro", *parts)).removesuffix(".__init__")
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("fpro"):
                found += [(module, node.module, alias.name) for alias in node.names]
            elif isinstance(node, ast.Import):
                found += [(module, a.name, "") for a in node.names if a.name.startswith("fpro")]
    return found


def test_every_package_has_a_layer():
    packages = {_package(m) for m, _, _ in _imports()}
    assert packages <= set(RANK), packages - set(RANK)


def test_no_import_runs_up_a_layer_or_in_a_loop():
    upward = [(src, dst) for src, dst, _ in _imports()
              if RANK[_package(dst)] > RANK[_package(src)]]  # fmt: skip
    assert not upward, upward
    graph: dict[str, set[str]] = defaultdict(set)
    for src, dst, _ in _imports():
        if _package(src) != _package(dst):
            graph[_package(src)].add(_package(dst))

    def reaches(start: str, goal: str, seen: set[str]) -> bool:
        return any(n == goal or (n not in seen and reaches(n, goal, seen | {n}))
                   for n in graph.get(start, ()))  # fmt: skip

    loops = [p for p in list(graph) if reaches(p, p, {p})]
    assert not loops, loops


def _runtime_imports() -> dict[str, set[str]]:
    """fpro module -> the fpro modules it imports when it runs (``if TYPE_CHECKING:`` left
    out); ``from fpro.a import b`` names the module ``fpro.a.b`` where there is one."""
    files = {".".join(("fpro", *f.relative_to(ROOT).with_suffix("").parts)).removesuffix(
        ".__init__"): f for f in ROOT.rglob("*.py")}  # fmt: skip
    edges: dict[str, set[str]] = {module: set() for module in files}
    for module, file in files.items():
        tree = ast.parse(file.read_text(encoding="utf-8"))
        typing_only = {id(n) for node in ast.walk(tree)
                       if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
                       for stmt in node.body for n in ast.walk(stmt)}  # fmt: skip
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("fpro"):
                for alias in node.names:
                    target = f"{node.module}.{alias.name}"
                    edges[module].add(target if target in files else node.module)
            elif isinstance(node, ast.Import):
                edges[module] |= {a.name for a in node.names if a.name.startswith("fpro")}
    return edges


def test_no_import_loop_inside_a_package():
    edges = _runtime_imports()
    loops = set()
    for start in edges:
        stack, seen = [start], {start}
        while stack:
            for target in edges.get(stack.pop(), ()):
                if _package(target) != _package(start):
                    continue
                if target == start:
                    loops.add(start)
                elif target not in seen:
                    seen.add(target)
                    stack.append(target)
    assert not loops, sorted(loops)


def test_no_private_name_is_imported_from_another_package():
    private = [(src, dst, name) for src, dst, name in _imports()
               if name.startswith("_") and not name.startswith("__")
               and _package(src) != _package(dst)]  # fmt: skip
    assert not private, private


def test_the_routing_entry_points_are_at_the_top_level():
    import fpro.route
    import fpro.scene

    assert fpro.route_pipe is fpro.route.route_pipe
    assert fpro.load_scene is fpro.scene.load_scene and fpro.load_field is fpro.scene.load_field
    with pytest.raises(AttributeError):
        _ = fpro.no_such_name


#: The owner of the (kappa, tau) node test and its tau cap, and the geometry-level primitive
#: it wraps for the fitter (below manufacturing): docs/equations.md, Eq. 11 and 19.
FEASIBILITY_OWNERS = {"manufacturing/feasible.py", "geometry/reach.py"}


def _square_of(node: ast.AST) -> str | None:
    """``x`` when ``node`` is ``x * x`` or ``x ** 2``."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
        if ast.unparse(node.left) == ast.unparse(node.right):
            return ast.unparse(node.left)
    if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow)
            and isinstance(node.right, ast.Constant) and node.right.value == 2):  # fmt: skip
        return ast.unparse(node.left)
    return None


def _mentions(node: ast.AST, text: str) -> bool:
    return any(ast.unparse(n) == text for n in ast.walk(node))


def _feasibility_formulas(tree: ast.AST) -> list[int]:
    """Lines that state Eq. (11)/(19) themselves: kappa^2 + tau^2 compared with a term in
    kappa, or the disk's tau reach sqrt(... kappa - kappa^2 ...)."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            for side in sides:
                if not (isinstance(side, ast.BinOp) and isinstance(side.op, ast.Add)):
                    continue
                kappa = _square_of(side.left)
                others = [other for other in sides if other is not side]
                if kappa and _square_of(side.right) and any(_mentions(o, kappa) for o in others):
                    lines.append(node.lineno)
        elif isinstance(node, ast.Call) and ast.unparse(node.func).endswith("sqrt"):
            for sub in ast.walk(node):
                if isinstance(sub, ast.BinOp) and isinstance(sub.op, ast.Sub):
                    kappa = _square_of(sub.right)
                    if kappa and _mentions(sub.left, kappa):
                        lines.append(node.lineno)
    return lines


def test_the_node_feasibility_is_stated_once():
    """Eq. (11)/(19) in the (kappa, tau) plane lives in fpro.manufacturing.feasible (grep-able)."""
    found = {}
    for file in ROOT.rglob("*.py"):
        name = file.relative_to(ROOT).as_posix()
        lines = _feasibility_formulas(ast.parse(file.read_text(encoding="utf-8")))
        if lines and name not in FEASIBILITY_OWNERS:
            found[name] = lines
    assert not found, found
