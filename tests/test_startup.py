"""What start-up and the scene build skip or do faster changes nothing else: ``import torchlight`` leaves
its host's interpreter as it was, open3d loads where a ray is first cast (torchlight._open3d), the
command's collector keeps working with its imports frozen (torchlight.cli.collector), and rows group as
np.unique groups them (torchlight.scene.rows)."""
import os
import subprocess
import sys

import numpy as np
import pytest

from torchlight.scene.rows import unique_rows


def printed(code: str) -> list[str]:
    """The words a fresh interpreter running ``code`` prints (it must exit 0)."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.split()


def test_import_changes_nothing_in_the_host_interpreter():
    # A library import must leave its host (a notebook, the studio, a user's script) as it was: no import
    # hooks, the collector as the host set it, nothing frozen, and neither torch nor open3d loaded yet.
    code = ("import gc, sys\n"
            "hooks = list(sys.meta_path)\n"
            "import torchlight\n"
            "print(sys.meta_path == hooks, gc.isenabled(), gc.get_freeze_count(), 'torch' in sys.modules,\n"
            "      'open3d' in sys.modules)\n"
            "print(torchlight.Scene.__module__, 'torch' in sys.modules, sys.meta_path == hooks)\n")
    assert printed(code) == ["True", "True", "0", "False", "False", "torchlight.scene.scene", "True", "True"]


def test_open3d_loads_where_a_ray_is_first_cast_and_is_the_real_module_for_every_importer():
    # import torchlight and the CLI's parser load no open3d (its 800 MB library: about 0.35 s); the first
    # scene build does, the normal way: every open3d module in sys.modules is a plain module, none is
    # torchlight's, and a later ``import open3d`` by anyone is the one torchlight uses.
    code = ("import sys, torchlight, torchlight.cli.parser\n"
            "from torchlight.forward.visibility import segments_visible\n"
            "print('open3d' in sys.modules)\n"
            "from torchlight.scene import Scene\n"
            "from torchlight.examples import scenes\n"
            "scene = Scene.from_mesh(scenes.get('room').mesh)\n"
            "import types, open3d, open3d.visualization\n"
            "from torchlight._open3d import load, o3d\n"
            "loaded = {k: m for k, m in sys.modules.items() if k.split('.')[0] == 'open3d'}\n"
            "print('open3d' in sys.modules, load() is open3d, o3d.core is open3d.core,\n"
            "      all(type(m) is types.ModuleType for m in loaded.values()) and not any(\n"
            "          type(m).__module__.startswith('torchlight') for m in sys.modules.values()),\n"
            "      callable(open3d.visualization.draw_geometries))\n")
    assert printed(code) == ["False", "True", "True", "True", "True", "True"]


def test_open3d_imported_first_by_the_caller_is_the_one_torchlight_uses():
    code = ("import sys, open3d, torchlight\n"
            "from torchlight._open3d import load, o3d\n"
            "print(load() is open3d, o3d.core is open3d.core)\n")
    assert printed(code) == ["True", "True"]


def test_the_command_freezes_its_imports_unless_told_not_to():
    # The torchlight command (torchlight.cli.run, which owns its process) imports its modules with the
    # collector paused and then frozen; TORCHLIGHT_GC=normal leaves the collector as Python set it; a
    # process that turned it off keeps it off with nothing frozen. Either way it still collects.
    code = ("import gc, sys\n"
            "if sys.argv[1] == 'off':\n"
            "    gc.disable()\n"
            "import torchlight.cli as cli\n"
            "def main():\n"
            "    cycle = []; cycle.append(cycle); del cycle\n"
            "    print(gc.isenabled(), gc.get_freeze_count() > 100_000, 'torch' in sys.modules, gc.collect() >= 1)\n"
            "    return 0\n"
            "cli.main = main\n"
            "cli.run()\n")
    cases = {("on", ""): ["True", "True", "True", "True"], ("on", "normal"): ["True", "False", "True", "True"],
             ("off", ""): ["False", "False", "True", "True"]}
    for (state, switch), want in cases.items():
        env = {**os.environ, "TORCHLIGHT_GC": switch}
        out = subprocess.run([sys.executable, "-c", code, state], capture_output=True, text=True, timeout=120, env=env)
        assert out.returncode == 0, out.stderr[-2000:]
        assert out.stdout.split() == want, (state, switch)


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


def test_the_command_runs_open3d_viewers_only_where_used():
    # The torchlight command (it owns its process) defers open3d.visualization (dash and plotly: 0.4 s):
    # its rays and tensors work without it having run; asked for a name, it runs in place and is then the
    # plain module, with open3d's viewers, and open3d.visualization is the module in sys.modules.
    code = ("import sys, types\n"
            "import torchlight.cli as cli\n"
            "def main():\n"
            "    from torchlight.scene import Scene\n"
            "    from torchlight.examples import scenes\n"
            "    Scene.from_mesh(scenes.get('room').data)\n"
            "    import open3d\n"
            "    print('dash' in sys.modules, type(sys.modules['open3d.visualization']) is types.ModuleType)\n"
            "    draw = open3d.visualization.draw_geometries\n"
            "    import open3d.visualization.rendering\n"
            "    print(callable(draw), 'dash' in sys.modules, type(open3d.visualization) is types.ModuleType,\n"
            "          open3d.visualization is sys.modules['open3d.visualization'], hasattr(open3d.visualization, 'gui'))\n"
            "    return 0\n"
            "cli.main = main\n"
            "cli.run()\n")
    assert printed(code) == ["False", "False", "True", "True", "True", "True", "True"]
