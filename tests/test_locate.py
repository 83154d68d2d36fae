"""The inverse pipeline end to end: round trips on built-in scenes, mid-air lights, bad input."""
import numpy as np
import pytest
import torch

from tests.matching import match, pairs
from torchlight.examples import scenes
from torchlight.forward.direct import texel_irradiance
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.inverse.locate import locate
from torchlight.scene import Scene
from torchlight.forward.simulated import SimulatedTarget
from torchlight.intent.target import Target


CASES = {k: v for k, v in scenes.office_light_sets().items() if k in ("1 light", "4 lights", "8 lights")}


def round_trip(truth, midair=None, **options):
    scene = Scene.from_mesh(scenes.office().mesh)  # desks and a partition wall occlude
    for z in midair or []:
        scene.add_midair_plane(z)
    target = SimulatedTarget(scene, truth)
    result = locate(scene, target, 100.0, progress=False, **options)
    E_target = target.at_texels(scene)
    E_found = texel_irradiance(scene, result.lights)
    mask = scene.atlas.mask
    rmse = float((E_found - E_target)[mask].norm() / E_target[mask].norm())
    return result, rmse


@pytest.mark.parametrize("name", list(CASES))
def test_round_trip(name):
    truth = CASES[name]
    result, rmse = round_trip(truth)
    recall, precision, errors = match(truth, result.lights)
    print(f"\n{name}: recall {recall:.0%}, precision {precision:.0%}, median {100 * np.median(errors):.2f} cm, "
          f"RMSE {100 * rmse:.2f} %, {result.timings['total']:.1f} s")
    assert recall == 1 and precision == 1
    assert np.median(errors) <= 0.02
    assert rmse <= 0.02
    # Every found light sits on the plane it names, facing along its normal.
    planes = Scene.from_mesh(scenes.office().mesh).planes
    lights = result.lights
    off_plane = ((lights.position - planes.origin[lights.plane]) * planes.normal[lights.plane]).sum(1)
    assert off_plane.abs().max() < 1e-4 and torch.allclose(lights.normal, planes.normal[lights.plane])


@pytest.mark.parametrize("name", list(CASES))
def test_round_trip_with_the_papers_ellipses(name):
    # contour="ellipse": the paper's deformed ellipses from the vote table instead of exact iso-lines.
    truth = CASES[name]
    result, rmse = round_trip(truth, contour="ellipse")
    recall, precision, errors = match(truth, result.lights)
    print(f"\n{name}, ellipse: recall {recall:.0%}, precision {precision:.0%}, median {100 * np.median(errors):.2f} cm, "
          f"RMSE {100 * rmse:.2f} %")
    assert recall >= 0.9 and precision >= 0.9
    assert rmse <= 0.05


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_round_trip_on_the_gpu_finds_the_cpu_lights():
    truth = CASES["8 lights"]
    found = {}
    for device in ("cpu", "cuda"):
        scene = Scene.from_mesh(scenes.office().mesh, device=device)
        result = locate(scene, SimulatedTarget(scene, truth.to(device)), 100.0, progress=False)
        found[device] = result.lights.to("cpu")
        assert result.lights.position.device.type == device
    cpu, gpu = found["cpu"], found["cuda"]
    assert len(cpu) == len(gpu) == len(truth)
    d = torch.cdist(cpu.position, gpu.position).min(1).values
    assert d.max() < 0.01 and torch.allclose(cpu.power.sort().values, gpu.power.sort().values, rtol=0.01)


def test_midair_pendants():
    # Three pendants 0.7 m below the 3 m ceiling, 1.2 m apart, a mid-air plane at their height.
    truth = scenes.office_light_sets()["3 pendants"]
    result, rmse = round_trip(truth, midair=[2.3])
    recall, precision, errors = match(truth, result.lights)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02
    assert bool(result.lights.midair.all())


