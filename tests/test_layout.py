"""The package's layers: every import inside torchlight (at module level and inside functions) goes down
the layer order or stays in its layer, and no modules import each other in a circle.

Each ``.py`` under ``torchlight/`` is parsed with :mod:`ast`; ``import a.b``, ``from a import b`` (the
module ``a.b`` where it is one, else ``a``) and relative imports are resolved to the torchlight module they
load. A package's ``__init__`` imported on the way to one of its modules is not counted: only what an
import statement names.
"""
import ast
import pathlib
import sys

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "torchlight"

# Lowest first: a module may import its own layer and those above it in this dict, never one below.
# Each layer: what it holds (docs/design.md shows this table, through docs/hooks/generated.py) and its
# modules, named relative to ``torchlight`` ("" is the package itself); each module in exactly one layer.
LAYERS = {
    "base": ("What every layer uses: errors, units, progress and thread pools, memory checks, fingerprints, "
             "open3d loaded where first used, luminaire files, and the C++ op library (its wrappers `ops`, the "
             "ellipse model `contour` and the pure-torch `reference`).",
             ["_C", "errors", "units", "progress", "threads", "memory", "fingerprint", "_open3d", "ops", "contour",
              "reference", "photometry", "photometry.distribution", "photometry.ies", "photometry.ldt"]),
    "scene": ("The room's model: a mesh as read, its planes, the texel atlas, mid-air planes, the occluders, "
              "and where a surface point lies (its plane, its face, its texel). Knows nothing of light.",
              ["scene", "scene.scene", "scene.polygons", "scene.mesh", "scene.ply", "scene.rows", "scene.planes", "scene.orient",
               "scene.atlas", "scene.builder", "scene.lookup", "scene.reflectance"]),
    "intent": ("What the designer wants on the surfaces: the Intent, targets from values, samples files and "
               "paint specs, the target a command line names (the example specs among them), the report of "
               "how light meets it, the maintenance factor. No light transport: a target made by lights is the "
               "forward model's.",
               ["intent", "intent.intent", "intent.target", "intent.samples", "intent.targets", "intent.paint",
                "intent.load", "intent.grid", "intent.requirements", "intent.calculation_grid", "intent.report", "intent.maintenance",
                "examples", "examples.specs"]),
    "forward": ("Light transport: lights, luminaires and the products they are, visibility, direct light, "
                "radiosity; a simulation of known lights is a target (`Simulation`, `SimulatedTarget`), so "
                "intents are below.",
                ["forward", "forward.visibility", "forward.luminaire", "forward.lights", "forward.walls",
                 "forward.direct", "forward.hemisphere", "forward.escape", "forward.final_gather",
                 "forward.radiosity", "forward.transport", "forward.simulated", "forward.product", "forward.glare"]),
    "examples": ("The built-in scenes, each with the known lights that light it.", ["examples.scenes"]),
    "inverse": ("Where lights must go: vote points, votes, peaks, refinement, completion, powers, the power "
                "sweep, interreflections in the loop, diagnosis. Writes no file and draws no picture.",
                ["inverse", "inverse.sampling", "inverse.voting", "inverse.extract", "inverse.powers",
                 "inverse.lightset", "inverse.baseline", "inverse.mounts", "inverse.refine", "inverse.residual",
                 "inverse.snap", "inverse.array", "inverse.complete", "inverse.exchange", "inverse.params",
                 "inverse.problem", "inverse.run", "inverse.standard_power", "inverse.locate", "inverse.interreflect",
                 "inverse.design", "inverse.mixing", "inverse.diagnose"]),
    "io": ("The edges: pictures, Radiance and glTF exports, strict JSON files.",
           ["io", "io.render", "io.plan", "io.radiance", "io.gltf", "io.json_file"]),
    "studio": ("The browser studio: its state, requests and routes, the server.",
               ["studio", "studio.jobs", "studio.messages", "studio.painted", "studio.workspace", "studio.state",
                "studio.requests", "studio.scene_routes", "studio.locate_routes", "studio.design", "studio.design_routes",
                "studio.columns", "studio.total_light",
                "studio.file_routes",
                "studio.server"]),
    "entry": ("Entry points: the command, a module per subcommand (`studio` starts the server), `python -m "
              "torchlight` and the package's public names.",
              ["cli", "cli.__main__", "cli.collector", "cli.command", "cli.arguments", "cli.outputs", "cli.parser",
               "cli.demo", "cli.diagnose", "cli.export", "cli.locate", "cli.paint", "cli.scenes", "cli.simulate",
               "cli.studio", "__main__", ""]),
}
EXTENSIONS = {"torchlight._C"}  # compiled: no .py to parse, but a module that is imported

RANK = {("torchlight." + m).rstrip("."): k for k, (_, names) in enumerate(LAYERS.values()) for m in names}
LAYER_OF = {("torchlight." + m).rstrip("."): layer for layer, (_, names) in LAYERS.items() for m in names}


def _modules() -> dict[str, pathlib.Path]:
    """Every module of the package by its dotted name: ``[name] -> path``."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The torchlight module an import of ``name`` loads (the longest prefix that is a module), or None."""
    while name:
        if name in MODULES or name in EXTENSIONS:
            return name
        name = name.rpartition(".")[0]
    return None


