"""Against Radiance, the reference simulator: direct light (rtrace -I -ab 0), interreflections (-ab 2),
and the inverse loop on a Radiance-rendered target."""
import numpy as np
import pytest
import torch

from torchlight.examples import scenes
from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.io.radiance import rtrace_irradiance, scene_to_rad
from torchlight.inverse.sampling import uniform_surface_points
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
    points, normals = uniform_surface_points(scene, 1600, seed=11)
    # Both simulators get the same lights, 1 mm off their surfaces (Radiance needs them off the ceiling).
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    ours = irradiance(points, normals, lights, scene=scene, samples_per_side=8, penumbra_samples_per_side=64).numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, light_lift=0.0, efficacy=1.0)  # W in, W/m² out
    lifted = points.numpy().astype(np.float64) + 1e-3 * normals.numpy()  # rtrace starts just off the surface
    theirs, penumbra = radiance_direct(rad, lifted, normals.numpy().astype(np.float64))
    bright = theirs > 0.05 * theirs.max()
    assert bright.sum() >= 1000
    rel = np.abs(ours[bright] - theirs[bright]) / theirs[bright]
    print(f"\nRadiance vs torchlight at {bright.sum()} points above 5 % of max ({penumbra[bright].sum()} in "
          f"penumbrae): mean {rel.mean():.3%}, median {np.median(rel):.3%}, max {rel.max():.3%}")
    assert rel.max() <= 0.02


# Interreflections: two ambient bounces, with settings that scripts/radiance_ambient_check.py shows
# converged for this room (finer settings change the mean difference by a few tenths of a percent).
# -u- (correlated sampling) seeds rtrace's random numbers the same way on every run; with -u+ it seeds them
# from the clock and the same target differs by ~0.6 % from run to run (measured: two runs, one process).
RTRACE_AMBIENT = ["-ab", "2", "-ad", "256", "-as", "128", "-aa", "0.15", "-ar", "64", "-lw", "1e-6",
                  "-ds", "0.01", "-dj", "0", "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-u-", "-n", "2"]


def test_room_with_interreflections_matches_radiance():
    from torchlight.io.radiance import compare_irradiance, print_comparison
    from torchlight.forward.radiosity import simulate

    built = scenes.room_with_desk()  # 6 x 4 x 3 m, two 100 W ceiling lights, a desk under them
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    sim = simulate(scene, lights, bounces=2, albedo=0.5, progress=False)
    points, normals = uniform_surface_points(scene, 1000, seed=5)
    comparison = compare_irradiance(scene, lights, sim.at(points, normals).numpy(), points.numpy(), normals.numpy(),
                                    albedo=0.5, params=RTRACE_AMBIENT)
    print()
    print_comparison(comparison, "Radiance -ab 2 vs torchlight (2 bounces, rho = 0.5)")
    bright = comparison["bright"]
    assert bright.sum() > 500
    assert comparison["relative"][bright].mean() <= 0.03


