"""Property-based tests (hypothesis): random malformed lights files, paint specs, samples files and meshes
fed to the loaders and to the CLI. Whatever comes in, the answer is the thing read or one
TorchlightError; through the CLI, exit 0, or exit 2 with one line on stderr and nothing written."""
import json
import os
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from torchlight.cli import main
from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights
from torchlight.intent.paint import PaintSpec
from torchlight.intent.samples import read_samples
from torchlight.examples import scenes
from torchlight.scene import Scene
from torchlight.scene.mesh import load_mesh

# Derandomized and without an examples database: the same inputs on every run and machine, no files left.
SETTINGS = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
FIELDS = ["position", "normal", "power", "size", "votes", "plane", "midair", "aim", "luminaire", "lights", "rules",
          "select", "level", "min", "max", "units", "name", "faces", "part", "plane_normal", "height"]

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(alphabet=string.printable, max_size=8))
json_values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(FIELDS), inner, max_size=5)), max_leaves=20)


def light_entries():
    """Mostly well-formed lights with one field broken, or arbitrary JSON."""
    good = {"position": [1.0, 1.0, 2.9], "normal": [0, 0, -1], "power": 100.0, "size": 0.2}
    broken = st.builds(lambda key, value: {**good, key: value}, st.sampled_from(sorted(good) + ["plane", "midair", "aim"]),
                       json_values)
    return st.one_of(st.builds(lambda e: {"lights": e}, st.lists(st.one_of(st.just(good), broken), max_size=3)),
                     json_values)


@pytest.fixture(scope="module")
def room():
    return Scene.from_mesh(scenes.room().mesh)


def one_error_or_value(read):
    try:
        return read()
    except TorchlightError as error:
        assert str(error) and "\n" not in str(error).strip(), repr(error)
        return None


@SETTINGS
@given(data=light_entries())
def test_lights_files_are_read_or_refused_in_one_line(data):
    one_error_or_value(lambda: Lights.from_dict(data, "fuzz.json"))


@SETTINGS
@given(data=st.one_of(json_values, st.builds(lambda rules: {"rules": rules}, st.lists(json_values, max_size=3)),
                      st.builds(lambda select, level: {"rules": [{"select": select, "level": level}]}, json_values,
                                json_values)))
def test_paint_specs_are_read_or_refused_in_one_line(room, data):
    one_error_or_value(lambda: PaintSpec(room, data, where="fuzz.json"))


@SETTINGS
@given(rows=st.lists(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                                        st.text(alphabet=string.printable, max_size=5)), max_size=9), max_size=6),
       header=st.sampled_from(["x,y,z,nx,ny,nz,E", "x,y,z,nx,ny,nz,E,E_min,E_max,weight", "x,y,z,E", ""]))
def test_samples_files_are_read_or_refused_in_one_line(tmp_path_factory, rows, header):
    path = tmp_path_factory.mktemp("samples") / "fuzz.csv"
    path.write_text("\n".join([header] + [",".join(r) for r in rows]) + "\n")
    one_error_or_value(lambda: read_samples(str(path)))


@SETTINGS
@given(kind=st.sampled_from(["ply", "obj", "stl", "off"]), body=st.one_of(
    st.binary(max_size=200),
    st.lists(st.sampled_from(["v 0 0 0", "v 1 0 0", "v 0 1 0", "v nan 0 0", "f 1 2 3", "f 1 2 9", "f 1 1 1",
                              "ply", "format ascii 1.0", "element vertex 3", "property float x", "end_header",
                              "OFF", "3 1 0", "0 0 0", "3 0 1 2", "solid x", "endsolid"]),
             max_size=12).map(lambda lines: "\n".join(lines).encode())))
def test_meshes_are_read_or_refused_in_one_line(tmp_path_factory, kind, body):
    path = tmp_path_factory.mktemp("mesh") / f"fuzz.{kind}"
    path.write_bytes(body)
    one_error_or_value(lambda: load_mesh(str(path)))


def cli_answers_whole_or_in_one_line(capsys, argv, out) -> int:
    """Runs the CLI: exit 0 with its outputs, or exit 2 with one ``torchlight: error:`` line and no ``out``."""
    code = main(argv)
    err = capsys.readouterr().err
    assert code in (0, 2)
    if code == 2:
        lines = [line for line in err.splitlines() if line.strip() and "warning" not in line]
        assert len(lines) == 1 and lines[0].startswith("torchlight: error: "), err
        assert not os.path.exists(out)
    return code


CLI = settings(SETTINGS, max_examples=12)


@CLI
@given(data=light_entries())
def test_the_cli_refuses_bad_lights_in_one_line_and_writes_nothing(tmp_path_factory, capsys, data):
    folder = tmp_path_factory.mktemp("cli")
    (folder / "lights.json").write_text(json.dumps(data, allow_nan=True))
    out = folder / "out"
    argv = ["simulate", "builtin:room", "--lights", str(folder / "lights.json"), "--out", str(out), "--quiet"]
    if cli_answers_whole_or_in_one_line(capsys, argv, out) == 0:
        assert sorted(os.listdir(out)) == ["irradiance.ply", "render.png", "samples.csv"]
        assert np.isfinite(np.loadtxt(out / "samples.csv", delimiter=",", skiprows=1)).all()


@CLI
@given(data=st.one_of(json_values, st.builds(lambda select, level: {"rules": [{"select": select, "level": level}]},
                                             json_values, json_values)))
def test_the_cli_refuses_bad_paint_specs_in_one_line_and_writes_nothing(tmp_path_factory, capsys, data):
    folder = tmp_path_factory.mktemp("cli")
    (folder / "paint.json").write_text(json.dumps(data, allow_nan=True))
    out = folder / "out"
    cli_answers_whole_or_in_one_line(capsys, ["paint", "builtin:room", "--spec", str(folder / "paint.json"),
                                              "--out", str(out)], out)


@CLI
@given(rows=st.lists(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                                        st.text(alphabet=string.printable, max_size=5)), max_size=9), max_size=4))
def test_the_cli_refuses_bad_samples_in_one_line_and_writes_nothing(tmp_path_factory, capsys, rows):
    folder = tmp_path_factory.mktemp("cli")
    (folder / "samples.csv").write_text("\n".join(["x,y,z,nx,ny,nz,E"] + [",".join(r) for r in rows]) + "\n")
    out = folder / "out"
    cli_answers_whole_or_in_one_line(capsys, ["target", "builtin:room", "--target", str(folder / "samples.csv"),
                                              "--out", str(out)], out)
