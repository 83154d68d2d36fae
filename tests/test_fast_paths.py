"""The shortcuts taken for speed give the plain computation's answers: the forward model's geometry by
matrix products, receivers no light reaches skipped, the calculation-grid parser, the results kept
between calls, the candidate lights traced pair by pair, the nearest-rim search, the reach searched near each receiver and the
mount's projection looking near each light first, the report's three panels traced once, the surface
plane of a point told from the planes facing its way, the completion's ranking of grid places; and the power
sweep's start in a building of many rooms."""
import numpy as np
import open3d.core as o3c
import pytest
import torch
from PIL import Image

from tests.matching import match
from torchlight import ops
from torchlight.forward import direct
from torchlight.forward.direct import irradiance, light_sample_points, transfer
from torchlight.forward.lights import Lights
from torchlight.intent.intent import Intent
from torchlight.intent.report import make_report
from torchlight.forward.simulated import SimulatedTarget
from torchlight.intent.samples import _EMPTY_CELL, _may_have_empty_cells, _parse_cells, _parse_columns, read_points_csv
from torchlight.inverse.problem import prepare
from torchlight.inverse.params import LocateParams
from torchlight.inverse.mounts import Region, nearest_distance
from torchlight.inverse.residual import ResidualVoting
from torchlight.inverse.standard_power import choose_power, power_needed
from torchlight.io import render
from torchlight.examples import scenes
from torchlight.scene import Scene


@pytest.fixture(scope="module")
def office():
    built = scenes.office()
    return Scene.from_mesh(built.mesh), built.lights


def random_receivers(scene, count: int, seed: int):
    """Points inside the office's box with random unit normals."""
    g = torch.Generator().manual_seed(seed)
    lo, hi = (torch.as_tensor(b, dtype=torch.float32) for b in scene.bounds)
    points = lo + (hi - lo) * torch.rand(count, 3, generator=g)
    normals = torch.nn.functional.normalize(torch.randn(count, 3, generator=g), dim=1)
    return points, normals


@pytest.mark.parametrize("seed", range(3))
def test_shared_geometry_is_the_difference_vectors_geometry(office, seed):
    scene, lights = office
    points, normals = random_receivers(scene, 500, seed)
    samples, _ = light_sample_points(lights, 3)
    fast = direct._geometry(points, normals, samples, lights.normal)
    # The general path (every receiver its own copy of the nodes) forms d = q - p explicitly.
    plain = direct._geometry(points, normals, samples[None].expand(len(points), -1, -1, -1), lights.normal)
    for a, b in zip(fast, plain):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("seed", range(3))
def test_receivers_no_light_reaches_are_skipped_exactly(office, monkeypatch, seed):
    scene, lights = office
    points, normals = random_receivers(scene, 3000, seed)
    fast = irradiance(points, normals, lights, scene=scene, per_light=True)
    # Every receiver-light pair traced, even those no node of the light can reach.
    monkeypatch.setattr(direct, "_facing", lambda p, n, l: torch.ones((len(p), len(l)), dtype=torch.bool))
    plain = irradiance(points, normals, lights, scene=scene, per_light=True)
    torch.testing.assert_close(fast, plain, rtol=0, atol=0)
    assert int((plain == 0).all(1).sum()) > 100  # the test has receivers that get nothing


ROWS = """x,y,z,nx,ny,nz,E,E_min,note,weight
0,0,0,0,0,1,10,,a,
1.5,2,0.25,0,0,1,,5,b,2
-3e-1,1,2,1,0,0,nan,,c,0.5
2,2,2,0,1,0,7.25,1,d,
"""