def test_partition_room_interreflections_three_ways():
    # Issue 15, item 2: the 8 x 5 x 3 m room with a free-standing partition, rho = 0.5, four 100 W ceiling
    # lights, two bounces, at surface points away from edges (10 cm from any other surface): torchlight's
    # radiosity against Radiance -ab 2, and a third estimator, a brute-force path tracer (tests/path_tracer.py),
    # that shows which of the two is biased.
    from tests import path_tracer
    from torchlight.forward.radiosity import simulate

    built = scenes.partition()
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    sim = simulate(scene, lights, bounces=2, albedo=0.5, progress=False)
    points, normals = uniform_surface_points(scene, 400, seed=3)
    p, n = points.double().numpy(), normals.double().numpy()
    room_lo, room_hi = np.zeros(3), np.array([8.0, 5.0, 3.0])
    wall_lo, wall_hi = np.array([3.0, 2.4, 0.0]), np.array([5.5, 2.6, 2.0])
    inside = (np.minimum(p - room_lo, room_hi - p) > 0.1).sum(1) >= 2  # off the shell's edges
    near_partition = ((p > wall_lo - 0.1) & (p < wall_hi + 0.1)).all(1)
    ours = sim.at(points, normals).double().numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=0.5, light_lift=0.0, efficacy=1.0)
    radiance = rtrace_irradiance(rad, p + 1e-3 * n, n, params=RTRACE_AMBIENT)
    direct = path_tracer.direct_at(scene, lights, p, n)
    bounced, error = path_tracer.indirect(scene, lights, p, n, albedo=0.5, bounces=2, paths=2048, seed=1)
    traced = direct + bounced
    keep = inside & ~near_partition & (radiance > 0.05 * radiance.max())
    assert keep.sum() >= 250

    def stats(a, b):
        rel = (a[keep] - b[keep]) / b[keep]
        return np.median(rel), np.abs(rel).mean(), np.percentile(np.abs(rel), 95)

    print(f"\npartition room, {keep.sum()} points, two bounces at rho = 0.5 (median signed, mean |d|, p95 |d|):")
    for name, a, b in (("torchlight vs Radiance", ours, radiance), ("path tracer vs Radiance", traced, radiance),
                       ("torchlight vs path tracer", ours, traced)):
        median, mean, p95 = stats(a, b)
        print(f"  {name:27s} {100 * median:+.2f} %  {100 * mean:.2f} %  {100 * p95:.2f} %")
    print(f"  path tracer's own standard error: median {100 * np.median(error[keep] / traced[keep]):.2f} %")
    median, mean, p95 = stats(ours, radiance)
    assert p95 <= 0.04 and mean <= 0.02  # the goal
    median, mean, p95 = stats(traced, radiance)
    assert abs(median) <= 0.01  # the third estimator agrees with Radiance: neither is biased by more than 1 %
    median, mean, p95 = stats(ours, traced)
    assert abs(median) <= 0.01 and p95 <= 0.04


# Two ambient bounces without an ambient cache (its interpolation reads a concave joint's indirect light
# about 6 % high), deterministic direct light. At the points below -ad 512 is within 0.3 % of -ad 4096 (median;
# p95 1.4 %, at most 1.6 %).
RTRACE_NO_CACHE = ["-ab", "2", "-aa", "0", "-ad", "512", "-as", "0", "-lw", "1e-6", "-dj", "0", "-ds", "0.001", "-dc", "1",
                   "-dt", "0", "-dr", "0", "-st", "0", "-u-", "-n", "2"]


def office_joint_points():
    """Points of the office (scenes.office) where interreflected light changes fast, 0.5 mm to 10 cm from a
    joint: the ceiling along the walls, a wall at the ceiling, the floor at the partition's foot and at the
    desks' feet; and the floor inside the desks (closed boxes). ``(points [N, 3], normals [N, 3], inside [N])``."""
    rows = []  # (point, normal, inside)
    for corner, away in (((2.0, 0.0, 3.0), (0, 1, 0)), ((6.5, 0.0, 3.0), (0, 1, 0)), ((2.0, 6.0, 3.0), (0, -1, 0)),
                         ((6.5, 6.0, 3.0), (0, -1, 0)), ((8.0, 1.5, 3.0), (-1, 0, 0)), ((8.0, 4.5, 3.0), (-1, 0, 0))):
        rows += [(np.add(corner, np.multiply(d, away)), (0, 0, -1), False) for d in (0.0005, 0.01, 0.05)]
    for x in (2.0, 6.5):  # the wall y = 0 below the ceiling (not 1 - 2 cm: the lights, 1 mm below it, graze it there)
        rows += [((x, 0.0, 3.0 - d), (0, 1, 0), False) for d in (0.0005, 0.05, 0.1)]
    for y in (1.2, 2.6):  # the partition, x 4.45 - 4.55, y 0 - 3.6, 2 m high
        rows += [((x, y, 0.0), (0, 0, 1), False) for d in (0.0005, 0.02, 0.05, 0.1) for x in (4.45 - d, 4.55 + d)]
    for x0, y0 in ((1.0, 1.0), (1.0, 4.2), (5.6, 1.0), (5.6, 4.2)):  # the desks: 1.6 x 0.8 x 0.75 m boxes
        rows += [((x0 + 0.8, y, 0.0), (0, 0, 1), False) for d in (0.0005, 0.02, 0.05) for y in (y0 - d, y0 + 0.8 + d)]
        rows += [((x0 + a, y0 + b, 0.0), (0, 0, 1), True) for a in (0.3, 1.3) for b in (0.2, 0.6)]
    points, normals, inside = (np.array([r[k] for r in rows], dtype=np.float64) for k in range(3))
    return points, normals, inside.astype(bool)


