"""open3d where torchlight first uses it, and without its viewers.

torchlight uses open3d's raycasting, k-d trees and tensors, never its viewers. Its modules name open3d
as :data:`o3d`, which imports it (:func:`load`) the first time one of its names is used: ``import
torchlight`` does not load its 800 MB library (about 0.35 s) for work that casts no ray, such as the op
library or a command's ``--help``.

``import open3d`` also imports ``open3d.visualization``, which loads dash and plotly for its web viewer:
about 0.3 s more. :func:`defer_viewers` puts a stand-in for that subpackage in ``sys.modules`` before
open3d is first imported; the stand-in runs the real subpackage, in place, the first time any of its
names is used, so ``open3d.visualization.draw_geometries`` and ``import open3d.visualization.gui`` work
as before for whoever asks.
"""
from __future__ import annotations

import importlib.util
import os
import sys
import threading
import types

SUBPACKAGE = "open3d.visualization"


_LOADING = threading.RLock()  # held while the stand-in runs the real viewers' subpackage
_IMPORTING = threading.Lock()  # held while load() imports open3d
_loaded: types.ModuleType | None = None  # open3d, once load() has imported it


def load() -> types.ModuleType:
    """open3d, imported on the first call (its viewers deferred, :func:`defer_viewers`); raises
    ModuleNotFoundError, saying what needs it, where it is not installed."""
    global _loaded
    if _loaded is None:
        with _IMPORTING:  # one thread installs the stand-in and imports
            if _loaded is None:
                try:
                    defer_viewers()
                    import open3d  # noqa: PLC0415
                except ModuleNotFoundError as missing:
                    if missing.name != "open3d":
                        raise
                    raise ModuleNotFoundError(f"torchlight's scenes need open3d (raycasting, neighbour search): "
                                              f"open3d is not installed ({missing})", name="open3d") from None
                _loaded = open3d
    return _loaded


class _Open3d:
    """``open3d`` for torchlight's modules: each name is looked up on the module :func:`load` gives."""

    def __getattr__(self, name: str):
        if name.startswith("__") and name.endswith("__"):  # copy, pickle and the like probe these: not open3d's
            raise AttributeError(name)
        return getattr(load(), name)

    def __repr__(self) -> str:
        return f"<open3d, {'loaded' if _loaded is not None else 'loaded when first used'} (torchlight._open3d)>"


o3d = _Open3d()


class _Deferred(types.ModuleType):
    """``open3d.visualization`` until one of its names is asked for."""

    def __getattr__(self, name: str):
        # The import system's probes load nothing; ``from open3d.visualization import *`` asks for __all__.
        if name != "__all__" and name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)
        with _LOADING:  # one thread runs the real module; the others wait for it
            if self.__dict__.get("_running"):  # the module's own code asks for a name it has not defined yet
                raise AttributeError(name)
            if type(self) is _Deferred:
                self.__dict__["_running"] = True
                try:
                    self.__spec__.loader.exec_module(self)  # the real subpackage, run in this module
                finally:
                    del self.__dict__["_running"]
                    self.__class__ = types.ModuleType  # from now on a plain module
        return getattr(self, name)


def defer_viewers() -> None:
    """Install the stand-in, then import open3d. Does nothing if open3d is already imported or missing,
    or inside a Jupyter kernel (open3d's own start-up uses its web viewer there)."""
    if "open3d" in sys.modules or SUBPACKAGE in sys.modules or "ipykernel" in sys.modules:
        return
    try:
        found = importlib.util.find_spec("open3d")
    except (ImportError, ValueError):
        return
    if found is None or not found.submodule_search_locations:
        return
    folder = os.path.join(next(iter(found.submodule_search_locations)), "visualization")
    spec = importlib.util.spec_from_file_location(SUBPACKAGE, os.path.join(folder, "__init__.py"),
                                                  submodule_search_locations=[folder])
    if spec is None or spec.loader is None or not os.path.isfile(spec.origin):
        return
    stand_in = _Deferred(SUBPACKAGE)
    stand_in.__spec__, stand_in.__loader__, stand_in.__file__ = spec, spec.loader, spec.origin
    stand_in.__path__, stand_in.__package__ = [folder], SUBPACKAGE
    sys.modules[SUBPACKAGE] = stand_in
    try:
        import torch  # noqa: F401, PLC0415  (loaded first, as torchlight always has: the two share native libraries)
        import open3d  # noqa: PLC0415
    except BaseException:
        if sys.modules.get(SUBPACKAGE) is stand_in:
            del sys.modules[SUBPACKAGE]
        raise
    # A submodule found in sys.modules is not bound on its parent by the import system.
    open3d.visualization = sys.modules[SUBPACKAGE]
