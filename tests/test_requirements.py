"""Requirements as the standard writes them: a rule's `mean_min` (Ēm) and `uniformity` (U0 = Emin / Ē),
the compliance table judged on the report's points, and a regular array of a product that meets every
requirement with the fewest luminaires (every smaller array fails by the forward model)."""
import json
import math

import pytest
import torch

from tests.photometry_files import downlight_room
from torchlight.cli import main
from torchlight.errors import TorchlightError
from torchlight.examples import scenes
from torchlight.forward.direct import irradiance
from torchlight.forward.luminaire import Luminaire
from torchlight.intent.paint import PaintSpec
from torchlight.forward.radiosity import simulate
from torchlight.intent.calculation_grid import calculation_grid
from torchlight.inverse.array import MAX_ACROSS, MAX_ALONG, array_places, best_array
from torchlight.inverse.design import grid_requirements
from torchlight.inverse.lightset import standard_lights
from torchlight.inverse.params import LocateParams
from torchlight.inverse.problem import prepare
from torchlight.scene import Scene
from torchlight.scene.reflectance import scene_reflectance

REQUIRED = {"rules": [{"name": "floor", "select": {"facing": "up"}, "mean_min": 150, "uniformity": 0.4}]}


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return downlight_room(tmp_path_factory.mktemp("requirements"), REQUIRED)


def test_rules_take_requirements_and_aim_at_them():
    scene = Scene.from_mesh(scenes.room().mesh)
    spec = PaintSpec(scene, REQUIRED)
    (rule,) = spec.rules
    assert (rule.mean_min, rule.uniformity, rule.level, rule.lower) == (150, 0.4, 150, pytest.approx(60))
    assert [(r.region, r.mean_min, r.uniformity) for r in spec.requirements] == [("floor", 150, 0.4)]
    for rule, message in (({"select": "all", "mean_min": 100, "uniformity": 1.5}, "uniformity = 1.5; expected Emin / Emean in [0, 1]"),
                          ({"select": "all", "uniformity": 0.5}, "paints nothing"),
                          ({"select": "all", "mean_min": -3}, "mean_min = -3")):
        with pytest.raises(TorchlightError, match=message.replace("[", r"\[").replace("]", r"\]")):
            PaintSpec(scene, {"rules": [rule]})


def test_compliance_table_against_the_simulated_light_and_the_fewest_luminaires(room, tmp_path, capsys):
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    assert main(["locate", "--direct-only", mesh, "--target", str(room / "floor.json"), "--luminaire", ies,
                 "--out", str(tmp_path / "req"), "--quiet"]) == 0
    out = capsys.readouterr().out
    report = json.loads((tmp_path / "req" / "report.json").read_text())
    assert list(report)[0] == "compliance" and "compliance: 2 of 2 requirements met" in out
    rows = {row["requirement"]: row for row in report["compliance"]}
    assert rows["mean"]["pass"] and rows["uniformity"]["pass"]
    # The achieved figures are the found lights' light at the floor's calculation points, computed again
    # from lights.json.
    found = json.loads((tmp_path / "req" / "lights.json").read_text())["lights"]
    scene = Scene.from_mesh(mesh)
    spec = PaintSpec(scene, REQUIRED)
    grid = calculation_grid(scene, spec)
    luminaire = Luminaire.from_file(ies)
    plane = int(found[0]["plane"])
    handed = standard_lights(scene, torch.tensor([f["position"] for f in found]), torch.full((len(found),), plane),
                             torch.tensor([f["power"] for f in found]), 0.2, luminaire=luminaire)
    e = irradiance(grid.position, grid.normal, handed, scene=scene, progress=False).double()
    a = grid.area.double()
    mean = float((e * a).sum() / a.sum())
    assert rows["mean"]["achieved"] == pytest.approx(mean, rel=1e-3)
    assert rows["uniformity"]["achieved"] == pytest.approx(float(e.min()) / mean, abs=1e-3)
    assert mean >= 150 and float(e.min()) / mean >= 0.4
    # No array with fewer luminaires meets both, by the same forward model at the same points.
    problem = prepare(scene, spec)
    judge = grid_requirements(grid)
    fewer = 0
    for along in range(1, MAX_ALONG + 1):
        for across in range(1, min(along, MAX_ACROSS) + 1):
            if along * across >= len(found):
                continue
            places = array_places(scene, problem.mount, plane, along, across)
            lights = standard_lights(scene, places, torch.full((len(places),), plane), luminaire.flux, 0.2,
                                     luminaire=luminaire)
            model = irradiance(grid.position, grid.normal, lights, scene=scene, progress=False)
            assert not judge.met(model, grid.area), (along, across)
            fewer += 1
    assert fewer > 0