@pytest.mark.parametrize("width", [None, 10])  # numpy's parser, and the one-pass reader of plain rows
@pytest.mark.parametrize("ending", ["\n", "\r\n"])
def test_grid_parser_reads_as_the_cell_by_cell_reader(tmp_path, ending, width):
    header, body = ROWS.split("\n", 1)
    names = [h.strip() for h in header.split(",")]
    columns = [c for c in ("x", "y", "z", "nx", "ny", "nz", "E", "E_min", "E_max", "weight") if c in names]
    index = [names.index(c) for c in columns]
    body = body.replace("\n", ending)
    fast = _parse_columns(body, index, width)
    plain = _parse_cells("grid.csv", body, columns, index, {"E", "E_min", "E_max", "weight"})
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(plain))
    np.testing.assert_array_equal(np.nan_to_num(fast, nan=-1), np.nan_to_num(plain, nan=-1))
    path = tmp_path / "grid.csv"
    path.write_bytes((header + ending + body).encode())
    read = read_points_csv(str(path))
    assert read["irradiance"][0] == 10 and np.isnan(read["irradiance"][1]) and read["weight"][1] == 2
    assert read["irradiance_min"][1] == 5 and np.isnan(read["irradiance_min"][0])


@pytest.mark.parametrize("seed", range(3))
def test_the_empty_cell_precheck_misses_no_empty_cell(seed):
    # Cells of numbers, blanks and tabs, empty cells, CRLF and LF endings: wherever the regular
    # expression finds an empty cell, the precheck says there may be one.
    rng = np.random.default_rng(seed)
    pieces = ["1", "2.5", "-3e-1", "", " ", "\t", " 4 ", "\t5"]
    said = 0
    for _ in range(2000):
        rows = [",".join(rng.choice(pieces, rng.integers(1, 5))) for _ in range(rng.integers(1, 4))]
        body = rng.choice(["\n", "\r\n"]).join(rows) + rng.choice(["", "\n", "\r\n"])
        found = _EMPTY_CELL.search(body) is not None
        assert _may_have_empty_cells(body) or not found, repr(body)
        said += found
    assert said > 100  # the bodies had empty cells to find
    assert not _may_have_empty_cells("0,0,0,0,0,1,10\r\n1, 2 ,3,\t0,0,1,7.25\n")


@pytest.mark.parametrize("seed", range(3))
def test_one_pass_grid_reader_gives_numpys_doubles_or_says_it_cannot(seed):
    # Plain rows of numbers in many spellings, empty and nan cells, blanks, CRLF, empty lines: the one-pass
    # reader gives numpy's doubles bit for bit; anything else it leaves to numpy (None), never a guess.
    rng = np.random.default_rng(seed)
    spell = [repr, lambda v: f"{v:.7g}", lambda v: f"{v:.3e}", lambda v: f"{v:.2E}", lambda v: str(int(v)),
             lambda v: f" {v:.4f}\t", lambda v: "", lambda v: "nan", lambda v: f"{v:.1f}".rstrip("0")]
    for _ in range(300):
        width, rows = int(rng.integers(1, 9)), int(rng.integers(1, 30))
        lines = []
        for _ in range(rows):
            cells = [spell[int(rng.integers(len(spell)))](float(rng.normal() * 10.0 ** rng.integers(-6, 7)))
                     for _ in range(width)]
            lines.append(",".join(cells))
            if rng.random() < 0.05:
                lines.append("")  # an empty line, skipped
        body = str(rng.choice(["\n", "\r\n"])).join(lines) + str(rng.choice(["", "\n"]))
        index = sorted(rng.choice(width, int(rng.integers(1, width + 1)), replace=False).tolist())
        fast = ops.csv_numbers(body, index, width)
        plain = _parse_columns(body, index)  # numpy's reader
        assert fast is not None and plain is not None, repr(body)
        assert fast.shape == plain.shape and np.array_equal(np.isnan(fast), np.isnan(plain)), repr(body)
        assert np.array_equal(np.nan_to_num(fast, nan=0.0).view(np.int64), np.nan_to_num(plain, nan=0.0).view(np.int64))
    for body in ['1,2\n"3",4\n', "1,2\n+3,4\n", "1,inf\n", "1,2\n3\n", "1,2,3\n", "1,0x10\n", "1,2 3\n", "1,-\n"]:
        assert ops.csv_numbers(body, [0, 1], 2) is None, body