@pytest.mark.parametrize("seed", [0, 2])  # at seed 2 six refinement rounds once stopped 3 cm off
def test_midair_stack_finds_pendants_and_their_heights(seed):
    # Three pendants 0.7 m below a 3.2 m ceiling over a table, 1.2 m apart; a stack 2.0:3.0:0.1 finds
    # their height (paper Fig. 5): every one found, nothing else, each within 1 cm in 3D (the README's
    # figure is the largest error this prints).
    built = scenes.dining()
    scene = Scene.from_mesh(built.mesh)
    stack = scene.add_midair_stack(2.0, 3.0, 0.1)
    assert len(stack) == 11 and scene.stack_of(stack[4]) == stack and scene.stack_of(0) is None
    result = locate(scene, SimulatedTarget(scene, built.lights), 100.0, progress=False, seed=seed)
    recall, precision, errors = match(built.lights, result.lights)  # 3D distances: heights included
    print(f"\nstack 2.0:3.0:0.1: recall {recall:.0%}, precision {precision:.0%}, largest error "
          f"{100 * errors.max():.2f} cm, heights {result.lights.position[:, 2].tolist()}")
    assert recall == 1 and precision == 1 and errors.max() <= 0.01
    assert bool(result.lights.midair.all())


def test_midair_stack_on_sampled_target_reports_no_noise_lights():
    # The same room, the target given as samples at texel centres (what `simulate` writes), interpolated:
    # its few percent of interpolation error must not come back as extra dim lights.
    from torchlight.intent.targets import SampleTarget

    built = scenes.dining()
    plain = Scene.from_mesh(built.mesh)
    _, centre, normal = plain.texel_points()  # surfaces only, 10 cm apart
    target = SampleTarget(centre, normal, SimulatedTarget(plain, built.lights).at(centre, normal))
    scene = Scene.from_mesh(built.mesh)
    scene.add_midair_stack(2.0, 3.0, 0.1)
    result = locate(scene, target, 100.0, progress=False)
    recall, precision, errors = match(built.lights, result.lights)
    print(f"\nsampled target: {len(result.lights)} lights, largest error {100 * errors.max():.2f} cm, "
          f"powers {result.lights.power.tolist()}")
    assert recall == 1 and precision == 1


def test_significance_tells_lights_from_noise():
    from torchlight.inverse.refine import significance
    from torchlight.inverse.sampling import VotePoints, sample_surface

    built = scenes.dining()
    scene = Scene.from_mesh(built.mesh)
    position, normal, plane, area = sample_surface(scene, density=20, seed=0)
    exact = SimulatedTarget(scene, built.lights).at(position, normal)
    noise = 0.03 * exact * torch.randn(len(exact), generator=torch.Generator().manual_seed(0))
    points = VotePoints(position, normal, plane, exact + noise, area)
    ghost = Lights.create([[1.0, 4.0, 3.2 - 1e-3]], [0, 0, -1], 3.0, 0.2)  # 3 W in a corner of the ceiling
    lights = Lights(torch.cat([built.lights.position, ghost.position]), torch.cat([built.lights.normal, ghost.normal]),
                    torch.cat([built.lights.power, ghost.power]), torch.cat([built.lights.size, ghost.size]))
    ratio, share = significance(scene, points, lights)
    print(f"\nsignificance of 3 pendants and a 3 W ghost under 3 % noise: {ratio.tolist()}, shares {share.tolist()}")
    assert bool((ratio[:3] > 3).all()) and float(ratio[3]) < 3
    assert bool((share[:3] > 0.2).all()) and float(share[3]) < 0.2


