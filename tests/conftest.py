from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING

import numpy as np
import pytest
import torch

if os.environ.get("PYTEST_XDIST_WORKER"):
    # One worker per core (README: -n 2): each runs torch on one thread, and so do the commands it starts
    # (on the 2-core CI machine the suite took 9 min so; with two threads per worker it was on course for 14).
    os.environ["OMP_NUM_THREADS"] = "1"
    torch.set_num_threads(1)

if TYPE_CHECKING:
    import trimesh

# trimesh is imported where a mesh is built, so the op tests run where only torch is installed (a GPU
# machine without the scene stack, see scripts/gpu_check.sh).


def _devices():
    return ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


@pytest.fixture(params=_devices())
def device(request):
    return torch.device(request.param)


def box_room(size=(6.0, 4.0, 3.0)) -> trimesh.Trimesh:
    """A closed box room with its corner at the origin and normals pointing in."""
    import trimesh

    room = trimesh.creation.box(size)
    room.invert()
    room.apply_translation(np.asarray(size) / 2)
    return room


def quad(corner, edge_u, edge_v, cells=1) -> trimesh.Trimesh:
    """A rectangle split into cells x cells squares; front side edge_u x edge_v."""
    from torchlight.scene.builder import MeshBuilder

    b = MeshBuilder()
    cell = np.linalg.norm(edge_u) / cells
    b.quad(corner, edge_u, edge_v, cell if cells > 1 else None)
    return b.build()


def strict_json(path):
    """The file at ``path`` parsed as strict JSON: a NaN or Infinity (which Python's json writes, and
    browsers, jq and most other parsers refuse) fails the test."""
    def refuse(name):
        pytest.fail(f"{path}: {name} is not JSON")

    with open(path, encoding="utf-8") as f:
        return json.load(f, parse_constant=refuse)
