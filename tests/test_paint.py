"""Paint specs, named parts, unpainted inputs, mount rules, and the bad specs the CLI must explain."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from torchlight.cli import main
from torchlight.errors import TorchlightError
from torchlight.intent.paint import PaintSpec
from torchlight.intent.load import load_target
from torchlight.intent.samples import read_samples
from torchlight.inverse.mounts import make_mount
from torchlight.examples import scenes
from torchlight.scene import Scene
from torchlight.scene.mesh import write_ply

from .conftest import box_room, strict_json


@pytest.fixture(scope="module")
def office():
    return Scene.from_mesh(scenes.office().mesh)


def texel_part_mask(scene, name):
    """Per covered texel: fully inside its plane and its centre's nearest face in part ``name`` (by
    open3d, independently of the spec's own lookup; texels on a plane's rim are left out)."""
    import open3d as o3d

    rc, centre, _ = scene.texel_points()
    hit = scene.raycaster.compute_closest_points(o3d.core.Tensor(centre.cpu().numpy()))
    face = torch.from_numpy(hit["primitive_ids"].numpy().astype(np.int64))
    inner = scene.atlas.coverage[rc[:, 0], rc[:, 1]] > 0.999
    return torch.from_numpy(scene.part_faces(name))[face] & inner


def test_spec_paints_parts_and_later_rules_win(office):
    spec = PaintSpec(office, {"rules": [
        {"name": "everything", "select": "all", "level": 100},
        {"name": "floor", "select": {"part": "floor"}, "level": 300},
        {"name": "desks", "select": {"part": "desk top"}, "range": [400, 600]},
        {"name": "ceiling", "select": {"part": "ceiling"}, "unpainted": True},
    ]})
    intent = spec.intent_at_texels(office)
    floor, desks, ceiling = (texel_part_mask(office, n) for n in ("floor", "desk top", "ceiling"))
    assert bool(floor.any() and desks.any() and ceiling.any())
    assert torch.all(intent.level[floor] == 300)
    assert torch.all(torch.isnan(intent.level[desks]) & (intent.lower[desks] == 400) & (intent.upper[desks] == 600))
    assert not bool(intent.painted[ceiling].any())
    rc, _, normal = office.texel_points()
    rest = (office.atlas.coverage[rc[:, 0], rc[:, 1]] > 0.999) & (normal[:, 2].abs() < 0.5)  # walls, desk sides
    assert torch.all(intent.level[rest] == 100) and bool(intent.painted[rest].all())
    regions = spec.regions_at_texels()
    assert torch.all(regions[desks] == 2) and torch.all(regions[ceiling] == -1)


def test_spec_selections_box_height_facing():
    scene = Scene.from_mesh(box_room())
    _, centre, normal = scene.texel_points()
    spec = PaintSpec(scene, {"rules": [
        {"select": {"facing": "walls", "height": [1.0, 2.0]}, "min": 50},
        {"select": {"facing": "up", "box": [[0, 0, -1], [3, 4, 1]]}, "max": 20},
        {"select": {"facing": "down"}, "level": 7, "weight": 2},
    ]})
    intent = spec.intent_at_texels(scene)
    wall_band = (normal[:, 2].abs() < 0.5) & (centre[:, 2] >= 1.0) & (centre[:, 2] <= 2.0)
    half_floor = (normal[:, 2] > 0.5) & (centre[:, 0] <= 3.0)
    ceiling = normal[:, 2] < -0.5
    assert torch.equal(intent.painted, wall_band | half_floor | ceiling)
    assert torch.all(intent.lower[wall_band] == 50) and torch.all(intent.upper[half_floor] == 20)
    assert torch.all(intent.weight[ceiling] == 2)


def inward_faces(room):
    """The box room's faces wound so that their normals face into the room (as in a file)."""
    v, f = room.vertices, room.faces.copy()
    wound = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    flip = (wound * (v.mean(0) - v[f].mean(1))).sum(1) < 0  # wound away from the room's middle
    f[flip] = f[flip][:, ::-1]
    return f