def test_focus_of_one_pendant_is_at_its_height():
    # One pendant between two slices: the volume's strongest 3D peak, with the parabola across slices,
    # sits at its height; the end slices hold no peaks (focus there cannot be told).
    from torchlight.inverse.extract import find_peaks, smooth_votes
    from torchlight.inverse.sampling import sample_surface
    from torchlight.inverse.voting import cast_votes

    scene = Scene.from_mesh(scenes.dining().mesh)
    stack = scene.add_midair_stack(2.0, 3.0, 0.1)
    truth = Lights.create([[3.0, 2.5, 2.43]], [0, 0, -1], 100.0, 0.2)
    position, normal, plane, _ = sample_surface(scene, density=20, seed=0)
    E = SimulatedTarget(scene, truth).at(position, normal)
    lit = E > 1e-3 * E.max()
    votes, _ = cast_votes(scene, position[lit], normal[lit], plane[lit], E[lit], power=100.0, progress=False)
    smoothed = smooth_votes(votes, scene.atlas.mask)
    peaks = find_peaks(scene, smoothed, threshold=0.0)
    atlas = scene.atlas
    counts = [float(smoothed[atlas.offset[p, 0]:atlas.offset[p, 0] + atlas.shape[p, 0],
                             atlas.offset[p, 1]:atlas.offset[p, 1] + atlas.shape[p, 1]].max()) for p in stack]
    print("\nstrongest smoothed count per slice, 2.0 to 3.0 m: " + ", ".join(f"{c:.0f}" for c in counts)
          + f"; peak at {float(peaks.position[0, 2]):.3f} m")
    assert int(peaks.plane[0]) in stack[1:-1]
    assert not any(int(p) in (stack[0], stack[-1]) for p in peaks.plane)
    assert abs(float(peaks.position[0, 2]) - 2.43) < 0.05
    assert float((peaks.position[0, :2] - truth.position[0, :2]).norm()) < 0.1


def test_midair_stack_bad_input():
    scene = Scene.from_mesh(scenes.dining().mesh)
    for args, message in (((3.0, 2.0, 0.1), "expected BOTTOM < TOP and STEP > 0"), ((2.0, 3.0, 0.0), "STEP > 0"),
                          ((2.0, 3.5, 0.1), "reaches outside the scene"), ((2.0, 2.05, 0.1), "1 planes; expected 2")):
        with pytest.raises(TorchlightError, match=message):
            scene.add_midair_stack(*args)


def test_later_passes_refit_only_the_lights_near_what_changed(monkeypatch):
    # On a target made by known lights a pass re-fits only the lights within a candidate's reach of what
    # the pass before changed (the second pass: all of them). Refitting every light each pass, in the
    # same test, finds the same lights to a tenth of a millimetre and 0.1 % of their powers.
    import math

    from torchlight.inverse import residual

    scene = Scene.from_mesh(scenes.office().mesh)
    truth = scenes.office_light_sets()["6 mixed powers"]
    target = SimulatedTarget(scene, truth)
    refit = residual.ResidualVoting.refit

    def run(around):
        calls = []
        monkeypatch.setattr(residual, "REFIT_AROUND", around)
        monkeypatch.setattr(residual.ResidualVoting, "refit", lambda self, k: (calls.append(k), refit(self, k))[1])
        return locate(scene, target, 100.0, progress=False, seed=0), len(calls)

    near, fewer = run(residual.REFIT_AROUND)
    every, all_of_them = run(math.inf)
    assert len(near.passes) >= 3 and fewer < all_of_them
    recall, precision, _ = match(truth, near.lights)
    assert recall == 1 and precision == 1
    assert len(near.lights) == len(every.lights)
    rows, cols, distance = pairs(near.lights.position, every.lights.position)
    assert float(distance.max()) < 1e-4
    ratio = near.lights.power[rows] / every.lights.power[cols]
    assert float((ratio - 1).abs().max()) < 1e-3


def test_single_pass_is_available_and_residual_voting_beats_it():
    truth = CASES["4 lights"]
    single, _ = round_trip(truth, passes=1, refine=False)
    residual, _ = round_trip(truth)
    assert single.stats["passes"] == 1 and len(single.lights) >= 1
    assert residual.forward_error < single.forward_error


def test_result_reports_stages_and_counts():
    result, _ = round_trip(CASES["1 light"])
    for stage in ("sampling", "target lookup", "culling + contour raster", "visibility", "accumulation", "extraction",
                  "residual passes", "refinement", "total"):
        assert stage in result.timings and result.timings[stage] >= 0
    assert result.stats["rays"] == result.stats["candidates"] > 0
    stages = sum(v for k, v in result.timings.items() if k != "total")
    assert stages == pytest.approx(result.timings["total"], rel=0.05)  # the stages add up
    assert 0 < result.stats["first_pass_seconds"] < result.timings["total"]
    assert result.votes.shape == Scene.from_mesh(scenes.office().mesh).atlas.size
    assert result.lights.votes is not None and result.lights.plane is not None


