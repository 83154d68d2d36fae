"""The package layout: subpackages in data-flow order, and the 0.1 flat module paths still importing."""
import ast
import importlib
import pathlib

import pytest

import torchlight
from torchlight._moved import MOVED

PACKAGE = pathlib.Path(torchlight.__file__).parent


@pytest.mark.parametrize("old", sorted(MOVED))
def test_flat_paths_import_the_moved_modules(old):
    module = importlib.import_module(f"torchlight.{old}")
    assert module is importlib.import_module(MOVED[old])
    assert module.__name__ == MOVED[old] and module.__spec__.name == MOVED[old]


def test_public_api():
    from torchlight.forward.direct import visibility

    assert torchlight.visibility is visibility  # the function, not the module forward.visibility
    for name in torchlight.__all__:
        assert getattr(torchlight, name) is not None


def _imports(path: pathlib.Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


def test_data_flow():
    """forward never imports inverse; only the CLI (and later the studio) imports io."""
    for path in PACKAGE.rglob("*.py"):
        imported = _imports(path)
        package = path.relative_to(PACKAGE).parts[0]
        if package == "forward":
            assert not any(m.startswith("torchlight.inverse") for m in imported), path
        if package not in ("io", "cli.py", "studio"):
            writers = {m for m in imported if m.startswith("torchlight.io")}
            allowed = {"torchlight.io.render"} if package == "inverse" else set()  # diagnose draws its figure
            assert writers <= allowed, (path, writers)