def test_the_finished_rooms_light_meets_a_ceiling_requirement_direct_light_cannot(room, tmp_path, capsys):
    """Downlights give a ceiling no direct light: only the default reading (interreflections at the
    class reflectances) can meet a ceiling requirement, and its figures are the light `simulate` gives
    the handed-back luminaires with all bounces at those reflectances."""
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    spec = {"rules": REQUIRED["rules"] + [{"name": "ceiling", "select": {"facing": "down"}, "mean_min": 20}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    base = ["locate", mesh, "--target", str(tmp_path / "spec.json"), "--luminaire", ies, "--quiet"]
    assert main([*base, "--out", str(tmp_path / "total")]) == 0
    out = capsys.readouterr().out
    assert "finished room's light" in out and "ceiling 0.7, walls 0.5, floor 0.2" in out
    assert "compliance: 3 of 3 requirements met" in out
    assert main([*base, "--direct-only", "--out", str(tmp_path / "direct")]) == 0
    rows = json.loads((tmp_path / "direct" / "report.json").read_text())["compliance"]
    assert [r["pass"] for r in rows if r["region"] == "ceiling"] == [False]
    # simulate's radiosity of the handed-back lights at the ceiling's calculation points.
    scene = Scene.from_mesh(mesh)
    grid = calculation_grid(scene, PaintSpec(scene, spec))
    found = json.loads((tmp_path / "total" / "lights.json").read_text())["lights"]
    plane = int(found[0]["plane"])
    lights = standard_lights(scene, torch.tensor([f["position"] for f in found]), torch.full((len(found),), plane),
                             torch.tensor([f["power"] for f in found]), 0.2, luminaire=Luminaire.from_file(ies))
    albedo, _ = scene_reflectance(scene)
    e = simulate(scene, lights, bounces=8, albedo=albedo, progress=False).at(grid.position, grid.normal).double()
    report = json.loads((tmp_path / "total" / "report.json").read_text())
    for row in report["compliance"]:
        own = grid.region == grid.names.index(row["region"])
        mean = float((e[own] * grid.area[own]).sum() / grid.area[own].sum())
        achieved = mean if row["requirement"] == "mean" else float(e[own].min()) / mean
        assert row["achieved"] == pytest.approx(achieved, rel=0.01), row
        assert row["pass"] == (achieved >= row["required"])


def test_dimming_meets_the_requirements_with_less_power(room, tmp_path, capsys):
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    scene = Scene.from_mesh(mesh)
    problem = prepare(scene, PaintSpec(scene, REQUIRED))
    luminaire = Luminaire.from_file(ies)
    full = best_array(scene, problem.fit, LocateParams(luminaire=luminaire, flux_range=(luminaire.flux,) * 2),
                      problem.mount, problem.requirements)
    dimmed = best_array(scene, problem.fit, LocateParams(luminaire=luminaire, flux_range=(0.2 * luminaire.flux,
                                                                                          luminaire.flux)),
                        problem.mount, problem.requirements)
    judge = problem.requirements_at(problem.fit)
    for layout in (full, dimmed):
        model = irradiance(problem.fit.position, problem.fit.normal, layout.lights, scene=scene, progress=False)
        assert judge.met(model, problem.fit.area)
    assert len(dimmed.lights) <= len(full.lights)
    assert float(dimmed.lights.power.sum()) < float(full.lights.power.sum())
    assert bool((dimmed.lights.power >= 0.2 * luminaire.flux - 1e-3).all())


def test_a_catalogue_keeps_the_best_product_and_dimming_holds_every_light(room, tmp_path, capsys):
    """Two products: the --one-product run hands back the one that meets the requirements with the fewest
    luminaires (then the least watts), as each product's own run finds them; every light is that one
    product, within --dimming's range exactly; a mixed run does no worse, each light within its range."""
    from tests.photometry_files import ies_text

    mesh, small = str(room / "room.ply"), str(room / "down.ies")
    large = tmp_path / "large.ies"
    large.write_text(ies_text(lumens=-1, exponent=2.0, peak=2500 * 3 / (2 * math.pi), watts=22.0))
    runs = {}
    for name, files in (("small", [small]), ("large", [str(large)]), ("both", [small, str(large)])):
        extra = [a for f in files for a in ("--luminaire", f)] + (["--one-product"] if name == "both" else [])
        assert main(["locate", mesh, "--target", str(room / "floor.json"), *extra, "--dimming", "0.5:1",
                     "--out", str(tmp_path / name), "--quiet"]) == 0
        report = json.loads((tmp_path / name / "report.json").read_text())
        runs[name] = report
        assert all(row["pass"] for row in report["compliance"]), name
    alone = {k: (len(runs[k]["lights"]), runs[k]["total_watts"]) for k in ("small", "large")}
    best = min(alone, key=alone.get)
    both = runs["both"]["lights"]
    assert (len(both), runs["both"]["total_watts"]) == alone[best]
    assert {light["product"] for light in both} == {"down.ies" if best == "small" else "large.ies"}
    rated = Luminaire.from_file(small if best == "small" else str(large)).flux
    for light in both:
        assert 0.5 * rated * (1 - 1e-6) <= light["power"] <= rated * (1 + 1e-6)
        assert 0.5 - 1e-6 <= light["output"] <= 1 + 1e-6
    assert "<- chosen" in capsys.readouterr().out
    # Without --one-product a light may be either product: no more luminaires or watts, each light within
    # its own product's range.
    assert main(["locate", mesh, "--target", str(room / "floor.json"), "--luminaire", small, "--luminaire", str(large),
                 "--dimming", "0.5:1", "--out", str(tmp_path / "mixed"), "--quiet"]) == 0
    mixed = json.loads((tmp_path / "mixed" / "report.json").read_text())
    assert all(row["pass"] for row in mixed["compliance"])
    assert (len(mixed["lights"]), mixed["total_watts"]) <= (len(both), runs["both"]["total_watts"] * (1 + 1e-9))
    own = {"down.ies": Luminaire.from_file(small).flux, "large.ies": Luminaire.from_file(str(large)).flux}
    for light in mixed["lights"]:
        assert 0.5 * own[light["product"]] * (1 - 1e-6) <= light["power"] <= own[light["product"]] * (1 + 1e-6)
    assert main(["locate", mesh, "--target", str(room / "floor.json"), "--luminaire", small, "--one-product",
                 "--out", str(tmp_path / "one")]) == 2
    assert "--one-product chooses among products" in capsys.readouterr().err


def test_a_catalogue_mixes_products_where_that_saves_watts_and_every_light_is_its_own(tmp_path, capsys):
    """Two products and no --one-product: the design may make each light either product. It meets every
    requirement with no more luminaires, and no more watts, than the best one product (--one-product, the
    same run); each light's flux is its own product's full output; and the compliance figures are the
    light of each product's lights simulated apart (single-product sets) and added: radiosity is linear."""
    from tests.photometry_files import ies_text

    small, large = tmp_path / "small.ies", tmp_path / "large.ies"
    for path, flux in ((small, 2500), (large, 4000)):  # 0.6 m square panels, 100 lm/W
        path.write_text(ies_text(lumens=-1, exponent=1.5, peak=flux * 2.5 / (2 * math.pi), watts=flux / 100,
                                 opening=(0.6, 0.6, 0.0)))
    base = ["locate", "builtin:office", "--target", "builtin:office-requirements", "--luminaire", str(small),
            "--luminaire", str(large), "--maintenance", "0.8", "--quiet"]
    assert main([*base, "--one-product", "--out", str(tmp_path / "one")]) == 0
    assert main([*base, "--out", str(tmp_path / "mixed")]) == 0
    out = capsys.readouterr().out
    one, mixed = (json.loads((tmp_path / name / "report.json").read_text()) for name in ("one", "mixed"))
    assert all(row["pass"] for row in one["compliance"]) and all(row["pass"] for row in mixed["compliance"])
    assert (len(mixed["lights"]), mixed["total_watts"]) < (len(one["lights"]), one["total_watts"])
    found = json.loads((tmp_path / "mixed" / "lights.json").read_text())["lights"]
    assert {light["product"] for light in found} == {"small.ies", "large.ies"}, out  # this catalogue does mix
    assert "mixed" in out and "each one of the catalogue's products" in out
    rated = {str(f): Luminaire.from_file(str(f)).flux for f in (small, large)}
    for light in found:
        assert light["power"] == pytest.approx(rated[light["luminaire"]], rel=1e-5)
        assert light["product"] == light["luminaire"].rsplit("/", 1)[-1]
    # Each product's lights apart, simulated with the same reflectances and added, at the grid.
    scene = Scene.from_mesh(scenes.get("office").mesh)
    from torchlight.examples.specs import builtin_spec

    spec = PaintSpec(scene, builtin_spec("office-requirements"))
    grid = calculation_grid(scene, spec)
    albedo, _ = scene_reflectance(scene)
    e = torch.zeros(len(grid), dtype=torch.float64)
    for path in (small, large):
        own = [f for f in found if f["luminaire"] == str(path)]
        lights = standard_lights(scene, torch.tensor([f["position"] for f in own]),
                                 torch.tensor([f["plane"] for f in own]), 0.8 * torch.tensor([f["power"] for f in own]),
                                 0.2, luminaire=Luminaire.from_file(str(path)))
        e += simulate(scene, lights, bounces=8, albedo=albedo, progress=False).at(grid.position, grid.normal).double()
    for row in mixed["compliance"]:
        own = grid.region == grid.names.index(row["region"])
        mean = float((e[own] * grid.area[own]).sum() / grid.area[own].sum())
        achieved = mean if row["requirement"] == "mean" else float(e[own].min()) / mean
        assert row["achieved"] == pytest.approx(achieved, rel=0.01), row


def test_evenly_spaced_layouts_cover_every_ceiling_on_the_mount():
    """The design's layouts at one spacing put lights on the mount's ceilings (the teaser's is not a
    rectangle: its bounding rectangle's cells off the mount get none), each on a mount texel, about one
    per spacing² of mounted ceiling."""
    from torchlight.inverse.array import on_mount
    from torchlight.inverse.design import SPACINGS, candidate_layouts, ceiling_planes
    from torchlight.inverse.mounts import make_mount

    scene = Scene.from_mesh(scenes.get("teaser").mesh)
    mount = make_mount(scene, None)
    ceilings = ceiling_planes(scene, mount)
    atlas = scene.atlas
    mounted = sum(float(atlas.texel_area()[mount.texels & (atlas.texel_plane == k)].sum()) for k in ceilings)
    spaced = [layout for layout in candidate_layouts(scene, mount) if "spacing" in layout.text]
    assert len(spaced) >= len(SPACINGS) // 2
    for layout in spaced:
        assert set(layout.planes.tolist()) <= set(ceilings)
        for plane in set(layout.planes.tolist()):
            assert bool(on_mount(scene, mount, plane, layout.places[layout.planes == plane]).all())
        spacing = float(layout.text.split(" m spacing")[0].split(" at ")[-1])
        assert len(layout.places) == pytest.approx(mounted / spacing ** 2, rel=0.4), layout.text


def test_a_design_says_when_nothing_meets_and_refuses_a_mount_without_ceiling(room, tmp_path, capsys):
    mesh, ies = str(room / "room.ply"), str(room / "down.ies")
    (tmp_path / "bright.json").write_text(json.dumps(
        {"rules": [{"name": "floor", "select": {"facing": "up"}, "mean_min": 5000, "uniformity": 0.4}]}))
    assert main(["locate", mesh, "--target", str(tmp_path / "bright.json"), "--luminaire", ies,
                 "--out", str(tmp_path / "poor"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "a poor answer: no layout of these luminaires meets every requirement" in out
    report = json.loads((tmp_path / "poor" / "report.json").read_text())
    assert not report["compliance"][0]["pass"] and report["compliance"][0]["achieved"] < 5000
    summary = json.loads((tmp_path / "poor" / "locate.json").read_text())
    assert summary["poor_answer"] is not None
    assert main(["locate", mesh, "--target", str(room / "floor.json"), "--luminaire", ies, "--mount", "walls",
                 "--out", str(tmp_path / "walls"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "the mount holds no ceiling" in err and "Traceback" not in err
    assert not (tmp_path / "walls").exists()


def test_a_room_open_at_the_top_is_refused_with_its_cause(room, tmp_path, capsys):
    """A box without its ceiling, in metres: the default mount holds nothing, and the message says the
    scene has no ceiling (not that its unit may be wrong)."""
    corners = [(0, 0), (5, 0), (5, 4), (0, 4)]
    lines = [f"v {x} {y} {z}" for z in (0, 3) for x, y in corners]
    # Wound counter-clockwise seen from inside: the floor up, the walls in.
    lines += ["g floor", "f 1 2 3 4", "g walls"] + [f"f {a + 1} {a + 5} {(a + 1) % 4 + 5} {(a + 1) % 4 + 1}" for a in range(4)]
    (tmp_path / "open.obj").write_text("\n".join(lines) + "\n")
    assert main(["locate", str(tmp_path / "open.obj"), "--target", str(room / "floor.json"), "--luminaire",
                 str(room / "down.ies"), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    error = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(error) == 1 and "has no ceiling" in error[0] and "--unit" not in error[0], error
    assert not (tmp_path / "out").exists()
