"""Forward radiosity: form factors against closed forms, the furnace test, Radiance, bad input."""
import math

import numpy as np
import pytest
import torch
import trimesh

from tests.conftest import box_room, quad
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.forward.radiosity import form_factors, simulate
from torchlight.scene import Scene


def opposed_squares_closed_form(a=1.0, b=1.0, c=1.0):
    """Parallel, directly opposed rectangles a x b at distance c (Howell's catalogue, C-11)."""
    X, Y = a / c, b / c
    return (2 / (math.pi * X * Y)) * (math.log(math.sqrt((1 + X**2) * (1 + Y**2) / (1 + X**2 + Y**2)))
                                      + X * math.sqrt(1 + Y**2) * math.atan(X / math.sqrt(1 + Y**2))
                                      + Y * math.sqrt(1 + X**2) * math.atan(Y / math.sqrt(1 + X**2))
                                      - X * math.atan(X) - Y * math.atan(Y))


def perpendicular_squares_closed_form(h=1.0, w=1.0, l=1.0):
    """Perpendicular rectangles sharing an edge of length l (C-14): from w x l to h x l."""
    H, W = h / l, w / l
    a = (1 + W**2) * (1 + H**2) / (1 + W**2 + H**2)
    b = W**2 * (1 + W**2 + H**2) / ((1 + W**2) * (W**2 + H**2))
    c = H**2 * (1 + H**2 + W**2) / ((1 + H**2) * (H**2 + W**2))
    return (1 / (math.pi * W)) * (W * math.atan(1 / W) + H * math.atan(1 / H) - math.sqrt(H**2 + W**2)
                                  * math.atan(1 / math.sqrt(H**2 + W**2)) + 0.25 * math.log(a * b**(W**2) * c**(H**2)))


def test_closed_forms_themselves():
    assert opposed_squares_closed_form() == pytest.approx(0.1998, abs=1e-4)
    assert perpendicular_squares_closed_form() == pytest.approx(0.2000, abs=1e-4)


def test_form_factor_opposed_unit_squares():
    bottom = quad([0, 0, 0], [1, 0, 0], [0, 1, 0])  # facing up
    top = quad([0, 0, 1], [0, 1, 0], [1, 0, 0])  # facing down, 1 m above
    scene = Scene.from_mesh(trimesh.util.concatenate([bottom, top]), texel=0.05)
    F = form_factors(scene, rays_per_patch=4096)
    print(f"\nopposed unit squares: F01 {float(F[0, 1]):.4f}, F10 {float(F[1, 0]):.4f} (closed form 0.1998)")
    assert float(F[0, 1]) == pytest.approx(0.1998, rel=0.01)
    assert float(F[1, 0]) == pytest.approx(0.1998, rel=0.01)


def test_form_factor_perpendicular_unit_squares_sharing_an_edge():
    floor = quad([0, 0, 0], [1, 0, 0], [0, 1, 0])  # facing up
    wall = quad([0, 0, 0], [0, 1, 0], [0, 0, 1])  # the plane x = 0, facing +x
    scene = Scene.from_mesh(trimesh.util.concatenate([floor, wall]), texel=0.05)
    F = form_factors(scene, rays_per_patch=4096)
    print(f"\nperpendicular unit squares: F01 {float(F[0, 1]):.4f}, F10 {float(F[1, 0]):.4f} (closed form 0.2000)")
    assert float(F[0, 1]) == pytest.approx(0.2000, rel=0.01)
    assert float(F[1, 0]) == pytest.approx(0.2000, rel=0.01)


