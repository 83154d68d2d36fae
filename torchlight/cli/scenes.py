"""``torchlight scene`` and ``torchlight scenes``: the built-in scenes."""
from __future__ import annotations

import os

from torchlight.cli.outputs import output_dir


def cmd_scene(args) -> None:
    from torchlight.examples import scenes

    builtin = scenes.get(args.name)
    with output_dir(args.out) as tmp:
        builtin.mesh.export(os.path.join(tmp, f"{builtin.name}.ply"))
        builtin.lights.to_json(os.path.join(tmp, "lights.json"))
    print(f"{builtin.name}: {builtin.description}; wrote {args.out}/{builtin.name}.ply and lights.json")


def cmd_scenes(args) -> None:
    from torchlight.examples import scenes

    for name, make in scenes.BUILTINS.items():
        print(f"{name:8s} {(make.__doc__ or '').strip().splitlines()[0]}")
