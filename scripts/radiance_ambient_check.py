#!/usr/bin/env python
"""How converged are Radiance's ambient settings? The room with a desk (two 100 W lights, rho = 0.5),
torchlight's 2-bounce radiosity against `rtrace -I -ab 2` with the given settings.

    python scripts/radiance_ambient_check.py [--ad 256] [--as 128] [--aa 0.15] [--ar 64] [--points 1000]

The test (tests/test_radiance.py) uses the defaults; finer settings (e.g. --ad 512 --as 256 --aa 0.1
--ar 128, about a minute; --ad 1024 --as 512 --aa 0.05 --ar 256, about 5 minutes) should give nearly
the same mean difference if the defaults are converged.
"""
import argparse
import sys
import time

from torchlight.examples import scenes
from torchlight.forward.lights import Lights
from torchlight.io.radiance import compare_irradiance, print_comparison
from torchlight.forward.radiosity import simulate
from torchlight.inverse.sampling import uniform_surface_points
from torchlight.scene import Scene


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ad", default="256")
    parser.add_argument("--as", dest="as_", default="128")
    parser.add_argument("--aa", default="0.15")
    parser.add_argument("--ar", default="64")
    parser.add_argument("--points", type=int, default=1000)
    args = parser.parse_args()
    built = scenes.room_with_desk()
    scene = Scene.from_mesh(built.mesh)
    lights = Lights.create(built.lights.position + 1e-3 * built.lights.normal, built.lights.normal, built.lights.power,
                           built.lights.size)
    sim = simulate(scene, lights, bounces=2, albedo=0.5, progress=False)
    points, normals = uniform_surface_points(scene, args.points, seed=5)  # the test's probes
    ours = sim.at(points, normals).numpy()
    points, normals = points.numpy(), normals.numpy()
    params = ["-ab", "2", "-ad", args.ad, "-as", args.as_, "-aa", args.aa, "-ar", args.ar, "-lw", "1e-6", "-ds", "0.01",
              "-dj", "0", "-dt", "0", "-dc", "1", "-dr", "0", "-st", "0", "-n", "2"]
    t = time.perf_counter()
    comparison = compare_irradiance(scene, lights, ours, points, normals, albedo=0.5, params=params)
    print_comparison(comparison, f"Radiance {' '.join(params[:10])} vs torchlight (2 bounces)")
    print(f"rtrace took {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