def test_interreflections_at_joints_feet_and_inside_closed_boxes_match_radiance():
    # Issue 39, item 1: where interreflected light changes fast. The patch solve held it constant over each
    # 40 cm patch: the ceiling at the walls read 34 % high, the floor at the desks' feet 25 % low, and the
    # floor inside the desks got light (all its rays start in the box, its patches straddle the foot).
    from torchlight.forward.radiosity import simulate

    built = scenes.office()
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    points, normals, inside = office_joint_points()
    sim = simulate(scene, lights, bounces=2, albedo=0.5, progress=False)
    ours = sim.at(torch.from_numpy(points).float(), torch.from_numpy(normals).float()).double().numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, lights, albedo=0.5, light_lift=0.0, efficacy=1.0)
    theirs = rtrace_irradiance(rad, points + 1e-3 * normals, normals, params=RTRACE_NO_CACHE)
    rel = np.abs(ours[~inside] - theirs[~inside]) / theirs[~inside]
    level = theirs[~inside].mean()
    print(f"\n{(~inside).sum()} points 0.5 mm - 10 cm from joints: median {np.median(rel):.2%}, p95 "
          f"{np.percentile(rel, 95):.2%}, max {rel.max():.2%}; inside the desks: torchlight at most "
          f"{ours[inside].max() / level:.2e}, Radiance {theirs[inside].max() / level:.2e} of the mean outside")
    assert np.percentile(rel, 95) <= 0.05 and np.median(rel) <= 0.02
    assert theirs[inside].max() == 0 and ours[inside].max() <= 1e-3 * level


# The office's target for the inverse loop: two bounces without an ambient cache. With one (RTRACE_AMBIENT)
# Radiance reads the indirect light high where it changes fast, at the joints most (issue 39), and a forward
# model that does not read it so explains the excess with a fifth light near the walls (at vote-point seed 0).
RTRACE_TARGET = ["-ab", "2", "-aa", "0", "-ad", "256", "-as", "0", "-lw", "1e-6", "-ds", "0.01", "-dj", "0", "-dt", "0",
                 "-dc", "1", "-dr", "0", "-st", "0", "-u-", "-n", "1"]


@pytest.fixture(scope="module")
def office_radiance_target():
    """The office's "4 lights" (100 W each) rendered by Radiance (-ab 2 without an ambient cache, rho = 0.5)
    at every other texel centre: ``(scene, truth, centre [N, 3], normal [N, 3], values [N])``."""
    truth = scenes.office_light_sets()["4 lights"]
    scene = Scene.from_mesh(scenes.office().mesh)
    rc, centre, normal = scene.texel_points()
    keep = (rc[:, 0] % 2 == 0) & (rc[:, 1] % 2 == 0)  # a 0.2 m grid
    centre, normal = centre[keep].double().numpy(), normal[keep].double().numpy()
    rad = scene_to_rad(scene.mesh.vertices, scene.mesh.faces, truth, albedo=0.5, efficacy=1.0)  # lights 1 mm off the ceiling
    values = rtrace_irradiance(rad, centre + 1e-3 * normal, normal, params=RTRACE_TARGET)
    return scene, truth, centre, normal, values


