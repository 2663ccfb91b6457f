"""The house's structure: no import circle, and no import from a lower layer into a higher one.

Every ``import shiv.x`` and ``from shiv.x import y`` is read from the source (at module
level and inside functions alike, so an import deferred to call time to dodge a circle
still counts), over every module of the installed package, wherever its source lies (an
editable install maps ``shiv.experiments`` from ``experiments/``): the library, the
application (``shiv.app``) and the reproduction layer. Parent packages that Python
initialises on the way to a submodule are not edges: only the module an import statement
names is.

The layers, lowest first, are a rule on the module's place, not a list of modules:
:data:`LAYERS`. A module may import its own layer's modules and lower ones only.

The package ``shiv`` itself (``shiv/__init__.py``) is the public facade: the top layer. It
may name every layer (``shiv.compare`` lives in the reproduction layer, which its lazy
``__getattr__`` loads on first use; its ``TYPE_CHECKING`` imports make that edge visible
here), and no module may import it: a library module that did (``from shiv import compare``)
would reach the application and the reproduction layer through it, which this rule catches
as an upward import. A module imports the module that defines a name instead.
"""

from __future__ import annotations

import ast
import importlib.util
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

#: The layers, lowest first: the library (every ``shiv`` module outside the others), the
#: Hydra application, then the reproduction layer's core modules (at the top of
#: ``experiments/``), its figure kinds, its report and its pipeline, its calls for library
#: users (``experiments/api/``: ``shiv.compare``, which runs and aggregates in one process),
#: the commands a user types (``python -m shiv.experiments.<command>``: top-level modules
#: with a ``__main__`` guard), and last the public facade, the package ``shiv`` itself.
LAYERS = (
    "library",
    "app",
    "experiments core",
    "experiments.artifacts",
    "experiments.report",
    "experiments.pipeline",
    "experiments.api",
    "experiments commands",
    "facade",
)
ROOMS = ("artifacts", "report", "pipeline", "api")
#: The module that is the facade layer: ``shiv/__init__.py``.
FACADE = "shiv"
#: Packages of the optional extras (the labelling window's pygame-ce): a library module that
#: needs one is skipped where it is not installed.
OPTIONAL = ("pygame",)


ROOT = Path(__file__).resolve().parents[1]


def shipped_roots() -> list[str]:
    """``shiv`` and the packages ``pyproject.toml`` maps from folders of their own
    (``shiv.experiments`` from ``experiments/``, ``shiv.conf`` from ``conf/``)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return ["shiv", *(k for k in project["tool"]["setuptools"]["package-dir"] if k != "shiv")]


def package_modules() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the installed package."""
    names: dict[str, Path] = {}
    for package in shipped_roots():
        root = importlib.import_module(package)
        names[package] = Path(root.__file__)
        for info in pkgutil.walk_packages(root.__path__, f"{package}."):
            spec = importlib.util.find_spec(info.name)
            if spec is not None and spec.origin and spec.origin.endswith(".py"):
                names[info.name] = Path(spec.origin)
    return names


def is_command(path: Path) -> bool:
    """Whether a module runs as a command (``if __name__ == "__main__":``)."""
    return any(
        isinstance(node, ast.If)
        and isinstance(node.test, ast.Compare)
        and isinstance(node.test.left, ast.Name)
        and node.test.left.id == "__name__"
        for node in ast.parse(path.read_text()).body
    )


def layer_of(name: str, path: Path) -> str:
    """The layer of module ``name`` (source ``path``), by where it lies."""
    if name == FACADE:
        return "facade"
    parts = name.split(".")
    if parts[1:2] == ["app"] or parts[1:2] == ["conf"]:
        return "app"
    if parts[1:2] != ["experiments"]:
        return "library"
    if len(parts) > 2 and parts[2] in ROOMS:
        return f"experiments.{parts[2]}"
    if len(parts) == 3 and is_command(path):
        return "experiments commands"
    return "experiments core"


