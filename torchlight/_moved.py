"""The flat module paths of torchlight 0.1 (``torchlight.locate``, ``torchlight.targets``, ...) keep
importing: each is the module of the same name in its subpackage now (``torchlight.inverse.locate``).

A meta path finder hands out the moved module itself, so ``torchlight.locate.locate`` and
``torchlight.inverse.locate.locate`` are one object and nothing is imported before it is asked for.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

MOVED = {
    **{name: f"torchlight.scene.{name}" for name in ("mesh", "planes", "atlas", "scenes")},
    "targets": "torchlight.intent.targets",
    # ``torchlight.visibility`` stays the function of the top-level API (the module is forward.visibility).
    **{name: f"torchlight.forward.{name}" for name in ("lights", "direct", "radiosity")},
    **{name: f"torchlight.inverse.{name}" for name in ("sampling", "voting", "extract", "locate", "powers",
                                                        "standard_power", "interreflect", "diagnose")},
    **{name: f"torchlight.io.{name}" for name in ("radiance", "render")},
}


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``torchlight.<old name>`` and loads it as the module it moved to."""

    def find_spec(self, fullname, path=None, target=None):
        package, _, name = fullname.partition(".")
        if package == "torchlight" and name in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return importlib.import_module(MOVED[spec.name.partition(".")[2]])

    def exec_module(self, module):
        # Already executed under its new name; the import system set __spec__ to the old name's, so put
        # its own back (reload, pickling and repr go by it).
        module.__spec__ = importlib.util.spec_from_file_location(module.__name__, module.__file__)


def install() -> None:
    if not any(isinstance(finder, MovedModules) for finder in sys.meta_path):
        sys.meta_path.append(MovedModules())