# Two seeds of the vote points (of ten measured in the issue-12 note: every one finds the four lights).
@pytest.mark.parametrize("seed", [0, 7])
def test_locate_on_radiance_target_with_interreflections(office_radiance_target, seed):
    # The inverse loop on a target rendered by Radiance (-ab 2 without an ambient cache, rho = 0.5) at every
    # other texel centre of the office (desks and a partition occlude; a close pair and a wall light),
    # standard power not given.
    from tests.matching import match
    from torchlight.forward.radiosity import simulate
    from torchlight.inverse.interreflect import locate_interreflected
    from torchlight.intent.targets import SampleTarget

    scene, truth, centre, normal, values = office_radiance_target
    target = SampleTarget(centre, normal, values)
    found = locate_interreflected(scene, target, None, albedo=0.5, bounces=2, progress=False, seed=seed)
    recall, precision, errors = match(truth, found.lights)
    chosen = found.power_choice["power"]
    # What the two simulators and the interpolation leave: the true lights scored like the found ones.
    true_sim = simulate(scene, truth, bounces=2, albedo=0.5, progress=False)
    pts = found.result.vote_points
    full = target.intent_at(pts.position, pts.normal).level  # the vote points carry the direct part
    truth_error = float((true_sim.at(pts.position, pts.normal) - full).norm() / full.norm())
    ours = true_sim.at(torch.from_numpy(centre).float(), torch.from_numpy(normal).float()).double().numpy()
    at_samples = np.linalg.norm(ours - values) / np.linalg.norm(values)
    print(f"\nforward error at the vote points: found lights {100 * min(p['error_after'] for p in found.passes):.2f} % "
          f"(best pass kept), true lights {100 * truth_error:.2f} %; true lights vs Radiance at the samples "
          f"{100 * at_samples:.2f} % RMSE")
    print(f"\nRadiance -ab 2 target, {len(values)} samples, seed {seed}: recall {recall:.0%}, precision {precision:.0%}, "
          f"median {100 * np.median(errors):.2f} cm, largest {100 * errors.max():.2f} cm, standard power chosen "
          f"{chosen:.1f} W, powers {found.lights.power.round().tolist()}, outer passes {found.passes}")
    assert recall == 1 and precision == 1
    assert abs(chosen / 100.0 - 1) <= 0.15
    # Every light found: not a poor answer (its direct part's error, 3.6 %, is within that part's own noise).
    assert found.result.poor is None, found.result.poor


def test_a_design_for_requirements_holds_under_radiance(tmp_path):
    """A design located with the default reading (all bounces at the class reflectances), exported with
    `export --radiance` and rendered by `rtrace -ab 8 -aa 0` at the requirements' calculation points:
    each requirement's achieved figure within 3 % of Radiance's, and each still met by its light."""
    import json

    from tests.photometry_files import downlight_room
    from torchlight.cli import main
    from torchlight.intent.calculation_grid import calculation_grid
    from torchlight.intent.paint import PaintSpec
    from torchlight.io.radiance import WHITE_EFFICACY

    spec = {"rules": [{"name": "floor", "select": {"facing": "up"}, "mean_min": 150, "uniformity": 0.4},
                      {"name": "ceiling", "select": {"facing": "down"}, "mean_min": 20}]}
    room = downlight_room(tmp_path, spec)
    assert main(["locate", str(room / "room.ply"), "--target", str(room / "floor.json"), "--luminaire",
                 str(room / "down.ies"), "--out", str(tmp_path / "design"), "--quiet"]) == 0
    assert main(["export", str(tmp_path / "design"), "--radiance", str(tmp_path / "design.rad")]) == 0
    scene = Scene.from_mesh(str(room / "room.ply"))
    grid = calculation_grid(scene, PaintSpec(scene, spec))
    points, normals = grid.position.double().numpy(), grid.normal.double().numpy()
    # -aa 0: no ambient cache, every point its own Monte Carlo gather of all eight bounces.
    params = ["-ab", "8", "-aa", "0", "-ad", "256", "-as", "0", "-lw", "1e-4", "-ds", "0.01", "-dj", "0", "-dt", "0",
              "-dc", "1", "-dr", "0", "-st", "0", "-u-"]
    e = WHITE_EFFICACY * rtrace_irradiance((tmp_path / "design.rad").read_text(), points + 1e-3 * normals, normals,
                                           params=params)
    area = grid.area.double().numpy()
    rows = json.loads((tmp_path / "design" / "report.json").read_text())["compliance"]
    assert len(rows) == 3
    for row in rows:
        own = (grid.region == grid.names.index(row["region"])).numpy()
        mean = float((e[own] * area[own]).sum() / area[own].sum())
        theirs = mean if row["requirement"] == "mean" else float(e[own].min()) / mean
        print(f"{row['region']} {row['requirement']}: torchlight {row['achieved']:.4g}, Radiance {theirs:.4g}")
        assert row["achieved"] == pytest.approx(theirs, rel=0.03), row
        assert row["pass"] and theirs >= row["required"]