class Dark(Target):
    def at(self, points, normals):
        return torch.zeros(points.shape[0])


def test_bad_input():
    scene = Scene.from_mesh(scenes.room().mesh)
    target = SimulatedTarget(scene, scenes.room().lights)
    for power in (0.0, -5.0, float("nan")):
        with pytest.raises(TorchlightError, match="power must be a positive number"):
            locate(scene, target, power)
    with pytest.raises(TorchlightError, match="target is dark everywhere"):
        locate(scene, Dark(), 100.0)
    with pytest.raises(TorchlightError, match="passes must be a positive integer"):
        locate(scene, target, 100.0, passes=0)
    with pytest.raises(TorchlightError, match="outside the scene"):
        scene.add_midair_plane(3.5)


def _pendant_row():
    """Four pendants 1.2-1.3 m apart at 2.1 m over a long table, a stack from 1.6 to 2.8 m: some seeds of
    the vote points accept three lights 1.65 m apart (or a pendant at the stack's end) and refine them
    into a local minimum."""
    from torchlight.scene.builder import ROOM_SHELL, MeshBuilder

    b = MeshBuilder()
    b.box([0, 0, 0], [7.0, 5.0, 3.0], cell=0.5, inward=True, **ROOM_SHELL)
    b.box([1.2, 2.0, 0], [5.8, 3.0, 0.75], cell=0.5, skip=("-z",), part="table", sides={"+z": "table top"})
    truth = Lights.create([[x, 2.5, 2.1] for x in (1.6, 2.9, 4.1, 5.4)], [0.0, 0.0, -1.0], 100.0, 0.2)
    return b.build(), truth


@pytest.mark.parametrize("seed", [1, 8])
def test_pendants_closer_than_the_passes_separation_are_all_found(seed):
    """Seed 1 of the vote points accepts three lights 1.65 m apart between the four pendants (the passes'
    1.5 m separation), seed 8 one pendant at the stack's bottom (1.6 m): both refine into a local
    minimum at 5-6 % and 5 %. The exchange of one light for a dense grid's best place (added, or a light
    moved there) leaves it: all four within 5 cm, nothing else."""
    mesh, truth = _pendant_row()
    scene = Scene.from_mesh(mesh)
    scene.add_midair_stack(1.6, 2.8, 0.1)
    result = locate(scene, SimulatedTarget(scene, truth), 100.0, seed=seed, progress=False)
    recall, precision, _ = match(truth, result.lights, radius=0.05)
    assert recall == 1 and precision == 1, (seed, result.forward_error, result.lights.position)
    assert result.exchange is not None and result.exchange.steps  # what found them
    assert result.forward_error < 0.01 and result.poor is None


@pytest.mark.parametrize("mount", ["default", "walls"])
def test_a_run_that_cannot_explain_its_target_says_so(mount):
    """The run's verdict agrees with the truth: the pendants found (seed 3, the default mount) it does
    not call poor; on walls only no light set makes the pendants' light, and the run says so."""
    mesh, truth = _pendant_row()
    scene = Scene.from_mesh(mesh)
    scene.add_midair_stack(1.6, 2.8, 0.1)
    options = {} if mount == "default" else {"mounts": (mount,)}
    result = locate(scene, SimulatedTarget(scene, truth), 100.0, seed=3, progress=False, **options)
    recall, precision, _ = match(truth, result.lights, radius=0.05)
    found_all = recall == 1 and precision == 1
    assert found_all == (mount == "default"), (mount, result.forward_error, result.lights.position)
    assert (result.poor is None) == found_all, (mount, result.forward_error, result.lights.position)
    if not found_all:
        assert "explain this target" in result.poor and result.forward_error > 0.02
