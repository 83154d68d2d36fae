"""The ``torchlight`` command.

    torchlight demo [--out DIR]              the office painted (paint, locate, report), then a round trip
    torchlight paint MESH --spec PAINT.json --out DIR   a paint spec on a mesh: samples.csv, painted.ply, target.png
    torchlight locate MESH --target TARGET --out DIR [--power LM] [--mount RULE ...] [--snap M] [--max-lights N]
                      [--texel M] [--density N] [--threshold T] [--passes N] [--midair Z|Z0:Z1:STEP] [--seed S]
                      [--device cpu|cuda] [--bounces N --albedo R|face:NAME] [--same-power]
                      [--luminaire FILE.ies|FILE.ldt]
    torchlight simulate MESH --lights LIGHTS.json --out DIR [--at POINTS.csv] [--albedo R] [--light-size M] [--bounces N]
                      [--luminaire FILE.ies|FILE.ldt]
    torchlight target MESH --target TARGET --out DIR   a target looked up on the atlas (samples.csv, target.png)
    torchlight export DIR [--gltf FILE.glb] [--radiance FILE.rad] [--mesh MESH]   a locate's lights for other tools
    torchlight scene NAME --out DIR          write a built-in scene (PLY + lights.json)
    torchlight scenes                        list the built-in scenes

``MESH`` may be ``builtin:NAME`` (``torchlight scenes`` lists them); its known lights are then used unless
``--lights`` is given. ``TARGET`` and ``--spec`` take a paint spec ``.json`` or ``builtin:NAME`` (one of
``torchlight.examples.specs.SPECS``). Bad input prints one line ``torchlight: error: ...`` and exits 2.

Units are photometric: illuminance in lx, a luminaire's flux (``--power``, ``power`` in lights.json) in
lm. The geometry is the same as for W/m² and W (``torchlight.units``): give watts and read W/m².
"""
from __future__ import annotations

import atexit
import os
import sys
import threading

from torchlight._open3d import defer_viewers
from torchlight.cli.collector import imports_frozen

__all__ = ["main", "run"]


def main(argv=None) -> int:
    """Run one command (``argv``: its arguments, ``sys.argv[1:]`` when None); returns its exit status."""
    from torchlight.cli.command import main as command  # noqa: PLC0415  (imported when a command runs)

    return command(argv)


def run() -> None:
    """The ``torchlight`` command and ``python -m torchlight``: its modules imported with the collector
    paused and then frozen (:mod:`torchlight.cli.collector`), :func:`main`, then the process ends
    without the interpreter's teardown of torch's and open3d's modules (0.55-0.9 s of every command
    here, after the outputs are written). What a normal exit does that matters still happens: the
    exit handlers run and the streams are flushed. While another non-daemon thread is running (none
    does in the commands; a caller's might) it exits normally and waits for it."""
    defer_viewers()  # open3d's web viewer (dash, plotly) runs only if something asks for it: nothing here does
    with imports_frozen():  # torch's and the commands' modules, made with the collector paused
        import torchlight.cli.command  # noqa: F401, PLC0415
    status = main()
    if any(not t.daemon and t is not threading.main_thread() for t in threading.enumerate()):
        sys.exit(status)
    atexit._run_exitfuncs()  # logging's shutdown, temporary folders' cleanup, ...
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (`| head`) or stream: nothing more can reach it
            pass
    os._exit(status)
