"""The torchlight command: outputs, and one clear message per bad input."""
import glob
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import torch
import trimesh

from torchlight.examples import scenes
from torchlight.cli import main
from torchlight.forward.direct import irradiance
from torchlight.scene.mesh import write_ply
from torchlight.scene import Scene
from torchlight.intent.samples import read_samples

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "torchlight.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


@pytest.fixture(scope="module")
def room_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("room")
    built = scenes.room()
    built.mesh.export(folder / "room.ply")
    built.lights.to_json(str(folder / "lights.json"))
    return folder


def test_simulate_writes_ply_samples_and_render(room_files, tmp_path):
    out = tmp_path / "out"
    result = run("simulate", room_files / "room.ply", "--lights", room_files / "lights.json", "--out", out)
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(out)) == ["irradiance.ply", "render.png", "samples.csv"]
    mesh = trimesh.load(out / "irradiance.ply", process=False, maintain_order=True)
    built = scenes.room()
    count = len(built.mesh.vertices)
    # The mesh split to the texel size, its input vertices first in their order.
    np.testing.assert_allclose(mesh.vertices[:count], built.mesh.vertices, atol=1e-5)
    assert len(mesh.vertices) > 5 * count and mesh.edges_unique_length.max() <= 0.1 + 1e-6
    got = mesh.metadata["_ply_raw"]["vertex"]["data"]["irradiance"]
    # At every vertex inside the floor: the direct light there (the forward model at that point).
    inside = (mesh.vertices[:, 2] < 1e-9) & (mesh.vertices[:, :2].min(1) > 0.01) \
        & (mesh.vertices[:, 0] < 5.99) & (mesh.vertices[:, 1] < 3.99)
    scene = Scene.from_mesh(built.mesh)
    points = torch.from_numpy(mesh.vertices[inside]).float()
    want = irradiance(points, torch.tensor([[0.0, 0.0, 1.0]]).expand_as(points), built.lights, scene=scene).numpy()
    assert inside.sum() > 1000
    np.testing.assert_allclose(got[inside], want, rtol=2e-3)
    samples = read_samples(str(out / "samples.csv"))  # the samples format, readable as a target
    assert len(samples["points"]) == int(Scene.from_mesh(built.mesh).atlas.mask.sum())
    with open(out / "render.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert "lights: 2" in result.stdout and "time:" in result.stdout


def test_simulate_at_points_keeps_their_order(room_files, tmp_path):
    g = np.random.default_rng(5)
    pts = np.concatenate([g.uniform([0.5, 0.5], [5.5, 3.5], (40, 2)), g.uniform(0, 1.5, (40, 1))], 1)
    grid = tmp_path / "grid.csv"
    np.savetxt(grid, np.concatenate([pts, np.tile([0, 0, 1.0], (40, 1))], 1), delimiter=",",
               header="x,y,z,nx,ny,nz", comments="")
    result = run("simulate", room_files / "room.ply", "--lights", room_files / "lights.json", "--out", tmp_path / "o",
                 "--at", grid)
    assert result.returncode == 0, result.stderr
    table = np.loadtxt(tmp_path / "o" / "samples.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, :3], pts, atol=1e-5)
    built = scenes.room()
    want = irradiance(torch.tensor(pts).float(), torch.tensor([[0.0, 0, 1]]).expand(40, 3), built.lights,
                      scene=Scene.from_mesh(built.mesh)).numpy()
    np.testing.assert_allclose(table[:, 6], want, rtol=1e-5)


def test_builtin_scene_and_script_entry(tmp_path):
    result = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "torchlight_cli.py"), "simulate",
                             "builtin:office", "--out", str(tmp_path / "o"), "--quiet"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "lights: 5" in result.stdout
    result = run("scene", "office", "--out", tmp_path / "s")
    assert result.returncode == 0 and sorted(os.listdir(tmp_path / "s")) == ["lights.json", "office.ply"]


def test_target_command(tmp_path):
    built = scenes.room()
    v = np.asarray(built.mesh.vertices)
    write_ply(str(tmp_path / "t.ply"), v, np.asarray(built.mesh.faces), {"lux": 1 + v[:, 0]})
    result = run("target", tmp_path / "t.ply", "--target", "vertex:lux", "--out", tmp_path / "o")
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(tmp_path / "o")) == ["samples.csv", "target.png"]


