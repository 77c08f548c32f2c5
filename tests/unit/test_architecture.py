"""The house's rules, read from the source: no import circle, and no arrow back up the
chain config -> model (physics, schemes, integrators) -> driver -> io readers ->
analysis -> report -> sweeps -> cli (README, "Code map"). Imports inside functions count
too: a lazy import is still a dependency. Every room (subpackage or top-level module of
sloshsph) is listed in ALLOWED with the rooms it may import; a new room must be added
there. A circle is a circle even through imports for annotations only (``if
TYPE_CHECKING:``); the rooms' allowances count the imports made at run time."""

import ast
from pathlib import Path

import pytest

import sloshsph

PACKAGE = Path(sloshsph.__file__).parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _nodes(tree, annotations: bool):
    """Every node, or (``annotations`` False) every node except those under ``if
    TYPE_CHECKING:`` (imports for annotations only)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if (not annotations and isinstance(node, ast.If)
                and getattr(node.test, "id", None) == "TYPE_CHECKING"):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _imports(annotations: bool = False) -> dict[str, set[str]]:
    """Module -> the sloshsph modules it imports (anywhere in the file)."""
    paths = {_module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        found: set[str] = set()
        for node in _nodes(ast.parse(path.read_text(encoding="utf-8")), annotations):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                # ``from pkg import mod`` imports the module pkg.mod; ``from mod import
                # name`` the module mod
                targets = [f"{target}.{a.name}" if f"{target}.{a.name}" in paths else target
                           for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            found.update(t for t in targets if t.startswith("sloshsph"))
        graph[name] = found
    # keep only names that are modules
    return {m: {t for t in ts if t in paths and t != m} for m, ts in graph.items()}


GRAPH = _imports()
GRAPH_WITH_ANNOTATIONS = _imports(annotations=True)


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_no_import_circle_between_modules():
    # a package __init__ re-exporting its own modules is not a circle between rooms
    def edges(m):
        return {t for t in GRAPH_WITH_ANNOTATIONS[m]
                if not (m.endswith(_room(t)) and t.startswith(m + "."))}

    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m):
        state[m] = 1
        path.append(m)
        for t in edges(m):
            if state.get(t) == 1:
                raise AssertionError("import circle: " + " -> ".join(path[path.index(t):] + [t]))
            if t not in state:
                visit(t)
        path.pop()
        state[m] = 2

    for m in sorted(GRAPH_WITH_ANNOTATIONS):
        if m not in state:
            visit(m)


def test_config_reads_down_sections_derived_schema():
    # the configuration's own chain: the derived quantities read the keys sections.py
    # names, the schema builds on both (not even an annotation points back)
    assert "sloshsph.config.schema" not in GRAPH_WITH_ANNOTATIONS["sloshsph.config.derived"]
    assert "sloshsph.config.sections" in GRAPH["sloshsph.config.derived"]
    assert "sloshsph.config.derived" in GRAPH["sloshsph.config.schema"]
    assert not {"sloshsph.config.derived", "sloshsph.config.schema"} & GRAPH_WITH_ANNOTATIONS[
        "sloshsph.config.sections"]
    # the schema's other sections (numerics, recording) build on the shared base, and the
    # schema, which gathers them into Config, on them: no arrow back to the schema
    for module in ("base", "numerics", "recording"):
        assert "sloshsph.config.schema" not in GRAPH_WITH_ANNOTATIONS[f"sloshsph.config.{module}"]
    assert {"sloshsph.config.numerics", "sloshsph.config.recording"} <= GRAPH["sloshsph.config.schema"]


_BASE = {"constants", "errors", "registry", "version"}  # leaves anything may import

# what each room may import from the package (besides itself); "" is sloshsph/__init__
ALLOWED = {
    "constants": set(),
    "errors": set(),
    "registry": set(),
    "version": set(),
    "equations": set(),
    "physics": {"constants"},
    "theory": {"constants"},
    "config": {"constants", "errors", "theory", "schemes", "integrators"},
    "schemes": {"physics", "constants", "registry", "equations"},
    "integrators": {"registry", "equations"},
    "model": {"physics", "schemes", "integrators", "errors", "constants", "equations"},
    "depth": {"physics", "schemes", "model", "errors", "constants"},
    # gpu: the default csph on numba's CUDA target, a Model (model) with the CPU's
    # physics compiled again for the device (physics) and its constants (schemes)
    "gpu": {"physics", "schemes", "integrators", "model", "errors", "constants"},
    "io": {"config", "errors", "constants", "version"},
    # analysis: the steady-state stop applies the report's own rule (analysis.periods);
    # theory (a leaf): its window is the beat with the nearest natural mode
    "driver": {"model", "depth", "gpu", "schemes", "io", "config", "errors", "constants", "version",
               "analysis", "theory"},
    "analysis": {"io", "constants", "theory", "errors"},
    # report: the animation rebuilds the tank's motion from the run's configuration with
    # the one factory of it (model.initial.tank_motion)
    "report": {"analysis", "io", "config", "theory", "model"} | _BASE,
    # api: a run (driver) and its folder (io); report for the run's figures
    "api": {"driver", "io", "report", "config"} | _BASE,
    # sweeps: the members on the device share one pool (gpu.pool, sweeps/batched.py)
    "sweeps": {"api", "driver", "gpu", "report", "analysis", "io", "config", "schemes",
               "theory"} | _BASE,
    "cli": {"api", "sweeps", "report", "analysis", "driver", "io", "config", "schemes", "theory",
            "cost"}
           | _BASE,
    # provenance: the figures' records (docs), from the configuration alone
    "provenance": {"config"} | _BASE,
    "": {"api", "config", "io", "sweeps", "report", "provenance"} | _BASE,  # the public names
    "__main__": {"cli"},  # python -m sloshsph: the command line alone
    # the cost before a run: arithmetic on a config with the integrators' time step rule;
    # its calibration drives a model (driver) for a second
    "cost": {"config", "integrators", "schemes", "driver", "version"},
}


def test_every_room_is_listed():
    # a room without an entry would be allowed nothing and fail above with a puzzling
    # message; an entry may name a room that is being added on another branch
    rooms = {_room(m) for m in GRAPH}
    assert rooms <= set(ALLOWED), f"rooms without an entry in ALLOWED: {sorted(rooms - set(ALLOWED))}"


@pytest.mark.parametrize("room", sorted(ALLOWED))
def test_no_arrow_back_up(room):
    wrong = {}
    for m, targets in GRAPH.items():
        if _room(m) != room:
            continue
        bad = {t for t in targets if _room(t) != room and _room(t) not in ALLOWED[room]}
        if bad:
            wrong[m] = sorted(bad)
    assert not wrong, f"{room} imports what it must not: {wrong}"


def test_the_package_root_only_imports_the_public_api():
    # sloshsph/__init__ may import anything (it is the top), but the physics, model and
    # driver must never import the command line, plotting or sweeps
    for m, targets in GRAPH.items():
        if _room(m) in ("physics", "schemes", "integrators", "model", "depth", "driver", "io"):
            assert not {t for t in targets if _room(t) in ("cli", "report", "sweeps", "api")}, m
