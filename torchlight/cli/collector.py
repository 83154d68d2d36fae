"""The command's garbage collector: paused while its modules are imported, then their objects frozen.

torch's import makes hundreds of thousands of objects the cyclic collector tracks, which live as long as
the process. With the collector paused while they are made it does not walk them again and again; then
they are frozen (``gc.freeze``: the collector's permanent generation), so that its first collections do
not walk all of them twice more. docs/design.md gives the measurement. Only the ``torchlight`` command
does this, at its start: ``import torchlight`` leaves a host's collector alone. ``TORCHLIGHT_GC=normal``
in the environment turns it off.
"""
from __future__ import annotations

import contextlib
import gc
import os

SWITCH = "TORCHLIGHT_GC"  # set to "normal": the command's collector is left as Python sets it


@contextlib.contextmanager
def imports_frozen():
    """Pause the collector for the block (the command's imports), then freeze what the process holds and
    resume it. A collector that was off stays off and nothing is frozen."""
    if os.environ.get(SWITCH, "").strip().lower() == "normal" or not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.freeze()
        gc.enable()
