"""The flux that leaves a scene, against closed forms: a light on the floor of a box open at the top sends
out the share of its flux that the opening's view factor says; a closed room keeps every lumen, and a
light that overlaps a wall sends the part behind it out. simulate's "escaped" is never negative."""
import math

import numpy as np
import pytest
import torch

from tests.photometry_files import ies_text
from torchlight.forward.escape import escaped_share
from torchlight.forward.lights import Lights
from torchlight.forward.luminaire import Luminaire
from torchlight.forward.radiosity import simulate
from torchlight.scene import Scene
from torchlight.scene.builder import ROOM_SHELL, MeshBuilder

W, D, H = 4.0, 3.0, 2.5


def corner_view_factor(a: float, b: float, c: float) -> float:
    """The view factor from a small area to a parallel a × b rectangle at distance c whose corner lies
    on its normal (Howell's catalogue, B-3)."""
    x, y = a / c, b / c
    return (x / math.sqrt(1 + x * x) * math.atan(y / math.sqrt(1 + x * x))
            + y / math.sqrt(1 + y * y) * math.atan(x / math.sqrt(1 + y * y))) / (2 * math.pi)


def room(open_top: bool) -> Scene:
    builder = MeshBuilder()
    builder.box([0, 0, 0], [W, D, H], cell=0.5, inward=True, skip=("+z",) if open_top else (), **ROOM_SHELL)
    return Scene.from_mesh(builder.build())


def up_light(luminaire=None) -> Lights:
    """A point light 1 mm over the floor's centre, facing up."""
    return Lights.create(torch.tensor([[W / 2, D / 2, 1e-3]]), torch.tensor([[0.0, 0.0, 1.0]]), torch.tensor([1000.0]),
                         0.0, luminaire=luminaire)


def test_a_lambertian_light_leaves_through_the_opening_as_its_view_factor_says():
    through = 4 * corner_view_factor(W / 2, D / 2, H)  # four corner rectangles make the opening
    share = float(escaped_share(room(open_top=True), up_light())[0])
    assert abs(share - through) <= 0.01, (share, through)


def test_a_luminaire_leaves_through_the_opening_as_its_intensity_says(tmp_path):
    # I = peak · cos γ is a Lambertian emitter's intensity: the same view factor, now sampled by intensity.
    path = tmp_path / "cosine.ies"
    path.write_text(ies_text(exponent=1.0, gamma=np.arange(0, 90.01, 2.5), lumens=1000.0, peak=1000.0 / math.pi))
    luminaire = Luminaire.from_file(str(path))
    lights = up_light(luminaire)
    through = 4 * corner_view_factor(W / 2, D / 2, H)
    share = float(escaped_share(room(open_top=True), lights)[0])
    assert abs(share - through) <= 0.015, (share, through)


@pytest.mark.parametrize("x, behind", [(W / 2, 0.0), (0.101, 0.0), (0.06, 0.04 / 0.2)])
def test_a_closed_room_keeps_its_light_but_what_a_wall_hides(x, behind):
    # A 20 cm square under the ceiling: in the middle, a hair from the wall, and 4 cm of it behind the wall
    # (rays from there leave the room). Before, simulate's quadrature of E·A over the texels read more
    # light on the surfaces than the lights emit, and "escaped" came out negative (-0.4 lm of 1,000).
    scene = room(open_top=False)
    lights = Lights.create(torch.tensor([[x, D / 2, H - 0.01]]), torch.tensor([[0.0, 0.0, -1.0]]), torch.tensor([1000.0]),
                           0.2)
    share = float(escaped_share(scene, lights)[0])
    assert abs(share - behind) <= 0.015, (share, behind)
    energy = simulate(scene, lights, bounces=0, progress=False).energy
    assert energy["escaped"] >= 0
    assert abs(energy["escaped"] - 1000.0 * behind) <= 15.0
