"""Direct illumination against Radiance (rtrace -I -ab 0), the reference simulator."""
import numpy as np
import pytest

from tests.test_targets import random_surface_points
from torchlight import scenes
from torchlight.direct import irradiance
from torchlight.lights import Lights
from torchlight.radiance import rtrace_irradiance, scene_to_rad
from torchlight.scene import Scene

pytest.importorskip("pyradiance", reason="pyradiance is a test dependency: pip install -e .[test]")

# Direct light only, fine source subdivision, no thresholds that skip sources.
RTRACE_DIRECT = ["-ab", "0", "-ds", "0.005", "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-lr", "0", "-n", "2"]


def radiance_direct(rad, points, normals, *, repeats=8, penumbra_repeats=256):
    """Converged Radiance irradiance. Without jitter (``-dj 0``) Radiance samples each source partition at
    its centre, exact outside penumbrae. Inside one (found by Radiance itself: jittered repeats disagree)
    the mean of many jittered repeats converges to the visible fraction of the light."""
    exact = rtrace_irradiance(rad, points, normals, params=RTRACE_DIRECT + ["-dj", "0"])
    jittered = rtrace_irradiance(rad, np.repeat(points, repeats, 0), np.repeat(normals, repeats, 0),
                                 params=RTRACE_DIRECT + ["-dj", "1"]).reshape(-1, repeats)
    penumbra = np.ptp(jittered, axis=1) > 5e-3 * np.maximum(jittered.mean(1), 1e-12)
    fine = rtrace_irradiance(rad, np.repeat(points[penumbra], penumbra_repeats, 0),
                             np.repeat(normals[penumbra], penumbra_repeats, 0),
                             params=RTRACE_DIRECT + ["-dj", "1"]).reshape(-1, penumbra_repeats)
    exact[penumbra] = fine.mean(1)
    return exact, penumbra


def test_office_direct_matches_radiance():
    built = scenes.office()  # five lights (one on a wall), four desks and a partition wall
    scene = Scene.from_mesh(built.mesh)
    points, normals = random_surface_points(scene, 1600, seed=11)
    # Both simulators get the same lights, 1 mm off their surfaces (Radiance needs them off the ceiling).
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    ours = irradiance(points, normals, lights, scene=scene, samples_per_side=8, penumbra_samples_per_side=64).numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, light_lift=0.0)
    lifted = points.numpy().astype(np.float64) + 1e-3 * normals.numpy()  # rtrace starts just off the surface
    theirs, penumbra = radiance_direct(rad, lifted, normals.numpy().astype(np.float64))
    bright = theirs > 0.05 * theirs.max()
    assert bright.sum() >= 1000
    rel = np.abs(ours[bright] - theirs[bright]) / theirs[bright]
    print(f"\nRadiance vs torchlight at {bright.sum()} points above 5 % of max ({penumbra[bright].sum()} in "
          f"penumbrae): mean {rel.mean():.3%}, median {np.median(rel):.3%}, max {rel.max():.3%}")
    assert rel.max() <= 0.02


# Interreflections: two ambient bounces; settings measured converged for this room (mean difference
# 1.40 % with -ad 512 -as 256 -aa 0.1 -ar 128, 1.43 % with -ad 1024 -as 512 -aa 0.05 -ar 256, 1.55 % with
# these, which take about 15 s).
RTRACE_AMBIENT = ["-ab", "2", "-ad", "256", "-as", "128", "-aa", "0.15", "-ar", "64", "-lw", "1e-6",
                  "-ds", "0.01", "-dj", "0", "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-n", "2"]


def test_room_with_interreflections_matches_radiance():
    import trimesh

    from torchlight.radiosity import simulate

    built = scenes.room()  # 6 x 4 x 3 m, two 100 W ceiling lights
    desk = trimesh.creation.box((1.6, 1.0, 0.75))
    desk.apply_translation([3.0, 2.0, 0.375])  # an occluder under the lights
    scene = Scene.from_mesh(trimesh.util.concatenate([built.mesh, desk]))
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    sim = simulate(scene, lights, bounces=2, albedo=0.5, progress=False)
    points, normals = random_surface_points(scene, 1000, seed=5)
    ours = sim.at(points, normals).numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=0.5, light_lift=0.0)
    lifted = points.numpy().astype(np.float64) + 1e-3 * normals.numpy()
    theirs = rtrace_irradiance(rad, lifted, normals.numpy().astype(np.float64), params=RTRACE_AMBIENT)
    bright = theirs > 0.05 * theirs.max()
    rel = np.abs(ours - theirs) / np.maximum(theirs, 1e-12)
    # A table per surface, in the test log.
    import open3d as o3d

    face = scene.raycaster.compute_closest_points(o3d.core.Tensor(points.numpy()))["primitive_ids"].numpy()
    plane = scene.face_plane.numpy()[face.astype(np.int64)]
    print(f"\nRadiance -ab 2 vs torchlight (2 bounces, rho = 0.5), {bright.sum()} points above 5 % of max:")
    print(f"{'plane':>5} {'normal':>16} {'points':>7} {'mean |diff|':>12} {'mean E Radiance':>16} {'mean E ours':>12}")
    for p in np.unique(plane[bright]):
        m = bright & (plane == p)
        n = scene.planes.normal[p].numpy().round(2)
        print(f"{p:>5} {str(n.tolist()):>16} {m.sum():>7} {100 * rel[m].mean():>11.2f}% {theirs[m].mean():>16.3f} {ours[m].mean():>12.3f}")
    print(f"all: mean |diff| {100 * rel[bright].mean():.2f} %, median {100 * np.median(rel[bright]):.2f} %")
    assert bright.sum() > 500
    assert rel[bright].mean() <= 0.03