def obj_with_groups(path):
    """The box room as an OBJ: groups floor, ceiling and walls."""
    room = box_room()
    faces = inward_faces(room)
    up = np.cross(room.vertices[faces[:, 1]] - room.vertices[faces[:, 0]],
                  room.vertices[faces[:, 2]] - room.vertices[faces[:, 0]])[:, 2]
    up = up / np.abs(up).max()
    lines = [f"v {x} {y} {z}" for x, y, z in room.vertices]
    for name, keep in (("floor", up > 0.5), ("ceiling", up < -0.5), ("walls", np.abs(up) <= 0.5)):
        lines.append(f"g {name}")
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces[keep]]
    path.write_text("\n".join(lines) + "\n")


def test_obj_groups_are_parts(tmp_path):
    path = tmp_path / "room.obj"
    obj_with_groups(path)
    scene = Scene.from_mesh(str(path))
    normals = scene.mesh.face_normals
    assert np.all(normals[scene.part_faces("floor")][:, 2] > 0.5)
    assert np.all(np.abs(normals[scene.part_faces("walls")][:, 2]) < 0.5)
    assert scene.part_faces("floor").sum() + scene.part_faces("ceiling").sum() + scene.part_faces("walls").sum() == len(normals)
    with pytest.raises(TorchlightError, match="no part named 'desk'.*parts: ceiling, floor, walls"):
        scene.part_faces("desk")


def test_ply_face_property_selects_a_part(tmp_path):
    room = box_room()
    faces = inward_faces(room)
    v = room.vertices
    label = (np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])[:, 2] > 0).astype(np.float64) * 3
    write_ply(str(tmp_path / "room.ply"), v, faces, {}, face_properties={"label": label})  # the floor: label 3
    scene = Scene.from_mesh(str(tmp_path / "room.ply"))
    spec = PaintSpec(scene, {"rules": [{"select": {"part": "label=3"}, "level": 10}]})
    intent = spec.intent_at_texels(scene)
    _, _, normal = scene.texel_points()
    assert torch.equal(intent.painted, normal[:, 2] > 0.5)


def test_unpainted_samples_and_ply_values(tmp_path):
    scene = Scene.from_mesh(box_room())
    csv = tmp_path / "s.csv"
    # Two floor samples (one painted), one wall sample with only a minimum.
    csv.write_text("x,y,z,nx,ny,nz,E,E_min,E_max,weight\n"
                   "1,1,0,0,0,1,200,,,\n5,3,0,0,0,1,,,,\n0,2,1.5,1,0,0,,40,,2\n")
    target = load_target(str(csv), scene)
    probe = torch.tensor([[1.1, 1.0, 0.0], [4.9, 3.0, 0.0], [0.0, 2.1, 1.5]])
    normals = torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    intent = target.intent_at(probe, normals)
    assert intent.painted.tolist() == [True, False, True]
    assert float(intent.level[0]) == pytest.approx(200) and float(intent.lower[2]) == pytest.approx(40)
    assert float(intent.weight[2]) == pytest.approx(2)
    # A PLY: NaN is unpainted; painted colours with alpha 0 are unpainted.
    room = box_room()
    v = room.vertices
    lux = np.where(v[:, 0] < 1, np.nan, 100.0)
    write_ply(str(tmp_path / "p.ply"), v, inward_faces(room), {"lux": lux})
    ply_scene = Scene.from_mesh(str(tmp_path / "p.ply"))
    at_vertices = load_target("vertex:lux", ply_scene).intent_at(torch.tensor(v, dtype=torch.float32),
                                                                  torch.tensor(room.vertex_normals, dtype=torch.float32))
    assert at_vertices.painted.tolist() == (v[:, 0] >= 1).tolist()