def test_grid_parser_hands_bad_cells_to_the_reader_that_names_them(tmp_path):
    path = tmp_path / "grid.csv"
    path.write_text("x,y,z,nx,ny,nz,E\n0,0,0,0,0,1,1\n0,0,0,0,0,1,lots\n")
    assert _parse_columns("0,0,0,0,0,1,lots\n", list(range(7))) is None
    with pytest.raises(Exception, match=r"line 3, column E = 'lots'; expected a number"):
        read_points_csv(str(path))
    path.write_text("x,y,z,nx,ny,nz,E\n0,0,,0,0,1,1\n")
    with pytest.raises(Exception, match=r"line 2, column z = ''; expected a number"):
        read_points_csv(str(path))


def test_simulated_target_keeps_what_it_simulated(office):
    scene, lights = office
    target = SimulatedTarget(scene, lights)
    points, normals = random_receivers(scene, 400, 0)
    first = target.at(points, normals)
    first[:] = -1  # a copy: the caller may change it
    again = target.at(points, normals)
    torch.testing.assert_close(again, irradiance(points, normals, lights, scene=scene), rtol=0, atol=0)
    other, other_normals = random_receivers(scene, 400, 1)
    torch.testing.assert_close(target.at(other, other_normals), irradiance(other, other_normals, lights, scene=scene))


def test_light_of_is_the_forward_model_and_kept_for_the_same_lights(office):
    scene, lights = office
    problem = prepare(scene, SimulatedTarget(scene, lights))
    fit = problem.fit
    each = fit.light_of(scene, lights)
    torch.testing.assert_close(each, irradiance(fit.position, fit.normal, lights, scene=scene, per_light=True))
    assert fit.light_of(scene, lights) is each
    moved = Lights(lights.position + torch.tensor([0.1, 0.0, 0.0]), lights.normal, lights.power, lights.size)
    torch.testing.assert_close(fit.light_of(scene, moved),
                               irradiance(fit.position, fit.normal, moved, scene=scene, per_light=True))


def test_candidate_lights_traced_pair_by_pair_are_the_forward_model(office):
    scene, lights = office
    problem = prepare(scene, SimulatedTarget(scene, lights))
    run = ResidualVoting(scene, problem.votes, LocateParams(power=100.0), problem.mount, False)
    plane = scene.planes.normal[:, 2].argsort()[:3]  # three planes facing down most
    position = scene.planes.origin[plane] + 0.5 * scene.planes.u[plane] + 0.5 * scene.planes.v[plane]
    for (near, light), k in zip(run.candidate_lights(position, plane), range(len(plane))):
        pts = problem.votes
        within = torch.nonzero(torch.cdist(position[k:k + 1], pts.position)[0] < run.light_radius)[:, 0]
        torch.testing.assert_close(near, within)
        plain = irradiance(pts.position[within], pts.normal[within], run.light(position[k:k + 1], plane[k:k + 1]),
                           scene=scene, samples_per_side=1)
        torch.testing.assert_close(light, plain)