def module_names(root: Path, package: str) -> dict[str, Path]:
    """Dotted module name -> source file, for every ``.py`` under ``root``."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = [package, *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names[".".join(parts)] = path
    return names


def imported_modules(name: str, path: Path, modules: set[str], package: str) -> set[str]:
    """The package's modules that ``name`` (source ``path``) names in an import."""
    is_package = path.name == "__init__.py"
    targets = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                targets.add(sub if sub in modules else source)
    return {t for t in targets if t in modules and t != name and t.split(".")[0] == package}


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (a package laid out below ``root``)."""
    return graph_of(module_names(root, package), package)


def graph_of(names: dict[str, Path], package: str) -> dict[str, set[str]]:
    """Module -> the modules of ``names`` it imports."""
    known = set(names)
    return {name: imported_modules(name, path, known, package) for name, path in names.items()}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (as a closed path) per strongly connected component with more than one
    module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    components.append(sorted(component))
    return [_cycle_through(graph, set(c), c[0]) for c in components]


def _cycle_through(graph: dict[str, set[str]], component: set[str], start: str) -> list[str]:
    """A shortest closed path start -> ... -> start inside one strongly connected component."""
    previous = {start: None}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for child in sorted(graph[node] & component):
                if child == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return [*reversed(path), start]
                if child not in previous:
                    previous[child] = node
                    following.append(child)
        frontier = following
    raise AssertionError(f"{start} is not on a cycle of {sorted(component)}")


@pytest.fixture(scope="module")
def house() -> tuple[dict[str, Path], dict[str, set[str]]]:
    """Every module of the installed ``shiv`` and its import graph."""
    names = package_modules()
    return names, graph_of(names, "shiv")


def test_the_whole_house_is_walked(house):
    names, graph = house
    assert "shiv.kernels.engine" in graph and graph["shiv.kernels.engine"]
    assert {"shiv.experiments.registry", "shiv.experiments.pipeline.driver"} <= set(names)
    assert {layer_of(n, p) for n, p in names.items()} == set(LAYERS)


def test_the_package_has_no_import_cycle(house):
    _, graph = house
    cycles = find_cycles(graph)
    assert not cycles, "import cycles in shiv: " + "; ".join(" -> ".join(c) for c in cycles)


def upward_imports(names: dict[str, Path], graph: dict[str, set[str]]) -> list[str]:
    """Every import from a module into a module of a higher layer, as text."""
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    found = []
    for name, targets in sorted(graph.items()):
        here = layer_of(name, names[name])
        for target in sorted(targets):
            there = layer_of(target, names[target])
            if rank[there] > rank[here]:
                found.append(f"{name} ({here}) imports {target} ({there})")
    return found


def test_no_layer_imports_a_higher_one(house):
    names, graph = house
    upward = upward_imports(names, graph)
    assert not upward, "imports into a higher layer:\n" + "\n".join(upward)


def test_an_upward_import_is_found(house):
    names, graph = house
    graph = {k: set(v) for k, v in graph.items()}
    graph["shiv.experiments.measures"].add("shiv.experiments.report.findings")
    assert upward_imports(names, graph) == [
        "shiv.experiments.measures (experiments core) imports "
        "shiv.experiments.report.findings (experiments.report)"
    ]


def test_the_facade_reaches_the_reproduction_layer_and_nothing_imports_it(house):
    names, graph = house
    assert layer_of(FACADE, names[FACADE]) == "facade"
    assert "shiv.experiments.api.comparison" in graph[FACADE]
    importers = sorted(n for n, targets in graph.items() if FACADE in targets)
    assert importers == [], f"modules importing the facade {FACADE}: {importers}"


def test_an_import_of_the_facade_or_of_the_api_from_below_is_found(house):
    names, graph = house
    graph = {k: set(v) for k, v in graph.items()}
    graph["shiv.learner"].add(FACADE)
    graph["shiv.experiments.pipeline.driver"].add("shiv.experiments.api.comparison")
    assert upward_imports(names, graph) == [
        "shiv.experiments.pipeline.driver (experiments.pipeline) imports "
        "shiv.experiments.api.comparison (experiments.api)",
        "shiv.learner (library) imports shiv (facade)",
    ]


def test_the_library_loads_nothing_of_the_application(house):
    names, _ = house
    # The facade too: ``import shiv`` loads its public names only when they are used.
    library = sorted(n for n, p in names.items() if layer_of(n, p) in ("library", "facade"))
    code = (
        "import importlib, sys\n"
        f"for name in {library!r}:\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except ModuleNotFoundError as err:\n"
        f"        if err.name not in {OPTIONAL!r}:\n"
        "            raise\n"
        "rooms = (['app'], ['experiments'])\n"
        "loaded = sorted(m for m in sys.modules if m.split('.')[1:2] in rooms)\n"
        "print(','.join(loaded))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"library modules load the application: {out.stdout}"


def test_a_cycle_is_found_and_named_also_through_a_function_level_import(tmp_path):
    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "sub" / "__init__.py").write_text("from pkg.sub.a import f\n")
    (root / "sub" / "a.py").write_text("from pkg.sub import b\n\ndef f():\n    return b\n")
    (root / "sub" / "b.py").write_text("def g():\n    from .c import h\n    return h\n")
    (root / "sub" / "c.py").write_text("import pkg.sub.a\n\ndef h():\n    return 1\n")
    (root / "lone.py").write_text("import pkg.sub.c\nimport numpy\n")
    graph = import_graph(root, "pkg")
    assert graph["pkg.sub.b"] == {"pkg.sub.c"}
    assert graph["pkg.lone"] == {"pkg.sub.c"}
    assert find_cycles(graph) == [["pkg.sub.a", "pkg.sub.b", "pkg.sub.c", "pkg.sub.a"]]
    (root / "sub" / "c.py").write_text("def h():\n    return 1\n")
    assert find_cycles(import_graph(root, "pkg")) == []