def test_paint_command_writes_what_locate_reads(tmp_path, capsys):
    out = tmp_path / "painted"
    assert main(["paint", "builtin:office", "--spec", "builtin:office", "--out", str(out)]) == 0
    assert sorted(os.listdir(out)) == ["painted.ply", "samples.csv", "target.png"]
    scene = Scene.from_mesh(scenes.office().mesh)
    direct = load_target("builtin:office", scene).intent_at_texels(scene)
    through_file = load_target(str(out / "samples.csv"), scene).intent_at_texels(scene)
    assert torch.equal(direct.painted, through_file.painted)
    assert torch.allclose(direct.level[direct.painted], through_file.level[direct.painted])
    samples = read_samples(str(out / "samples.csv"))
    assert int(np.isnan(samples["irradiance"]).sum()) == int((~direct.painted).sum())
    # The rules' names travel with the samples: each painted texel's rule, by name; a report of the file
    # groups its regions by them (not by level: "300 lx", "500 lx").
    spec = load_target("builtin:office", scene)
    rules = spec.regions_at_texels().numpy()
    assert list(samples["region"]) == [spec.region_names[k] if k >= 0 else "" for k in rules]
    target = load_target(str(out / "samples.csv"), scene)
    _, centre, normal = scene.texel_points()
    assert target.region_names == ["floor", "desks"]
    assert torch.equal(target.regions_at(centre, normal), torch.from_numpy(rules))
    import trimesh

    ply = trimesh.load(str(out / "painted.ply"), process=False)
    props = ply.metadata["_ply_raw"]["vertex"]["data"]
    assert {"target", "target_min", "target_max", "painted"} <= set(props.dtype.names)
    painted = props["painted"] > 0
    assert np.all(np.isnan(props["target"][~painted])) and set(np.unique(props["target"][painted])) <= {300.0, 500.0}


def bad_specs(tmp_path):
    def spec(name, rules):
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps({"rules": rules}))
        return str(path)

    empty = tmp_path / "empty.csv"
    empty.write_text("x,y,z,nx,ny,nz,E\n1,1,0,0,0,1,\n2,2,0,0,0,1,nan\n")
    floor = {"select": {"part": "floor"}, "level": 300}
    return [
        ("unknown part", spec("a", [{"select": {"part": "sofa"}, "level": 300}]), [], "no part named 'sofa'"),
        ("empty selection", spec("b", [floor, {"select": {"box": [[20, 20, 20], [21, 21, 21]]}, "level": 5}]), [],
         "selects no surface of the scene: it paints nothing"),
        ("min > max", spec("c", [{"select": {"part": "floor"}, "min": 300, "max": 100}]), [],
         "the minimum 300 is above the maximum 100"),
        ("negative level", spec("d", [{"select": {"part": "floor"}, "level": -5}]), [], "level = -5; expected a number >= 0"),
        ("nothing painted", spec("e", [{"select": "all", "unpainted": True}]), [], "leaves every surface unpainted"),
        ("empty samples", str(empty), [], "every sample is unpainted"),
        ("mount holding no plane", spec("f", [floor]), ["--mount", "midair"], "--mount 'midair' holds no plane"),
        ("unknown mount", spec("g", [floor]), ["--mount", "roof"], "--mount 'roof': unknown rule"),
        ("bad JSON", str(tmp_path / "h.json"), [], "not valid JSON"),
    ]