def bad_inputs(tmp_path, room_files):
    """(name, argv, expected message) for every bad input the CLI must explain."""
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing\n")
    nan = tmp_path / "nan.obj"
    nan.write_text("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n")
    garbage = tmp_path / "garbage.ply"
    garbage.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\nproperty float x\nend_header\n\x00")
    lights = json.loads((room_files / "lights.json").read_text())
    no_power = tmp_path / "no_power.json"
    no_power.write_text(json.dumps({"lights": [{k: v for k, v in lights["lights"][0].items() if k != "power"}]}))
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"lights": [dict(lights["lights"][0], normal="down")]}))
    neg = tmp_path / "neg.csv"
    neg.write_text("x,y,z,nx,ny,nz,E\n1,1,0,0,0,1,-3\n")
    nan_csv = tmp_path / "nan.csv"
    nan_csv.write_text("x,y,z,nx,ny,nz,E\n1,1,0,0,0,1,nan\n")
    bad_at = tmp_path / "at.csv"
    bad_at.write_text("x,y,z,nx,ny\n1,1,0,0,0\n")
    L = ["--lights", room_files / "lights.json"]
    mesh = room_files / "room.ply"
    return [
        ("missing mesh", ["simulate", tmp_path / "nope.obj", *L], "nope.obj: mesh file not found"),
        ("empty mesh", ["simulate", empty, *L], "empty.obj: the mesh is empty"),
        ("unreadable mesh", ["simulate", garbage, *L], "garbage.ply: could not be read as a PLY mesh"),
        ("non-finite", ["simulate", nan, *L], "nan.obj: vertex 1 has a non-finite coordinate"),
        ("missing lights", ["simulate", mesh, "--lights", tmp_path / "none.json"], "none.json: lights file not found"),
        ("missing field", ["simulate", mesh, "--lights", no_power], "no_power.json: lights[0].power is missing"),
        ("wrong field", ["simulate", mesh, "--lights", wrong], "wrong.json: lights[0].normal = 'down'; expected a list"),
        ("bad --at", ["simulate", mesh, *L, "--at", bad_at], "at.csv: header lacks column(s) nz"),
        ("negative target", ["target", mesh, "--target", neg], "neg.csv: E is negative at index 0"),
        ("NaN target", ["target", mesh, "--target", nan_csv], "nan.csv: every sample is unpainted"),
        ("missing property", ["target", mesh, "--target", "vertex:lux"], "room.ply: no vertex property 'lux'"),
        ("bad albedo", ["simulate", mesh, *L, "--albedo", "1.5"], "expected a reflectance in [0, 1)"),
        ("maintenance above 1", ["locate", "--direct-only", mesh, "--target", "builtin:office", "--maintenance", "1.5"],
         "--maintenance = 1.5; expected a maintenance factor in (0, 1]"),
        ("maintenance 0", ["simulate", mesh, *L, "--maintenance", "0"], "expected a positive number, got '0'"),
        ("unknown builtin", ["simulate", "builtin:castle"], "unknown built-in scene 'castle'"),
    ]


def test_bad_inputs_give_one_clear_message_and_no_output(tmp_path, room_files, capsys):
    # In-process for speed: an exception escaping main() (a traceback) fails the test.
    for name, argv, message in bad_inputs(tmp_path, room_files):
        out = tmp_path / f"out-{name.replace(' ', '-')}"
        try:
            code = main([str(a) for a in [*argv, "--out", out]])
        except SystemExit as exit_:  # argparse's own usage errors
            code = exit_.code
        err = capsys.readouterr().err
        assert code != 0, name
        assert message in err, (name, err)
        assert not out.exists() or os.listdir(out) == [], name