def imports_of(module: str) -> list[tuple[str, int]]:
    """``(torchlight module, line)`` of every import in ``module``'s source, at any depth."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # from . import x, from ..a import b
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            # ``from a import b`` loads the module a.b where b is one, else a (b is a name in it).
            names = [f"{base}.{alias.name}" if _resolve(f"{base}.{alias.name}") == f"{base}.{alias.name}" else base
                     for alias in node.names]
        else:
            continue
        for name in names:
            target = _resolve(name) if name.split(".")[0] == "torchlight" else None
            if target is not None and target != module:
                out.append((target, node.lineno))
    return out


GRAPH = {module: imports_of(module) for module in MODULES}


def _where(module: str, line: int) -> str:
    return f"{MODULES[module].relative_to(PACKAGE.parent)}:{line}"


def test_every_module_is_in_exactly_one_layer():
    listed = [("torchlight." + m).rstrip(".") for _, names in LAYERS.values() for m in names]
    twice = sorted({m for m in listed if listed.count(m) > 1})
    unplaced = sorted(m for m in MODULES if m not in RANK)
    gone = sorted(m for m in RANK if m not in MODULES and m not in EXTENSIONS)
    assert not twice, f"in more than one layer: {twice}"
    assert not unplaced, f"modules the layer map does not place (add each to its layer): {unplaced}"
    assert not gone, f"the layer map names modules that do not exist: {gone}"


def find_circles(graph: dict[str, list[tuple[str, int]]]) -> list[list[str]]:
    """One circle of imports ``[a, b, ..., a]`` through each strongly connected group of modules (Tarjan)."""
    index, low, stack, on_stack, groups = {}, {}, [], set(), []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(graph[root]))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, edges = work[-1]
            for target, _ in edges:
                if target not in graph:
                    continue
                if target not in index:
                    index[target] = low[target] = len(index)
                    stack.append(target)
                    on_stack.add(target)
                    work.append((target, iter(graph[target])))
                    break
                if target in on_stack:
                    low[node] = min(low[node], index[target])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    group = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        group.add(member)
                        if member == node:
                            break
                    if len(group) > 1:
                        groups.append(group)
    circles = []
    for group in groups:  # the shortest way back to the group's first member, by breadth-first search
        start = min(group)
        came = {start: None}
        queue = [start]
        while queue:
            node = queue.pop(0)
            for target, _ in graph[node]:
                if target == start:
                    path = [node]
                    while came[path[-1]] is not None:
                        path.append(came[path[-1]])
                    circles.append([start, *reversed(path[:-1]), start] if len(path) > 1 else [start, node, start])
                    queue = []
                    break
                if target in group and target not in came:
                    came[target] = node
                    queue.append(target)
    return circles


def _describe(circle: list[str], graph) -> str:
    """Where each module of ``circle`` imports the next: ``file:line``, one per step."""
    return ", ".join(_where(a, min(line for target, line in graph[a] if target == b)) for a, b in zip(circle, circle[1:]))


def test_no_module_imports_itself_through_others():
    circles = find_circles(GRAPH)
    assert not circles, "import circles:\n" + "\n".join(f"  {' -> '.join(c)} ({_describe(c, GRAPH)})" for c in circles)


def test_imports_go_down_the_layers():
    against = []
    for module, imports in GRAPH.items():
        for target, line in imports:
            if module in RANK and target in RANK and RANK[target] > RANK[module]:
                against.append(f"{_where(module, line)}: {module} ({LAYER_OF[module]}) imports {target} "
                               f"({LAYER_OF[target]})")
    assert not against, "imports against the layer order " + " < ".join(LAYERS) + ":\n  " + "\n  ".join(against)


def test_the_layer_test_sees_circles_upward_imports_and_every_import_form(tmp_path, monkeypatch):
    """The checks above fail where they should, on a small package whose modules import each other in a
    circle (inside a function, relatively, ``import a.b``) and against its layers (``from a import b``)."""
    package = tmp_path / "torchlight"
    (package / "low").mkdir(parents=True)
    for name, text in {"__init__.py": "", "low/__init__.py": "",
                       "low/a.py": "def f():\n    from ..high import b  # noqa\n",
                       "high.py": "import torchlight.mid\nb = 1\n",
                       "mid.py": "import os\nfrom .low import a\n",
                       "top.py": "from torchlight import mid, errors\n"}.items():
        (package / name).write_text(text)
    module = sys.modules[__name__]
    monkeypatch.setattr(module, "PACKAGE", package)
    monkeypatch.setattr(module, "MODULES", _modules())
    graph = {m: imports_of(m) for m in module.MODULES}
    assert graph["torchlight.low.a"] == [("torchlight.high", 2)]
    assert graph["torchlight.high"] == [("torchlight.mid", 1)]
    assert graph["torchlight.mid"] == [("torchlight.low.a", 2)]
    assert graph["torchlight.top"] == [("torchlight.mid", 1), ("torchlight", 1)]  # errors: a name of the package
    assert find_circles(graph) == [["torchlight.high", "torchlight.mid", "torchlight.low.a", "torchlight.high"]]
    monkeypatch.setattr(module, "GRAPH", graph)
    monkeypatch.setattr(module, "RANK", {"torchlight": 3, "torchlight.low": 0, "torchlight.low.a": 0,
                                         "torchlight.top": 0, "torchlight.mid": 1, "torchlight.high": 2})
    monkeypatch.setattr(module, "LAYER_OF", dict.fromkeys(module.RANK, "x"))
    with pytest.raises(AssertionError) as against:
        test_imports_go_down_the_layers()
    lines = [line.strip().split(":")[0:2] for line in str(against.value).splitlines()[1:4]]
    assert lines == [["torchlight/low/a.py", "2"], ["torchlight/top.py", "1"], ["torchlight/top.py", "1"]]
    with pytest.raises(AssertionError, match="torchlight.high -> torchlight.mid -> torchlight.low.a -> torchlight.high"):
        test_no_module_imports_itself_through_others()


def test_public_api():
    import torchlight
    from torchlight.forward.direct import visibility

    assert torchlight.visibility is visibility  # the function, not the module forward.visibility
    for name in torchlight.__all__:
        assert getattr(torchlight, name) is not None
