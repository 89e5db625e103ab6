"""The package's import graph, read from the source with ``ast``, has no circle: every
import counts, the ones inside functions too (a lazy import hides a circle, it does not
remove it)."""
import ast
from pathlib import Path

PKG = Path(__file__).parents[2] / "tisolar"


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    mods = {_module_name(p): p for p in PKG.rglob("*.py")}
    graph = {m: set() for m in mods}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        package = mod if is_pkg else mod.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - node.level + 1]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                # `from . import backend` names the module backend, not the package
                targets = ([stem] if node.module else []) + [f"{stem}.{a.name}" for a in node.names]
            for t in targets:
                # the longest module name that the import names (a package's __init__ otherwise)
                while t and t not in mods:
                    t = t.rsplit(".", 1)[0] if "." in t else ""
                if t and t != mod:
                    graph[mod].add(t)
    # importing a.b runs a/__init__ first: that is an edge too, except from inside a
    for mod in list(graph):
        for t in list(graph[mod]):
            parent = t.rsplit(".", 1)[0] if "." in t else ""
            while parent and parent != "tisolar":
                if parent in mods and not mod.startswith(parent + ".") and mod != parent:
                    graph[mod].add(parent)
                parent = parent.rsplit(".", 1)[0] if "." in parent else ""
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every elementary circle found by a depth-first search (each reported once)."""
    cycles, seen = [], set()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if n == "tisolar":
                continue            # the package's top re-exports; nothing inside imports it (checked below)
            if state.get(n) == 1:
                cyc = stack[stack.index(n):]
                key = frozenset(cyc)
                if key not in seen:
                    seen.add(key)
                    cycles.append(cyc + [n])
            elif state.get(n) is None:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if state.get(m) is None:
            visit(m)
    return cycles


def test_no_import_circles():
    cycles = find_cycles(import_graph())
    assert not cycles, "import circles: " + "; ".join(" → ".join(c) for c in cycles)


def test_nothing_inside_imports_the_package_top():
    g = import_graph()
    offenders = sorted(m for m, deps in g.items() if "tisolar" in deps and m != "tisolar")
    assert not offenders, f"modules importing the package top (use a leaf such as tisolar._version): {offenders}"


def test_the_graph_sees_lazy_imports():
    g = import_graph()
    assert "tisolar.sim.runner" in g["tisolar.study.shard_run"]         # imported inside run_shard
    assert "tisolar.params.instance" in g["tisolar.params.table"]


def test_no_module_is_a_god_module():
    """One physics or one job per module: none over ~400 lines (the integrator was 1,033)."""
    sizes = {p.relative_to(PKG.parent).as_posix(): len(p.read_text().splitlines()) for p in PKG.rglob("*.py")}
    big = {k: v for k, v in sizes.items() if v > 420}
    assert not big, f"modules over 420 lines: {big}"


WINGS = ("io", "sim", "study", "life")
"""The wings from the bottom up: a module imports its own wing and the wings below it. Below them
all sit the shared leaves (``tisolar.params``, ``channels``, ``_version``, ``arguments``, ``constants``, ``expr``);
above them all the faces that assemble every kind of job (the CLI, ``loading``, ``studyfile``,
``study_object``, ``faults``, ``paper``, ``validation`` and the package top)."""
BASE = ("tisolar._version", "tisolar.arguments", "tisolar.channels", "tisolar.constants", "tisolar.expr", "tisolar.params")


def _wing(mod: str):
    """A module's rank: 0 for the shared leaves, 1… for the wings in order, None for the faces."""
    if any(mod == b or mod.startswith(b + ".") for b in BASE):
        return 0
    parts = mod.split(".")
    if len(parts) > 1 and parts[1] in WINGS:
        return 1 + WINGS.index(parts[1])
    return None


def test_every_wing_imports_only_itself_and_the_wings_below():
    g = import_graph()
    wrong = []
    for mod, deps in sorted(g.items()):
        rank = _wing(mod)
        if rank is None:
            continue
        for dep in sorted(deps):
            r = _wing(dep)
            if dep != "tisolar" and (r is None or r > rank):
                wrong.append(f"{mod} → {dep}")
    assert not wrong, "imports against the wings' order: " + "; ".join(wrong)


def test_the_wing_check_sees_an_upward_import():
    assert _wing("tisolar.sim.runner") > _wing("tisolar.io.files") > _wing("tisolar.params.table")
    assert _wing("tisolar.cli") is None and _wing("tisolar.study.spec") < _wing("tisolar.life.mission")


def test_no_flat_module_is_left_outside_a_wing():
    """The package's top holds the faces and shared leaves only; the rest lives in a wing."""
    faces = {"__init__", "_version", "arguments", "channels", "constants", "expr", "cli", "server", "loading", "studyfile",
             "study_object", "faults", "paper"}
    flat = sorted(p.stem for p in PKG.glob("*.py") if p.stem not in faces)
    assert not flat, f"modules outside a wing: {flat}"
