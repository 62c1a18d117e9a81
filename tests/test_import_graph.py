"""The layout's imports run one way, down the layers of ``docs/architecture.md``: no package
imports one above it, and no module of ``hgc`` or ``flows`` imports itself back, directly or
round a loop.

Every import counts, the ones inside functions and under ``TYPE_CHECKING`` too: a lazy import
still ties the two modules together.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hgc", "flows")
# bottom to top (docs/architecture.md): a package may import its own layer's modules and those below
LAYERS = (
    ("hgc.config", "hgc.geometry", "hgc.rng", "hgc.records", "hgc.parallel", "hgc.memory"),
    ("hgc.hand",),
    ("hgc.io",),
    ("hgc.perception",),
    ("hgc.tracking", "hgc.objects"),
    ("hgc.sim",),
    ("hgc.grasps",),
    ("hgc.model",),
    ("hgc.selection",),
    ("hgc.labels",),
    ("hgc.eval",),
    ("hgc.baselines",),
    ("hgc.train",),
    ("hgc.viz",),
    ("flows",),
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def resolve(name: str, modules: set[str]) -> str | None:
    """The project module ``name`` refers to (itself, or the nearest enclosing module), or None."""
    while name:
        if name in modules:
            return name
        name = name.rpartition(".")[0]
    return None


def import_graph() -> dict[str, set[str]]:
    """module -> the project modules it imports (``from a import b``: ``a.b`` when that is a module)."""
    files = {module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    modules = set(files)
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for mod, path in files.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" for a in node.names] or [base]
            for t in targets:
                dep = resolve(t, modules)
                if dep is not None and dep != mod:
                    graph[mod].add(dep)
    return graph


def package_of(module: str) -> tuple[int, str]:
    """(the index in :data:`LAYERS`, the package) of the package that holds ``module``."""
    for i, layer in enumerate(LAYERS):
        for p in layer:
            if module == p or module.startswith(p + "."):
                return i, p
    raise KeyError(f"{module}: in no layer of LAYERS (tests/test_import_graph.py); add its package")


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """``a -> b`` for every import of a module in a higher layer, or of another package of the same
    layer (the package ``hgc`` itself, its ``__init__``, imports nothing)."""
    out = []
    for a, deps in sorted(graph.items()):
        for b in sorted(deps):
            (la, pa), (lb, pb) = package_of(a), package_of(b)
            if lb > la or (lb == la and pa != pb):
                out.append(f"{a} -> {b}")
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_loop_of_three_and_none_in_a_chain():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_graph_sees_lazy_and_relative_imports():
    graph = import_graph()
    assert "hgc.geometry.pinhole" in graph["hgc.sim.camera"]
    assert "flows.deployment_config" in graph["flows.evaluate"]
    assert "flows.evaluate" in graph["flows.serve"]  # imported inside build_deployments


def test_no_module_imports_itself_back():
    found = cycles(import_graph())
    assert not found, "import cycles (move what both sides need to a module below them): " + "; ".join(
        " <-> ".join(c) for c in found)


def test_every_import_runs_down_the_layers():
    found = upward_imports({m: d for m, d in import_graph().items() if m != "hgc"})
    assert not found, "imports up the layers (move the shared code down, see docs/architecture.md): " + \
        "; ".join(found)


def test_the_layer_check_finds_an_upward_import_added_to_the_real_graph():
    graph = import_graph()
    graph["hgc.hand.kinematics"] = graph["hgc.hand.kinematics"] | {"hgc.sim.execution"}  # hand -> sim: up
    graph["hgc.eval.protocol"] = graph["hgc.eval.protocol"] | {"hgc.labels.views"}  # eval -> labels: down
    assert upward_imports({m: d for m, d in graph.items() if m != "hgc"}) == [
        "hgc.hand.kinematics -> hgc.sim.execution"]


# ------------------------------------------------------- only the flows' own tests import flows
TESTS = ROOT / "tests"
FLOWS_TESTS = TESTS / "flows"


def flows_imports(source: str, filename: str = "<source>") -> list[str]:
    """The ``flows`` modules that ``source`` imports: at its top, inside functions, or through
    ``importlib.import_module`` / ``__import__`` of a literal name. Running one as a subprocess
    (``python -m flows.x``) imports nothing into the test's process and is not counted."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:  # relative: a module of tests
            names = [node.module or ""]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            func = node.func
            called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if called in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                names = [node.args[0].value]
        found += [n for n in names if n == "flows" or n.startswith("flows.")]
    return found


def test_the_flows_import_finder_sees_lazy_imports_and_not_subprocess_calls():
    source = """
import flows.options
from hgc.config import load_config
from .box_camera import XML


def test_a():
    from flows.predict import predict_depth
    import importlib
    importlib.import_module("flows.replay")


def test_b():
    subprocess.run([sys.executable, "-m", "flows.predict", "--depth", "d.png"])
    assert "flows.scenes" in message
"""
    assert flows_imports(source) == ["flows.options", "flows.predict", "flows.replay"]


def test_only_the_flows_own_tests_import_flows():
    found = [f"{p.relative_to(ROOT)}: {', '.join(mods)}" for p in sorted(TESTS.rglob("*.py"))
             if not p.is_relative_to(FLOWS_TESTS) and (mods := flows_imports(p.read_text(), str(p)))]
    assert not found, "tests outside tests/flows/ that import flows (move them to tests/flows/, or run the " \
        "flow as `python -m flows.x`): " + "; ".join(found)


def test_a_camera_to_grasps_stays_in_perception_selection_and_below():
    """``hgc.selection.from_camera`` (what hgc predict runs from depth to ranked grasps) reaches
    no module of the labels, the benchmark, the baselines, training or pictures, lazily or not;
    and the benchmark (``hgc.eval``) never reaches a model's module."""
    graph = import_graph()

    def reach(start: str) -> set[str]:
        seen, todo = set(), [start]
        while todo:
            for dep in graph[todo.pop()] - seen:
                seen.add(dep)
                todo.append(dep)
        return seen

    above = ("hgc.labels", "hgc.eval", "hgc.baselines", "hgc.train", "hgc.viz", "flows")
    assert not [m for m in reach("hgc.selection.from_camera") if m.startswith(above)]
    scoring = reach("hgc.eval.protocol") | reach("hgc.eval.grasp_file")
    assert not [m for m in scoring if m.startswith(("hgc.model", "hgc.baselines", "hgc.train"))]