def test_bad_input_from_the_console_has_no_traceback(tmp_path, room_files):
    result = run("simulate", tmp_path / "nope.obj", "--lights", room_files / "lights.json", "--out", tmp_path / "o")
    assert result.returncode == 2
    assert result.stderr.strip() == f"torchlight: error: {tmp_path / 'nope.obj'}: mesh file not found"
    assert not (tmp_path / "o").exists()


def test_locate_round_trip_through_files(room_files, tmp_path):
    # simulate writes a samples file and a PLY with per-vertex irradiance: both are locate targets.
    sim = tmp_path / "sim"
    assert run("simulate", room_files / "room.ply", "--lights", room_files / "lights.json", "--out", sim,
               "--quiet").returncode == 0
    truth = scenes.room().lights
    for target, mesh in ((sim / "samples.csv", room_files / "room.ply"), ("vertex:irradiance", sim / "irradiance.ply")):
        out = tmp_path / f"loc-{len(os.listdir(tmp_path))}"
        result = run("locate", "--direct-only", mesh, "--target", target, "--power", "100", "--out", out, "--quiet")
        assert result.returncode == 0, result.stderr
        assert sorted(os.listdir(out)) == ["lights.json", "locate.json", "plan.png", "report.json", "report.png", "votes.png"]
        data = json.loads((out / "lights.json").read_text())["lights"]
        assert len(data) == 2 and all({"votes", "plane", "midair"} <= set(d) for d in data)
        found = torch.tensor([d["position"] for d in data])
        assert torch.cdist(truth.position, found).min(1).values.max() < 0.15
        assert "found 2 light(s)" in result.stdout and "contour raster" in result.stdout


def readme_demo_blocks() -> list[list[str]]:
    """The README's and the docs' blocks of what ``torchlight demo`` prints: indented lines after a paragraph
    that names the demo and ends in "prints:"."""
    pages = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "**", "*.md"), recursive=True))
    blocks = []
    for page in pages:
        blocks += demo_blocks(open(page, encoding="utf-8").read().splitlines())
    return blocks


def demo_blocks(lines: list[str]) -> list[list[str]]:
    blocks = []
    for k, line in enumerate(lines):
        if line.rstrip().endswith("prints:") and "torchlight demo" in " ".join(lines[max(0, k - 3):k + 1]):
            block, j = [], k + 1
            while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
                if lines[j].strip():
                    block.append(lines[j][4:])
                j += 1
            blocks.append(block)
    return blocks