@pytest.mark.parametrize("rho", [0.5, 0.7])
def test_furnace(rho):
    # A closed box of uniform albedo lit by one light: all emitted power is absorbed, and the mean
    # radiosity is the geometric series rho·(1 + rho + rho² + ...)·Φ / A.
    scene = Scene.from_mesh(box_room((4, 4, 3)))
    light = Lights.create([[2.0, 2.0, 3.0]], [0, 0, -1], 100.0, 0.2)
    sim = simulate(scene, light, bounces=100, albedo=rho, tolerance=1e-6, progress=False)
    area = float(scene.mesh.face_areas.sum())
    assert sim.energy["absorbed"] == pytest.approx(100.0, rel=0.01)
    assert abs(sim.energy["escaped"]) < 0.5 and abs(sim.energy["remaining"]) < 1.0
    texel_area = scene.atlas.coverage * scene.texel**2
    mean_b = float((sim.radiosity * texel_area).sum()) / area
    expected_b = rho / (1 - rho) * 100.0 / area
    print(f"\nfurnace, rho = {rho}: absorbed {sim.energy['absorbed']:.3f} of 100 lm "
          f"({100 * abs(sim.energy['absorbed'] / 100.0 - 1):.2f} % off), mean radiosity "
          f"{100 * abs(mean_b / expected_b - 1):.2f} % off rho·Φ/((1 - rho)·A)")
    assert mean_b == pytest.approx(expected_b, rel=0.01)
    # Bounce by bounce: the k-th bounce adds about rho^k of the first.
    two = simulate(scene, light, bounces=2, albedo=rho, progress=False)
    one = simulate(scene, light, bounces=1, albedo=rho, progress=False)
    zero = simulate(scene, light, bounces=0, albedo=rho, progress=False)
    total = lambda s: float((s.irradiance * texel_area).sum())  # noqa: E731
    assert total(zero) == pytest.approx(100.0, rel=0.01)
    assert total(one) - total(zero) == pytest.approx(rho * 100.0, rel=0.02)
    assert total(two) - total(one) == pytest.approx(rho**2 * 100.0, rel=0.02)


def test_per_face_albedo():
    scene = Scene.from_mesh(box_room((4, 4, 3)))
    light = Lights.create([[2.0, 2.0, 3.0]], [0, 0, -1], 100.0, 0.2)
    floor = torch.from_numpy(scene.mesh.face_normals[:, 2] > 0.9)
    albedo = np.where(floor.numpy(), 0.0, 0.6)  # a black floor
    sim = simulate(scene, light, bounces=50, albedo=albedo, tolerance=1e-6, progress=False)
    assert sim.energy["absorbed"] == pytest.approx(100.0, rel=0.01)
    floor_plane = int(torch.nonzero(scene.planes.normal[:, 2] > 0.9)[0])
    rho = scene.atlas.plane_view(sim.albedo, floor_plane)
    assert float(rho.max()) == 0.0
    uniform = simulate(scene, light, bounces=50, albedo=0.6, tolerance=1e-6, progress=False)
    # Less light comes back to the ceiling when the floor reflects nothing.
    ceiling = int(torch.nonzero(scene.planes.normal[:, 2] < -0.9)[0])
    assert scene.atlas.plane_view(sim.irradiance, ceiling).mean() < 0.5 * scene.atlas.plane_view(uniform.irradiance, ceiling).mean()


def test_bad_input():
    scene = Scene.from_mesh(box_room())
    light = Lights.create([[2.0, 2.0, 3.0]], [0, 0, -1], 100.0, 0.2)
    for albedo, message in ((1.0, r"albedo = 1.0; expected a reflectance in \[0, 1\)"),
                            (-0.1, r"albedo = -0.1; expected a reflectance in \[0, 1\)"),
                            (np.full(5, 0.5), r"expected one reflectance per face \(12 faces\), got 5"),
                            (np.r_[np.full(11, 0.5), 1.5], r"face 11 has reflectance 1.5")):
        with pytest.raises(TorchlightError, match=message):
            simulate(scene, light, albedo=albedo)
    for bounces in (-1, 2.5):
        with pytest.raises(TorchlightError, match="expected a whole number >= 0"):
            simulate(scene, light, bounces=bounces)
