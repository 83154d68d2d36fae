"""What start-up and the scene build skip or do faster gives the same answers: open3d loads where a
ray is first cast and its viewers only when used (torchlight._open3d), the collector keeps working with
the imports frozen, and rows group as np.unique groups them (torchlight.scene.rows)."""
import subprocess
import sys

import numpy as np
import pytest

from torchlight.scene.rows import unique_rows


def test_import_leaves_open3d_until_a_ray_is_cast_and_its_viewers_until_they_are_used():
    # import torchlight and the CLI's parser load no open3d (its 800 MB library: about 0.35 s); the first
    # scene build does, without the viewers' dash and plotly, which load when a viewer is asked for.
    code = ("import sys, torchlight, torchlight.cli\n"
            "from torchlight.forward.visibility import segments_visible\n"
            "print('open3d' in sys.modules, 'dash' in sys.modules)\n"
            "from torchlight.scene import Scene\n"
            "from torchlight.examples import scenes\n"
            "scene = Scene.from_mesh(scenes.get('room').mesh)\n"
            "print('open3d' in sys.modules, 'dash' in sys.modules, 'plotly' in sys.modules)\n"
            "import open3d as o3d\n"
            "print(callable(o3d.visualization.draw_geometries), 'open3d.visualization.draw_plotly' in sys.modules)\n"
            "from open3d.visualization import draw_plotly\n"
            "import open3d.visualization as v\n"
            "print(callable(draw_plotly), v is o3d.visualization)\n")
    star = ("import sys, torchlight\n"
            "from torchlight._open3d import load\n"
            "load()\n"
            "from open3d.visualization import *\n"
            "print(callable(draw_geometries), 'open3d.visualization.draw_plotly' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["False", "False", "True", "False", "False", "True", "True", "True", "True"]
    out = subprocess.run([sys.executable, "-c", star], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True", "True"]


def test_open3d_imported_first_by_the_caller_is_the_one_torchlight_uses():
    # Whoever imports open3d first gets all of it (no stand-in); torchlight's handle then names that module.
    code = ("import sys, open3d, torchlight\n"
            "from torchlight._open3d import load, o3d\n"
            "print(load() is open3d, o3d.core is open3d.core, 'dash' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True", "True", "True"]


def test_import_leaves_the_collector_on_with_the_imports_frozen():
    # Frozen, the collector's first collections no longer walk the objects torch's import made (about
    # 0.25 s of the floor grid's locate command); a process that turned it off keeps it off and nothing
    # frozen.
    code = ("import gc, sys\n"
            "if sys.argv[1] == 'off':\n"
            "    gc.disable()\n"
            "import torchlight\n"
            "cycle = []; cycle.append(cycle); del cycle\n"
            "print(gc.isenabled(), gc.get_freeze_count() > 100_000, gc.collect() >= 1)\n")
    for state, want in (("on", ["True", "True", "True"]), ("off", ["False", "False", "True"])):
        out = subprocess.run([sys.executable, "-c", code, state], capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr[-2000:]
        assert out.stdout.split() == want, state


@pytest.mark.parametrize("seed", range(4))
def test_unique_rows_is_numpys_unique_over_rows(seed):
    rng = np.random.default_rng(seed)
    cases = [rng.integers(-3, 4, (2000, 3)),  # many repeats
             np.round(rng.normal(size=(1500, 9)) * 2) * rng.choice([-1.0, 1.0], (1500, 9)),  # floats, -0.0
             rng.integers(0, 1 << 40, (1000, 9)),  # ranks that would overflow one int64 key
             rng.integers(0, 5, (1, 4)), np.zeros((0, 2), dtype=np.int64),
             np.array([[1.0, np.nan], [1.0, np.nan], [0.0, 2.0]])]
    cases[2][500:] = cases[2][:500]
    for rows in cases:
        want, want_inverse = np.unique(rows, axis=0, return_inverse=True)
        got, inverse = unique_rows(rows)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(inverse, want_inverse.reshape(-1))
