"""open3d where torchlight first uses it.

torchlight uses open3d's raycasting, k-d trees and tensors, never its viewers. Its modules name open3d
as :data:`o3d`, which imports it (:func:`load`) the first time one of its names is used: ``import
torchlight`` does not load its 800 MB library (about 0.35 s) for work that casts no ray, such as the op
library or a command's ``--help``. open3d is imported the normal way, viewers and all (its
``open3d.visualization`` loads dash and plotly for the web viewer: docs/design.md says what that costs),
so whoever imports open3d after torchlight gets the same module torchlight uses. Only the ``torchlight``
command, which owns its process, defers open3d's viewers (:func:`defer_viewers`).
"""
from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
import threading
import types

_IMPORTING = threading.Lock()  # held while load() imports open3d
_loaded: types.ModuleType | None = None  # open3d, once load() has imported it


def load() -> types.ModuleType:
    """open3d, imported on the first call; raises ModuleNotFoundError, saying what needs it, where it
    is not installed."""
    global _loaded
    if _loaded is None:
        with _IMPORTING:
            if _loaded is None:
                try:
                    import torch  # noqa: F401, PLC0415  (loaded first, as torchlight always has: the two share native libraries)
                    import open3d  # noqa: PLC0415
                    if type(sys.modules.get(_VIEWERS)) is _ViewersUntilUsed:
                        open3d.visualization = sys.modules[_VIEWERS]  # (its import bound none: it was there)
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


_VIEWERS = "open3d.visualization"
_RUNNING_VIEWERS = threading.RLock()  # held while the deferred viewers' code runs


class _ViewersUntilUsed(types.ModuleType):
    """``open3d.visualization`` in a process torchlight owns, until a name of it is first asked for: then
    its own code runs in this very module object, which becomes the plain module it would have been."""

    def __getattr__(self, name: str):  # only called for names not (yet) in the module
        if name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)
        with _RUNNING_VIEWERS:
            if type(self) is _ViewersUntilUsed:
                self.__class__ = types.ModuleType
                try:
                    self.__spec__.loader.exec_module(self)
                except BaseException:  # it did not run: the next import of it starts afresh
                    sys.modules.pop(_VIEWERS, None)
                    raise
        return getattr(self, name)


def defer_viewers() -> None:
    """For the ``torchlight`` command only (it owns its process; ``import torchlight`` never calls this):
    ``import open3d`` then skips running ``open3d.visualization`` (its web viewer imports dash and plotly,
    0.4 s of every command that casts a ray; torchlight never shows a viewer). The module is still the real
    one, run where first used. Does nothing where open3d is already imported or not installed."""
    if "open3d" in sys.modules or _VIEWERS in sys.modules:
        return
    package = importlib.util.find_spec("open3d")  # finds the package without running it
    if package is None or not package.submodule_search_locations:
        return
    spec = importlib.machinery.PathFinder.find_spec(_VIEWERS, list(package.submodule_search_locations))
    if spec is None or spec.loader is None:
        return
    module = importlib.util.module_from_spec(spec)
    module.__class__ = _ViewersUntilUsed
    sys.modules[_VIEWERS] = module