def test_paint_counts_faces_by_facing_and_warns_of_the_sides_of_furniture(tmp_path):
    """A rule on a part that has a top and sides (the office's desks with their sides) paints the sides too:
    the summary counts the faces per facing (against the mesh's own normals here) and one warning says so;
    the tops alone get no warning."""
    built = scenes.office()
    mesh = built.mesh
    spec = tmp_path / "desks.json"
    spec.write_text(json.dumps({"rules": [{"name": "floor", "select": {"part": "floor"}, "level": 300},
                                          {"name": "desks", "select": {"part": ["desk", "desk top"]}, "level": 500}]}))
    result = subprocess.run([sys.executable, "-m", "torchlight.cli", "paint", "builtin:office", "--spec", str(spec),
                             "--out", str(tmp_path / "o"), "--quiet"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    parts = mesh.metadata["parts"] if "parts" in mesh.metadata else None
    scene = Scene.from_mesh(mesh)
    desk = scene.part_faces("desk") | scene.part_faces("desk top")
    z = scene.mesh.face_normals[:, 2]
    up, side = int((desk & (z > 0.99)).sum()), int((desk & (np.abs(z) < 0.01)).sum())
    assert up > 0 and side > 0, parts
    assert f"desks: 19.52 m2; faces {up} facing up, 0 down, {side} sideways ({side} of furniture)" in result.stdout
    warnings = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "rules[1] (desks)" in warnings[0] and f"{side} faces of furniture" in warnings[0]
    sides = float(scene.mesh.face_areas[desk & (np.abs(z) < 0.01)].sum())
    assert f"({sides:.3g} m2 of their sides)" in warnings[0]
    tops = subprocess.run([sys.executable, "-m", "torchlight.cli", "paint", "builtin:office", "--spec", "builtin:office",
                           "--out", str(tmp_path / "t"), "--quiet"], capture_output=True, text=True)
    assert tops.returncode == 0 and "warning" not in tops.stderr, tops.stderr


def test_bad_specs_give_one_line_exit_2_and_nothing_written(tmp_path, capsys):
    (tmp_path / "h.json").write_text("{\"rules\": [")
    for name, target, extra, message in bad_specs(tmp_path):
        for command in (["locate", "--direct-only", "builtin:office", "--target", target, *extra],
                        ["paint", "builtin:office", "--spec", target] if target.endswith(".json") and not extra else None):
            if command is None:
                continue
            out = tmp_path / f"out-{name.replace(' ', '-')}"
            code = main([*command, "--out", str(out), "--quiet"] if command[0] == "locate" else [*command, "--out", str(out)])
            err = capsys.readouterr().err
            assert code == 2, (name, err)
            assert message in err and len(err.strip().splitlines()) == 1, (name, err)
            assert not out.exists(), name


def test_default_mount_is_ceiling_and_high_walls(office):
    mount = make_mount(office)
    atlas = office.atlas
    normal, height = atlas.normal[mount.texels], atlas.centre[mount.texels][:, 2] - office.floor_height
    down = normal[:, 2] < -0.5
    assert bool(down.any()) and bool((~down).any())
    assert torch.all(height[down] >= 2.9)  # only the ceiling faces down up there (desk undersides are low)
    assert torch.all(normal[~down][:, 2].abs() < 0.2) and torch.all(height[~down] >= 1.8 - 1e-6)
    # No desk top, floor or partition side can hold a light.
    for part in ("floor", "desk top", "partition"):
        assert not bool((mount.texels & _part_atlas(office, part)).any()), part
    low = make_mount(office, ["walls:0.5"])
    assert float((atlas.centre[low.texels][:, 2]).min()) < 0.6
    assert bool(make_mount(office, ["any"]).texels.equal(atlas.mask))
    only = make_mount(office, ["plane:3"])
    assert torch.unique(atlas.texel_plane[only.texels]).tolist() == [3]


@pytest.mark.parametrize("height", [2.4, 2.8])
def test_walls_mount_from_1_8_m_in_a_low_room(height):
    """An ordinary office is lower than 3 m: its wall mount still starts at 1.8 m, for the light's centre
    (every texel on it wholly above 1.8 m), and holds the whole band above (perimeter x (height - 1.8))."""
    scene = Scene.from_mesh(scenes.room(6.0, 4.0, height).mesh)
    mount = make_mount(scene)
    atlas = scene.atlas
    wall = mount.texels & (atlas.normal[..., 2].abs() < 0.2)
    bottom = atlas.centre[wall][:, 2] - scene.floor_height - 0.5 * atlas.texel
    assert float(bottom.min()) >= 1.8 - 1e-5
    band = 2 * (6.0 + 4.0) * (height - 1.8)  # m²
    assert float(atlas.coverage[wall].sum()) * atlas.texel ** 2 == pytest.approx(band, rel=1e-3)


def test_wall_lights_keep_their_centres_at_1_8_m(tmp_path):
    """Paint that pulls lights down a wall (a low band of the opposite wall lit, walls the only mount: the
    lower the light, the more it gives there) leaves every light's centre at 1.8 m or higher in a 2.8 m room
    (the rule once started at 1.68 m there and the lights sat at 1.70 m)."""
    scene_file = tmp_path / "room.ply"
    scenes.room(6.0, 4.0, 2.8).mesh.export(scene_file)
    spec = tmp_path / "low.json"
    spec.write_text(json.dumps({"rules": [
        {"name": "low band", "select": {"facing": "walls", "box": [[1, -0.01, 0.1], [5, 0.05, 0.9]]}, "level": 300}]}))
    out = tmp_path / "out"
    assert main(["locate", "--direct-only", str(scene_file), "--target", str(spec), "--mount", "walls", "--out", str(out), "--quiet"]) == 0
    lights = json.loads((out / "lights.json").read_text())["lights"]
    assert lights
    assert min(light["position"][2] for light in lights) >= 1.8 - 1e-5


def test_default_mount_that_admits_no_place_says_so(tmp_path, capsys):
    """A scale model read as metres (a 0.5 m box): no ceiling or wall is 1.8 m up; one line names --unit."""
    model = tmp_path / "model.ply"
    scenes.room(0.6, 0.4, 0.5, cell=0.1).mesh.export(model)
    spec = tmp_path / "floor.json"
    spec.write_text(json.dumps({"rules": [{"select": {"facing": "up", "height": [0, 0.01]}, "level": 300}]}))
    out = tmp_path / "out"
    assert main(["locate", "--direct-only", str(model), "--target", str(spec), "--out", str(out), "--quiet", "--texel", "0.02"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "default mount" in err[0] and "--unit" in err[0] and "0.5 m tall" in err[0], err
    assert not out.exists()


def _part_atlas(scene, name):
    from torchlight.inverse.mounts import part_texels

    return part_texels(scene, name)


def test_mount_refuses_what_holds_nothing(office):
    with pytest.raises(TorchlightError, match="walls:5.*holds no plane"):
        make_mount(office, ["walls:5"])
    with pytest.raises(TorchlightError, match="the scene has planes 0"):
        make_mount(office, ["plane:999"])


def test_locate_takes_a_spec_and_reports_per_rule(tmp_path, capsys):
    out = tmp_path / "accent"
    assert main(["locate", "--direct-only", "builtin:room", "--target", "builtin:accent", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    report = strict_json(out / "report.json")  # regions with bounds and no level: null, not NaN
    assert [r["name"] for r in report["regions"]] == ["floor", "back wall", "accent"]
    assert report["regions"][1]["level"] is None and report["regions"][1]["upper"] == 100
    strict_json(out / "locate.json")
    assert report["units"] == "lux" and report["power_unit"] == "lm"
    lights = json.loads((out / "lights.json").read_text())["lights"]
    assert len(lights) == len(report["lights"]) >= 1
    for light in lights:  # the default mount: the ceiling, or walls from 1.8 m
        assert light["normal"][2] < -0.99 or (abs(light["normal"][2]) < 0.01 and light["position"][2] >= 1.8 - 1e-6)
    assert all(light["buys"] is not None and light["buys"] > 0 for light in report["lights"])
    assert "painted-area error" in printed and "accent: painted 300 lx" in printed