def test_demo(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "demo"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "found 5 of 5 lights" in out
    # The README shows what it prints: every line of its demo blocks is a line of the output ("..." stands
    # for what varies: times, lights left out).
    blocks = readme_demo_blocks()
    assert len(blocks) == 3  # the README's painted office, and the docs' painted office and round trip
    printed = out.splitlines()
    for line in (x for block in blocks for x in block if x.strip() != "..."):
        pattern = re.compile(".*".join(re.escape(part) for part in line.split("...")) + "$")
        assert any(pattern.match(p) for p in printed), f"README line not printed by the demo: {line!r}"
    assert {"demo.png", "votes.png", "lights.json", "target.png", "found.png", "simulated.png", "scene.png"} <= set(
        os.listdir(tmp_path / "demo"))
    assert_wrote_names_every_file(out, tmp_path / "demo")


def assert_wrote_names_every_file(printed: str, folder) -> None:
    """The command's ``wrote FOLDER: ...`` line names every file now in ``folder`` (a fresh one), by its
    path in it, and nothing else."""
    lines = [line for line in printed.splitlines() if line.startswith(f"wrote {folder}: ")]
    assert len(lines) == 1, printed
    named = {re.sub(r" \(.*\)$", "", item) for item in re.split(r", (?![^(]*\))", lines[0].split(": ", 1)[1])}
    on_disk = {os.path.relpath(os.path.join(root, name), folder) for root, _, names in os.walk(folder) for name in names}
    assert named == on_disk, (named ^ on_disk)


@pytest.mark.parametrize("command", ["simulate", "target", "paint", "locate-variants"])  # a plain locate: test_demo
def test_every_command_names_every_file_it_wrote(room_files, tmp_path, command):
    out = tmp_path / "out"
    argv = {"simulate": ["simulate", room_files / "room.ply", "--lights", room_files / "lights.json"],
            "target": ["target", "builtin:room", "--target", "builtin:accent"],
            "paint": ["paint", "builtin:room", "--spec", "builtin:accent"],
            "locate-variants": ["locate", "--direct-only", "builtin:room", "--target", "builtin:accent", "--target", "builtin:contradictory"]}[command]
    result = run(*argv, "--out", out, "--quiet")  # --quiet: every command takes it
    assert result.returncode == 0, result.stderr
    assert_wrote_names_every_file(result.stdout, out)


def test_locate_bad_input(room_files, tmp_path, capsys):
    dark = tmp_path / "dark.csv"
    dark.write_text("x,y,z,nx,ny,nz,E\n1,1,0,0,0,1,0\n2,2,0,0,0,1,0\n")
    mesh = room_files / "room.ply"
    cases = [
        (["--target", dark, "--power", "100"], "target is dark everywhere"),
        (["--target", dark, "--power", "0"], "expected a positive number"),
        (["--target", dark, "--power", "100", "--midair", "10"], "outside the scene"),
        (["--target", dark, "--power", "100", "--midair", "2:3"], "expected a height Z or a stack Z0:Z1:STEP"),
        (["--target", dark, "--power", "100", "--midair", "high"], "expected a height Z or a stack Z0:Z1:STEP"),
        (["--target", dark, "--power", "100", "--midair", "1.0:5.0:0.1"], "reaches outside the scene"),
        (["--target", dark, "--power", "100", "--texel", "50"], "larger than the whole scene"),
    ]
    for extra, message in cases:
        out = tmp_path / "o"
        try:
            code = main(["locate", "--direct-only", str(mesh), *map(str, extra), "--out", str(out)])
        except SystemExit as exit_:
            code = exit_.code
        assert code != 0 and message in capsys.readouterr().err, message
        assert not out.exists()


def test_simulate_with_bounces_and_face_albedo(tmp_path, capsys):
    built = scenes.room()
    faces = np.asarray(built.mesh.faces)
    rho = np.full(len(faces), 0.5)
    path = tmp_path / "room.ply"
    write_ply(str(path), np.asarray(built.mesh.vertices), faces, {}, {"rho": rho})
    built.lights.to_json(str(tmp_path / "lights.json"))
    args = ["simulate", str(path), "--lights", str(tmp_path / "lights.json"), "--quiet"]
    assert main([*args, "--out", str(tmp_path / "a"), "--bounces", "4", "--albedo", "face:rho"]) == 0
    out = capsys.readouterr().out
    assert "flux: emitted 200 lm" in out and "4 bounces" in out
    assert main([*args, "--out", str(tmp_path / "b"), "--bounces", "4", "--albedo", "0.5"]) == 0
    capsys.readouterr()
    # The same albedo given per face or for all faces gives the same result.
    a = np.loadtxt(tmp_path / "a" / "samples.csv", delimiter=",", skiprows=1)
    b = np.loadtxt(tmp_path / "b" / "samples.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(a, b, rtol=1e-5)
    direct = np.loadtxt(run_direct(tmp_path, args), delimiter=",", skiprows=1)
    assert (a[:, 6] > direct[:, 6]).mean() > 0.99  # interreflections add light nearly everywhere


def run_direct(tmp_path, args):
    assert main([*args, "--out", str(tmp_path / "c")]) == 0
    return tmp_path / "c" / "samples.csv"


def test_simulate_bad_radiosity_input(tmp_path, capsys):
    built = scenes.room()
    faces = np.asarray(built.mesh.faces)
    path = tmp_path / "room.ply"
    write_ply(str(path), np.asarray(built.mesh.vertices), faces, {}, {"rho": np.full(len(faces), 1.2)})
    built.lights.to_json(str(tmp_path / "lights.json"))
    base = ["simulate", str(path), "--lights", str(tmp_path / "lights.json"), "--out", str(tmp_path / "o")]
    for extra, message in ((["--albedo", "1.5", "--bounces", "2"], "--albedo = 1.5; expected a reflectance in [0, 1)"),
                           (["--albedo", "-0.2"], "--albedo = -0.2; expected a reflectance in [0, 1)"),
                           (["--bounces", "-1"], "bounces = -1; expected a whole number >= 0"),
                           (["--albedo", "face:rho", "--bounces", "2"], "face property 'rho': face 0 has reflectance"),
                           (["--albedo", "face:paint"], "no face property 'paint' (face properties: rho)")):
        assert main([*base, *extra]) == 2
        assert message in capsys.readouterr().err, message
        assert not (tmp_path / "o").exists()


def test_locate_reads_a_target_as_direct_light_when_told(room_files, tmp_path, capsys):
    sim = tmp_path / "sim"
    assert main(["simulate", str(room_files / "room.ply"), "--lights", str(room_files / "lights.json"), "--quiet",
                 "--out", str(sim)]) == 0
    for extra, says in ((["--direct-only"], "(--direct-only)"), (["--albedo", "0.5", "--bounces", "0"], "(--bounces 0)")):
        capsys.readouterr()
        assert main(["locate", str(room_files / "room.ply"), "--target", str(sim / "samples.csv"), "--power", "100",
                     "--out", str(tmp_path / "direct"), "--quiet", *extra]) == 0
        out = capsys.readouterr().out
        assert f"target read as direct light only {says}" in out and "outer pass" not in out
        found = json.loads((tmp_path / "direct" / "lights.json").read_text())["lights"]
        assert len(found) == 2
    assert main(["locate", str(room_files / "room.ply"), "--target", str(sim / "samples.csv"), "--direct-only",
                 "--bounces", "2", "--out", str(tmp_path / "both")]) == 2
    assert "--direct-only and --bounces 2 contradict each other" in capsys.readouterr().err


def test_locate_with_bounces(room_files, tmp_path, capsys):
    sim = tmp_path / "sim"
    base = ["--lights", str(room_files / "lights.json"), "--quiet", "--albedo", "0.5"]
    assert main(["simulate", str(room_files / "room.ply"), *base, "--out", str(sim), "--bounces", "8"]) == 0
    capsys.readouterr()
    # --albedo without --bounces: the target is total light, interreflections taken out (all bounces).
    assert main(["locate", str(room_files / "room.ply"), "--target", str(sim / "samples.csv"), "--power", "100",
                 "--out", str(tmp_path / "found"), "--albedo", "0.5", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "target read as the finished room's light: direct and 8 interreflected bounces at albedo 0.5" in out
    assert "outer pass 1:" in out and "forward error with interreflections" in out
    found = torch.tensor([d["position"] for d in json.loads((tmp_path / "found" / "lights.json").read_text())["lights"]])
    assert len(found) == 2
    assert torch.cdist(scenes.room().lights.position, found).min(1).values.max() < 0.15
    # The report judges the lights' total light against the total target (not its direct part): the
    # loop's last forward error, at the same samples.
    last = [line for line in out.splitlines() if line.startswith("outer pass")][-1]
    loop = float(last.split(",")[-1].split("%")[0].split()[-1]) / 100
    report = json.loads((tmp_path / "found" / "report.json").read_text())
    assert report["error"] < 0.05 and report["error"] == pytest.approx(loop, abs=0.01)


def test_locate_without_power_and_lights_of_different_power(tmp_path, capsys):
    # A room lit by a 60 W and a 150 W light; no --power: the command chooses one and fits each light's own.
    built = scenes.room()
    built.mesh.export(tmp_path / "room.ply")
    truth = built.lights
    truth.power = torch.tensor([60.0, 150.0])
    truth.to_json(str(tmp_path / "truth.json"))
    assert main(["simulate", str(tmp_path / "room.ply"), "--lights", str(tmp_path / "truth.json"), "--quiet",
                 "--out", str(tmp_path / "sim")]) == 0
    capsys.readouterr()
    assert main(["locate", "--direct-only", str(tmp_path / "room.ply"), "--target", str(tmp_path / "sim" / "samples.csv"),
                 "--out", str(tmp_path / "found"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "chosen (no --power)" in out and "forward error at each power tried" in out
    lights = json.loads((tmp_path / "found" / "lights.json").read_text())["lights"]
    summary = json.loads((tmp_path / "found" / "locate.json").read_text())
    assert summary["power_choice"]["power"] == summary["params"]["power"]
    assert len(summary["power_choice"]["sweep"]) >= 2
    found = torch.tensor([d["position"] for d in lights])
    power = torch.tensor([d["power"] for d in lights])
    d = torch.cdist(truth.position, found)
    assert len(lights) == 2 and float(d.min(1).values.max()) < 0.15
    order = d.argmin(1)
    torch.testing.assert_close(power[order], truth.power, rtol=0.1, atol=0)
    # --same-power keeps every light at the standard power.
    assert main(["locate", "--direct-only", str(tmp_path / "room.ply"), "--target", str(tmp_path / "sim" / "samples.csv"),
                 "--out", str(tmp_path / "same"), "--power", "100", "--same-power", "--quiet"]) == 0
    same = json.loads((tmp_path / "same" / "lights.json").read_text())["lights"]
    assert all(entry["power"] == 100.0 for entry in same)


def test_locate_with_the_papers_ellipses(room_files, tmp_path, capsys):
    from torchlight import ops
    from torchlight.cli import parser

    assert parser.CONTOUR_MODES is ops.CONTOUR_MODES  # the parser offers the modes LocateParams accepts: one copy
    sim = tmp_path / "sim"
    assert main(["simulate", str(room_files / "room.ply"), "--lights", str(room_files / "lights.json"), "--out", str(sim),
                 "--quiet"]) == 0
    for mode in ("ellipse", "ellipse-fit"):
        out = tmp_path / mode
        assert main(["locate", "--direct-only", str(room_files / "room.ply"), "--target", str(sim / "samples.csv"), "--power", "100",
                     "--contour", mode, "--out", str(out), "--quiet"]) == 0
        assert json.loads((out / "locate.json").read_text())["params"]["contour"] == mode
        found = torch.tensor([d["position"] for d in json.loads((out / "lights.json").read_text())["lights"]])
        assert len(found) == 2 and torch.cdist(scenes.room().lights.position, found).min(1).values.max() < 0.15
    with pytest.raises(SystemExit):
        main(["locate", "--direct-only", str(room_files / "room.ply"), "--target", str(sim / "samples.csv"), "--contour", "spline"])


def test_rough_edges_end_in_one_line_before_any_work(room_files, tmp_path):
    # --out naming a file, or a folder under a file: refused before the work, one line, exit 2.
    (tmp_path / "taken").write_text("a file")
    for out in (tmp_path / "taken", tmp_path / "taken" / "inside"):
        result = run("simulate", room_files / "room.ply", "--lights", room_files / "lights.json", "--out", out)
        assert result.returncode == 2 and "Traceback" not in result.stderr and "--out" in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    assert (tmp_path / "taken").read_text() == "a file"
    # A texel that would not fit in memory: refused with the size that would, nothing allocated or written.
    result = run("simulate", room_files / "room.ply", "--lights", room_files / "lights.json", "--texel", "1e-4",
                 "--out", tmp_path / "tiny")
    assert result.returncode == 2 and "a texel of at least" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "tiny").exists()
    # So for every option that sizes the work: gather rays, vote points.
    for args, fits in ((["simulate", room_files / "room.ply", "--lights", room_files / "lights.json", "--bounces", "1",
                         "--rays-per-patch", "1000000000"], "rays per patch fit"),
                       (["locate", "--direct-only", "builtin:office", "--target", "builtin:office", "--power", "100",
                         "--density", "1e8"], "a density of at most")):
        result = run(*args, "--out", tmp_path / "big")
        assert result.returncode == 2 and fits in result.stderr and "Traceback" not in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / "big").exists()


def test_lights_outside_the_scene_are_warned_about(room_files, tmp_path):
    lights = json.loads((room_files / "lights.json").read_text())
    lights["lights"][0]["position"] = [600.0, 200.0, 300.0]  # centimetres given as metres
    (tmp_path / "far.json").write_text(json.dumps(lights))
    result = run("simulate", room_files / "room.ply", "--lights", tmp_path / "far.json", "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    warnings = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "lights[0]" in warnings[0] and "outside the scene's bounds" in warnings[0]


def test_no_progress_bars_into_a_log(tmp_path):
    # Not a terminal (a pipe, as in a log): no bar at all, not even without --quiet.
    result = run("locate", "--direct-only", "builtin:office", "--target", "builtin:office", "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    assert "%|" not in result.stderr and "chunk" not in result.stderr and "voting" not in result.stderr, result.stderr


@pytest.mark.parametrize("command, bar", [
    (["locate", "builtin:office", "--target", "builtin:office"], "locate"),
    (["simulate", "builtin:office", "--bounces", "2"], "simulate"),
])
def test_one_progress_bar_on_a_terminal(tmp_path, command, bar):
    # On a terminal (a pseudo-terminal here): one bar for the whole run, not one per inner loop.
    text = on_a_terminal([*command, "--out", str(tmp_path / "out")])
    bars = {line.split(":")[0].split("(")[0].strip() for line in text.replace("\r", "\n").splitlines() if "%|" in line}
    assert bars == {bar}, bars  # only the run's bar: no voting, shadow-ray or gather bars


def test_variants_share_one_progress_bar_and_print_after_it(tmp_path):
    # Two variants in one run: one bar that never goes back (not a bar per variant, each from 0 %), naming
    # the variant it is on; what the variants print comes once the bar is gone, not through it.
    text = on_a_terminal(["locate", "--direct-only", "builtin:room", "--target", "builtin:accent", "--target", "builtin:contradictory",
                          "--out", str(tmp_path / "out")])
    lines = [line for line in text.replace("\r", "\n").splitlines() if "%|" in line]
    percent = [int(re.search(r"(\d+)%\|", line).group(1)) for line in lines]
    assert percent == sorted(percent) and percent[-1] == 100, percent
    named = {re.search(r"\((\w+): ", line).group(1) for line in lines if re.search(r"\((\w+): ", line)}
    assert named and named <= {"accent", "contradictory"}, lines
    assert text.rindex("%|") < text.index("variant 1 of 2") < text.index("variant 2 of 2") < text.rindex("found "), text


def on_a_terminal(arguments: list[str]) -> str:
    """What ``torchlight ARGUMENTS`` writes to a pseudo-terminal (its stdout and stderr), having exited 0."""
    import pty

    command = [sys.executable, "-m", "torchlight.cli", *arguments]
    pid, fd = pty.fork()
    if pid == 0:  # the child: its stdout and stderr are the terminal
        os.execv(sys.executable, command)
    output = b""
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:
            break
        if not chunk:
            break
        output += chunk
    _, status = os.waitpid(pid, 0)
    text = output.decode(errors="replace")
    assert os.waitstatus_to_exitcode(status) == 0, text
    return text


def test_locate_variants_in_one_run_write_what_each_run_alone_writes(room_files, tmp_path, capsys):
    # A designer's variants of one room (two paint specs and a simulated target), located in one run with the
    # scene built once: each subfolder holds byte for byte what the variant's own run writes.
    sim = tmp_path / "sim"
    assert main(["simulate", "builtin:room", "--lights", str(room_files / "lights.json"), "--quiet",
                 "--out", str(sim)]) == 0
    targets = ["builtin:accent", "builtin:contradictory", str(sim / "samples.csv")]
    capsys.readouterr()
    assert main(["locate", "--direct-only", "builtin:room", *[a for t in targets for a in ("--target", t)],
                 "--out", str(tmp_path / "all"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert out.count("variant ") == 3 and f"variant 3 of 3: {targets[2]}" in out
    assert sorted(os.listdir(tmp_path / "all")) == ["accent", "contradictory", "samples"]
    for k, (target, name) in enumerate(zip(targets, ["accent", "contradictory", "samples"])):
        alone = tmp_path / f"alone{k}"
        assert main(["locate", "--direct-only", "builtin:room", "--target", target, "--out", str(alone), "--quiet"]) == 0
        for file in ("lights.json", "report.json", "report.png", "votes.png"):
            assert (tmp_path / "all" / name / file).read_bytes() == (alone / file).read_bytes(), (name, file)
        said = json.loads((tmp_path / "all" / name / "locate.json").read_text())["target"]
        assert said == (target if target.startswith("builtin:") else os.path.abspath(target))
    # Run again into the same folder: the variants' files are replaced.
    assert main(["locate", "--direct-only", "builtin:room", *[a for t in targets[:2] for a in ("--target", t)],
                 "--out", str(tmp_path / "all"), "--quiet"]) == 0
    assert sorted(os.listdir(tmp_path / "all" / "accent")) == sorted(os.listdir(tmp_path / "alone0"))


def test_locate_variants_are_all_read_before_any_is_located(room_files, tmp_path, capsys):
    sim = tmp_path / "sim"
    assert main(["simulate", str(room_files / "room.ply"), "--lights", str(room_files / "lights.json"), "--quiet",
                 "--out", str(sim)]) == 0
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "samples.csv").write_bytes((sim / "samples.csv").read_bytes())
    (tmp_path / "bad.csv").write_text("x,y,z,nx,ny,nz,E\n1,2,3,0,0,1,oops\n")
    cases = [([str(sim / "samples.csv"), str(tmp_path / "other" / "samples.csv")], "writes to the same folder (samples)"),
             ([str(sim / "samples.csv"), str(tmp_path / "bad.csv")], "bad.csv"),
             ([str(sim / "samples.csv"), str(tmp_path / "missing.csv")], "missing.csv: samples file not found")]
    for targets, message in cases:
        capsys.readouterr()
        code = main(["locate", "--direct-only", str(room_files / "room.ply"), *[a for t in targets for a in ("--target", t)],
                     "--power", "100", "--out", str(tmp_path / "o"), "--quiet"])
        assert code == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
        assert not (tmp_path / "o").exists()  # not even the good variant's files


def test_an_output_name_taken_by_a_folder_stops_the_run_before_anything_moves(room_files, tmp_path, capsys):
    out = tmp_path / "out"
    (out / "render.png").mkdir(parents=True)  # a folder where simulate writes a file
    (out / "samples.csv").write_text("from an earlier run")
    code = main(["simulate", str(room_files / "room.ply"), "--lights", str(room_files / "lights.json"), "--quiet",
                 "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{out / 'render.png'} is a folder, where this run writes a file" in err, err
    # Nothing moved: the earlier file is as it was, no new file is there, no staging folder is left.
    assert sorted(os.listdir(out)) == ["render.png", "samples.csv"]
    assert (out / "samples.csv").read_text() == "from an earlier run" and os.listdir(out / "render.png") == []


@pytest.mark.parametrize("thread", [False, True])
def test_the_command_ends_with_its_output_flushed_its_exit_handlers_run_and_its_status(tmp_path, thread):
    # torchlight.cli.run ends the process without the interpreter's teardown: everything printed (more
    # than a pipe's buffer) must still arrive, exit handlers run, the status be main's; with a non-daemon
    # thread still running it exits normally and waits for it.
    marker = tmp_path / "thread.txt"
    code = ("import atexit, sys, threading, time\n"
            "import torchlight.cli as cli\n"
            "def main():\n"
            "    print('x' * 200000)\n"
            f"    if {thread}:\n"
            "        threading.Thread(target=lambda: (time.sleep(0.5), open(sys.argv[1], 'w').write('done'))).start()\n"
            "    return 3\n"
            "cli.main = main\n"
            "atexit.register(lambda: print('exit handlers ran'))\n"
            "cli.run()\n")
    done = subprocess.run([sys.executable, "-c", code, str(marker)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 3, done.stderr[-2000:]
    assert done.stdout == "x" * 200000 + "\nexit handlers ran\n"
    assert done.stderr == ""
    assert marker.exists() == thread and (not thread or marker.read_text() == "done")