@pytest.mark.parametrize("seed", range(3))
def test_nearest_distance_is_the_nearest_of_all(seed):
    g = torch.Generator().manual_seed(seed)
    points, to = 10 * torch.rand(300, 3, generator=g), 10 * torch.rand(2000, 3, generator=g)
    exact = (points.double()[:, None] - to.double()[None]).norm(dim=-1).min(1).values
    torch.testing.assert_close(nearest_distance(points, to).double(), exact, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("name", ["office", "floor"])
def test_one_light_power_is_eq2_at_every_mount_texel(name):
    # power_needed searches only the mount texels near enough to beat a first estimate
    # (torchlight::best_transfer, float64): the best of eq. 2 over every texel, bit for bit, in a room and
    # in a building of rooms (where the pruning skips most of them), receivers facing away included.
    built = scenes.get(name)
    scene = Scene.from_mesh(built.mesh)
    problem = prepare(scene, SimulatedTarget(scene, built.lights))
    points = problem.votes
    centres, normals = scene.atlas.centre[problem.mount.texels], scene.atlas.normal[problem.mount.texels]
    step = -(-len(centres) // 4096)  # power_needed's every k-th texel
    centres, normals = centres[::step].double(), normals[::step].double()
    g = torch.Generator().manual_seed(0)
    sub = torch.randperm(len(points), generator=g)[:4000]
    position = torch.cat([points.position[sub], points.position[sub[:500]]]).double()
    normal = torch.cat([points.normal[sub], -points.normal[sub[:500]]]).double()  # some facing away
    best = torch.cat([transfer(centres[None] - position[a:a + 64, None], normal[a:a + 64, None], normals[None]).amax(1)
                      for a in range(0, len(position), 64)])
    got = ops.best_transfer(position, normal, centres, normals)
    assert torch.equal(got, best) and (best == 0).any() and (best > 0).sum() > 3000
    lit = points.subset(points.irradiance > 0)
    needed = power_needed(scene, lit, problem.mount)
    best = ops.best_transfer(lit.position, lit.normal, centres, normals).float()
    assert torch.equal(needed, lit.irradiance / best.clamp_min(1e-30))


def test_unknown_power_in_a_building_of_many_rooms():
    # The teaser's six rooms receive 6 lights' flux, far more than one light needs for most points: the sweep
    # starts at two reaches, not at one light of all the flux (which finds no light at all there).
    built = scenes.teaser()
    scene = Scene.from_mesh(built.mesh)
    choice = choose_power(scene, SimulatedTarget(scene, built.lights), progress=False)
    recall, precision, errors = match(built.lights, choice.result.lights)
    assert recall == 1 and precision == 1 and np.median(errors) <= 0.02
    assert abs(choice.power / 100.0 - 1) <= 0.05
    assert choice.received > 4 * choice.one_light_power and choice.start == pytest.approx(2 * choice.one_light_power)
    assert choice.sweep[0]["power"] == pytest.approx(choice.start)
    assert choice.result.forward_error <= 0.004


@pytest.mark.parametrize("seed", range(3))
def test_projection_onto_a_region_is_the_search_over_all_its_texels(office, seed):
    # Lights on, near and far off an eroded region (texels on a 0.1 m lattice, some a rounding away from
    # a texel's edge), each plane's whole region searched as the plain reference.
    scene, _ = office
    region = Region(scene, scene.atlas.mask, margin=0.25)
    planes = scene.planes
    g = torch.Generator().manual_seed(seed)
    plane = torch.tensor(sorted(region.centres))[torch.randint(0, len(region.centres), (300,), generator=g)]
    centres = torch.cat([region.centres[int(p)][torch.randint(0, len(region.centres[int(p)]), (1,), generator=g)]
                         for p in plane])
    shift = (torch.rand(300, 2, generator=g) - 0.5) * torch.where(torch.rand(300, 1, generator=g) < 0.5, 0.1, 4.0)
    shift[:40] = 0.05 * torch.sign(shift[:40])  # on texel edges
    position = centres + shift[:, :1] * planes.u[plane] + shift[:, 1:] * planes.v[plane]

    def plain(position, p):
        offset = region.centres[p] - position
        du, dv = (offset @ planes.u[p]).abs(), (offset @ planes.v[p]).abs()
        if bool(((du <= 0.5 * region.texel + 1e-6) & (dv <= 0.5 * region.texel + 1e-6)).any()):
            return position
        nearest = offset[int((du.pow(2) + dv.pow(2)).argmin())]
        return position + nearest - (nearest @ planes.normal[p]) * planes.normal[p]

    want = torch.stack([plain(position[k], int(plane[k])) for k in range(300)])
    got = region.project(position, plane)
    assert torch.equal(got, want)
    moved = (got != position).any(1)
    assert 30 < int(moved.sum()) < 270  # both kinds occur


def test_report_panels_traced_once_are_the_pictures_render_scene_draws(office, tmp_path, monkeypatch):
    """render_report traces its camera once for its three panels; each panel must be the picture that
    render_scene, tracing on its own, draws of the same values (a view traced once, as the demo's four
    panels share one too, and the texels its points read found once for maps that differ)."""
    scene, lights = office
    values = direct.texel_irradiance(scene, lights)
    values[:, : values.shape[1] // 3] = float("nan")  # unpainted texels are drawn grey
    shared = render.camera_view(scene, width=720, height=480)
    for k, options in enumerate(({}, {"markers": [(lights, (255, 255, 255))]},
                                 {"colours": render.diverging, "symmetric": True})):
        shown = values * (1 + k)
        shown[: (k + 1) * values.shape[0] // 4] = float("nan")  # another painted part each time
        alone = render.render_scene(scene, shown, None, width=720, height=480, vmax=5.0, title="t", **options)
        once = render.render_scene(scene, shown, None, vmax=5.0, title="t", view=shared, **options)
        assert np.array_equal(np.asarray(alone), np.asarray(once))

    traced, real = [], render._front_hits
    monkeypatch.setattr(render, "_front_hits", lambda *a, **k: traced.append(1) or real(*a, **k))
    rc, _, _ = scene.texel_points()
    model = values[rc[:, 0], rc[:, 1]].nan_to_num(0.0)
    report = make_report(Intent.exact(torch.full_like(model, 2.0)), model, torch.ones_like(model), lights)
    painted = torch.where(torch.isnan(values), values, torch.full_like(values, 2.0))
    achieved = values.nan_to_num(0.0)
    render.render_report(scene, report, painted, achieved, str(tmp_path / "report.png"), lights=lights)
    assert len(traced) == 1
    mask = scene.atlas.mask & ~torch.isnan(painted)
    top = float(torch.quantile(torch.cat([painted[mask], achieved[mask]]).float(), 0.995))
    panel = render.render_scene(scene, painted, None, title="(a) painted (grey: unpainted)", label="E (lx)", vmax=top,
                                width=720, height=480)
    picture = np.asarray(Image.open(tmp_path / "report.png").convert("RGB"))
    assert np.array_equal(picture[36:36 + panel.height, :panel.width], np.asarray(panel))



def _surface_plane_dense(scene, points, normals, tolerance=2e-3):
    """:func:`surface_plane` by its plane test over every (point, plane) pair at once; where no plane
    holds a point, the plane of the nearest face."""
    planes = scene.planes
    origin, u, v, n = (t.double() for t in (planes.origin, planes.u, planes.v, planes.normal))
    extent = planes.extent.double()
    p, pn = points.double(), normals.double()
    rel = p[:, None] - origin[None]
    x, y, h = (rel * u).sum(-1), (rel * v).sum(-1), (rel * n).sum(-1)
    fits = ((pn @ n.T) > 0.99) & (h.abs() < tolerance) & ~planes.midair[None] \
        & (x > -tolerance) & (y > -tolerance) & (x < extent[:, 0] + tolerance) & (y < extent[:, 1] + tolerance)
    best = torch.where(fits, h.abs(), torch.full_like(h, float("inf"))).min(1)
    nearest_face = scene.raycaster.compute_closest_points(o3c.Tensor(points.float().numpy()))["primitive_ids"]
    nearest = scene.face_plane[torch.from_numpy(nearest_face.numpy().astype(np.int64))]
    return torch.where(torch.isfinite(best.values), best.indices, nearest), torch.isfinite(best.values)


@pytest.mark.parametrize("name", ["office", "teaser"])
def test_surface_plane_by_facing_pairs_is_the_search_over_all_planes(name):
    """surface_plane measures only the planes facing a point's way; it must pick what the search over
    every plane picks (the nearest, the first of equals, else the nearest face's plane), at texel
    centres, a few millimetres off them (across the tolerance) and with normals tilted by up to 10
    degrees (across the 8 degrees a plane's normal may differ by)."""
    from torchlight.scene.lookup import surface_plane

    scene = Scene.from_mesh(scenes.get(name).mesh)
    _, centre, normal = scene.texel_points()
    g = torch.Generator().manual_seed(0)
    pick = torch.randperm(len(centre), generator=g)[:6000]
    centre, normal = centre[pick], normal[pick]
    tilted = torch.nn.functional.normalize(normal + 0.18 * torch.rand(len(normal), 1, generator=g)
                                           * torch.nn.functional.normalize(torch.randn(normal.shape, generator=g), dim=1), dim=1)
    jittered = centre + 3e-3 * torch.randn(centre.shape, generator=g)
    for points, normals, both_kinds in ((centre, normal, False), (jittered, normal, True), (centre, tilted, True)):
        want, held = _surface_plane_dense(scene, points, normals)
        if both_kinds:  # some held by a plane, some left to the nearest face
            assert len(points) // 3 < int(held.sum()) < len(points)
        assert torch.equal(surface_plane(scene, points, normals), want)


@pytest.mark.parametrize("scale", [1.0, 1e3, 1e12])
def test_best_transfer_is_eq2_at_every_place_however_far(scale):
    # Places metres to a billion kilometres away (the reach of a faint best grows without bound): the
    # search still finds eq. 2's best over every place, bit for bit.
    g = torch.Generator().manual_seed(0)
    places = torch.rand(500, 3, generator=g, dtype=torch.float64) * 10 * scale
    facing = torch.nn.functional.normalize(torch.randn(500, 3, generator=g, dtype=torch.float64), dim=1)
    points = torch.rand(300, 3, generator=g, dtype=torch.float64) * 10
    normals = torch.nn.functional.normalize(torch.randn(300, 3, generator=g, dtype=torch.float64), dim=1)
    want = transfer(places[None] - points[:, None], normals[:, None], facing[None]).amax(1)
    assert (want > 0).sum() > 250 and torch.equal(ops.best_transfer(points, normals, places, facing), want)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_proposals_rank_as_the_weighted_columns_projected_off_the_others(seed):
    # The completion ranks thousands of grid places with the weights folded into small factors (no weighted
    # copy of their columns): the shortlist must be the one the weighted columns themselves give, each
    # candidate's least-squares gain with the others' light projected out by a least-squares solve.
    from torchlight.inverse import complete
    from torchlight.inverse.sampling import VotePoints

    g = torch.Generator().manual_seed(seed)
    count, lights_count = 400, 5
    level = 100 * torch.rand(count, generator=g)
    nan = torch.full((count,), float("nan"))
    lower = torch.where(torch.rand(count, generator=g) < 0.2, 60 * torch.rand(count, generator=g), nan)
    level = torch.where(~torch.isnan(lower) & (torch.rand(count, generator=g) < 0.5), nan, level)
    intent = Intent(level, lower, nan.clone(), 0.5 + torch.rand(count, generator=g))
    points = VotePoints(torch.rand(count, 3, generator=g), torch.tensor([[0.0, 0.0, 1.0]]).expand(count, 3),
                        torch.zeros(count, dtype=torch.long), intent, 0.01 + 0.02 * torch.rand(count, generator=g))

    def lights(n):
        return Lights.create(20 * torch.rand(n, 3, generator=g), torch.tensor([0.0, 0.0, -1.0]).expand(n, 3), 1.0,
                             plane=torch.zeros(n, dtype=torch.long), midair=torch.zeros(n, dtype=torch.bool),
                             votes=torch.zeros(n))

    placed = lights(lights_count)
    state = complete._Set(points, placed, torch.rand(count, lights_count, generator=g) ** 4,
                          LocateParams(power=1.0))
    grid, voted = lights(300), lights(3)
    grid_columns = torch.rand(count, len(grid), generator=g, dtype=torch.float64) ** 4
    voted_columns = torch.rand(count, len(voted), generator=g) ** 4
    ranked = complete._GridColumns.of(grid_columns)
    for base, with_voted in ((torch.ones(len(state.lights), dtype=torch.bool), True),
                             (torch.arange(len(state.lights)) != 2, False)):
        got, got_columns = complete._proposals(state, base, voted if with_voted else None,
                                               voted_columns if with_voted else None, grid, ranked)
        # The reference: the weighted columns, projected off the others' weighted columns by lstsq.
        model = state.columns[:, base] @ state.flux[base]
        goal, omega = points.intent.linearised(model)
        w = (omega * points.area).double().sqrt()
        pool = complete._cat(voted, grid) if with_voted else grid
        block = torch.cat([voted_columns.double(), grid_columns], 1) if with_voted else grid_columns
        a, b = block * w[:, None], state.columns[:, base].double() * w[:, None]
        residual = a - b @ torch.linalg.lstsq(b, a).solution
        buys = ((a.T @ (w * (goal - model).double()) - 0.5 * state.cost).clamp_min(0).pow(2)
                / residual.pow(2).sum(0))
        buys = torch.where(complete._far_from(pool.position, state.lights.subset(base), state.p.merge_radius), buys, 0.0)
        take = torch.argsort(buys, descending=True)[:complete.SHORTLIST]
        take = take[buys[take] > 0]
        assert len(take) == complete.SHORTLIST
        assert torch.equal(got.position, pool.position[take])
        torch.testing.assert_close(got_columns, block[:, take].float(), rtol=0, atol=0)


@pytest.mark.parametrize("kind", ["samples", "paint"])
def test_fit_texels_from_the_kept_lookup_at_every_texel_are_a_lookup_of_their_own(office, kind):
    # The command looks the intent up at every texel once (its report needs them all) before it locates;
    # the fit texels then take theirs from that lookup, and must be what looking them up alone gives: a
    # calculation grid (k-NN and moving least squares) and a paint spec, on a thinned lattice and on all.
    from torchlight.intent.load import load_target
    from torchlight.intent.targets import SampleTarget
    from torchlight.inverse.sampling import texel_points, uniform_surface_points

    scene, lights = office
    if kind == "samples":
        points, normals = uniform_surface_points(scene, 30_000, seed=2)
        target = SampleTarget(points, normals, SimulatedTarget(scene, lights).at(points, normals))
    else:
        target = load_target("builtin:office", scene)
    for options in ({"max_lookups": 5000, "max_points": 2000, "painted_only": True}, {"painted_only": True}, {}):
        alone = texel_points(scene, target, **options)
        assert target.kept_texel_intent(scene) is None
        everywhere = target.texel_intent(scene)
        assert target.texel_intent(scene) is everywhere  # kept, not looked up again
        taken = texel_points(scene, target, **options)
        del target._texel_intent
        for name in ("position", "normal", "plane", "area"):
            assert torch.equal(getattr(alone, name), getattr(taken, name)), name
        for name in ("level", "lower", "upper", "weight"):
            torch.testing.assert_close(getattr(alone.intent, name), getattr(taken.intent, name), rtol=0, atol=0,
                                       equal_nan=True)
    # A scene whose planes change has a new atlas: what was kept for the old one is not taken.
    other = Scene.from_mesh(scenes.office().mesh)
    target = target if kind == "samples" else load_target("builtin:office", other)
    target.texel_intent(other)
    assert target.kept_texel_intent(other) is not None
    other.add_midair_plane(2.5)
    assert target.kept_texel_intent(other) is None
