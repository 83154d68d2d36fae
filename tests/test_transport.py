"""The interreflection operator for many lights at once (torchlight.forward.transport) against the
closed form of a closed box and against the radiosity solver it shares its rays with."""
from dataclasses import replace

import numpy as np
import pytest
import torch

from torchlight.examples import scenes
from torchlight.forward.radiosity import make_gather, simulate
from torchlight.forward.transport import Transport
from torchlight.inverse.lightset import standard_lights
from torchlight.scene import Scene
from torchlight.scene.lookup import texel_faces
from torchlight.scene.reflectance import CLASSES, scene_reflectance, surface_classes


def ceiling_lights(scene, places, power=1000.0):
    places = torch.tensor(places, dtype=torch.float32)
    plane = int(torch.argmin(scene.planes.normal[:, 2]))  # the ceiling faces down
    return standard_lights(scene, places, torch.full((len(places),), plane), power, 0.2)


def test_a_closed_box_reflects_rho_over_one_less_rho_of_its_direct_light():
    """In a closed box of one reflectance every ray lands: the indirect light, all bounces, carries
    ρ/(1 − ρ) of the direct light over the surfaces (area-weighted)."""
    scene = Scene.from_mesh(scenes.room().mesh)
    rho = 0.5
    transport = Transport.of(scene, make_gather(scene, rho))
    patches = transport.gather.patches
    assert float(transport.gather.rays.escaped.max()) == 0.0
    lights = ceiling_lights(scene, [[1.5, 1.0, 3.0], [4.5, 3.0, 3.0]])
    rc, centre, normal = scene.texel_points()
    direct = torch.zeros(len(patches.area), len(lights), dtype=torch.float64)
    from torchlight.forward.direct import irradiance
    direct[transport.live] = irradiance(transport.point, transport.normal, lights, scene=scene, samples_per_side=1,
                                        per_light=True, progress=False).double()
    indirect = transport.indirect_of_direct(direct)
    a = patches.area[:, None]
    ratio = (a * indirect).sum(0) / (a * direct).sum(0)
    assert ratio.tolist() == pytest.approx([rho / (1 - rho)] * 2, rel=0.03)


def test_columns_are_the_solvers_light_light_by_light():
    """Each light's column, summed, is what simulate gives all of them at once: per class of surface the
    mean of the indirect light within 3 %, the median texel within 5 %."""
    scene = Scene.from_mesh(scenes.get("office").mesh)
    albedo, _ = scene_reflectance(scene)
    gather = make_gather(scene, albedo)
    transport = Transport.of(scene, gather)
    lights = ceiling_lights(scene, [[x, y, 3.0] for x in (1.5, 4.0, 6.5) for y in (1.5, 4.5)])
    rc, centre, normal = scene.texel_points()
    columns = transport.indirect_columns(scene, lights, centre, normal)
    assert columns.shape == (len(centre), len(lights))
    mine = columns.sum(1)
    reference = simulate(scene, lights, bounces=100, albedo=albedo, gather=gather, progress=False).indirect
    reference = reference[rc[:, 0], rc[:, 1]].double()
    face, _ = texel_faces(scene)
    kind = torch.from_numpy(surface_classes(scene))[face]
    for k, name in enumerate(CLASSES):
        own = kind == k
        if bool(own.any()):
            assert float(mine[own].mean()) == pytest.approx(float(reference[own].mean()), rel=0.03), name
    lit = reference > 1.0
    assert float(((mine[lit] - reference[lit]).abs() / reference[lit]).median()) < 0.05
    # Linear: twice the power, twice the light; one light's column alone is its own simulation's.
    one = lights.subset(torch.tensor([0]))
    doubled = transport.indirect_columns(scene, replace(one, power=2 * one.power), centre, normal)
    assert np.allclose(doubled[:, 0].numpy(), 2 * columns[:, 0].numpy(), rtol=1e-6, atol=1e-9)


def test_bounced_from_the_points_side_is_the_same_light():
    """A large room's route (the operator bounced from the points' side, one column per point) gives the
    points what the lights' route gives them (the office's dense solve, and bounce by bounce): within
    the bounces' own tolerance."""
    from torchlight.forward.direct import irradiance
    from torchlight.forward.transport import TOLERANCE, _bounces

    scene = Scene.from_mesh(scenes.get("office").mesh)
    albedo, _ = scene_reflectance(scene)
    transport = Transport.of(scene, make_gather(scene, albedo))
    lights = ceiling_lights(scene, [[x, y, 3.0] for x in (1.5, 4.0, 6.5) for y in (1.5, 4.5)])
    rc, centre, normal = scene.texel_points()
    pick = torch.arange(0, len(centre), 97)
    direct = torch.zeros(len(transport.gather.patches.area), len(lights), dtype=torch.float64)
    direct[transport.live] = irradiance(transport.point, transport.normal, lights, scene=scene, samples_per_side=1,
                                        per_light=True, point_form=True, progress=False).double()
    read = transport.reader(scene, centre[pick], normal[pick])
    dense = read @ transport.indirect_of_direct(direct)
    forward = read @ _bounces(transport.reflect, direct)
    backward = transport.read_indirect(read) @ direct
    scale = float(dense.abs().max())
    assert scale > 1.0
    assert float((backward - dense).abs().max()) <= 20 * TOLERANCE * scale
    assert float((backward - forward).abs().max()) <= 20 * TOLERANCE * scale


def test_a_given_number_of_bounces_is_the_series_so_far_and_all_of_them_the_solve():
    """``bounces=k`` sums the first k terms of Gρ E + (Gρ)² E + ... (each side: from the lights' and from
    the points'), none of them 0, and ``None`` the dense solve (1 − Gρ)⁻¹ Gρ E, factored once."""
    scene = Scene.from_mesh(scenes.room().mesh)
    transport = Transport.of(scene, make_gather(scene, 0.6))
    count = transport.reflect.shape[0]
    direct = torch.rand(count, 3, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    dense = transport.reflect.to_dense()
    series, term = torch.zeros_like(direct), direct
    for k in range(1, 4):
        term = dense @ term
        series = series + term
        assert torch.allclose(transport.indirect_of_direct(direct, bounces=k), series, rtol=1e-10, atol=1e-12)
    _, points, normals = scene.texel_points()
    read = transport.reader(scene, points[:50], normals[:50])
    from_points = transport.read_indirect(read, bounces=3) @ direct
    assert torch.allclose(from_points, read @ series, rtol=1e-10, atol=1e-12)
    assert float(transport.read_indirect(read, bounces=0).abs().max()) == 0.0
    solved = torch.linalg.solve(torch.eye(count, dtype=torch.float64) - dense, dense @ direct)
    assert transport.factor() and torch.allclose(transport.indirect_of_direct(direct), solved, rtol=1e-9, atol=1e-12)
