"""The ``torchlight`` command line: every command's arguments (the docs' CLI reference is read from here)."""
from __future__ import annotations

import argparse

from torchlight.cli.arguments import ALL_BOUNCES, TARGET_HELP, mesh_arguments, port, positive, run_arguments
from torchlight.cli.demo import cmd_demo
from torchlight.cli.diagnose import cmd_diagnose
from torchlight.cli.export import cmd_export
from torchlight.cli.locate import cmd_locate
from torchlight.cli.paint import cmd_paint, cmd_target
from torchlight.cli.scenes import cmd_scene, cmd_scenes
from torchlight.cli.simulate import cmd_simulate
from torchlight.cli.studio import cmd_studio
from torchlight.inverse.params import LAYOUTS, LocateParams
from torchlight.ops import CONTOUR_MODES
from torchlight.units import LENGTH_UNITS


D = LocateParams()  # the defaults of a locate run, which its options show and default to


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (which argument, what was expected, where the
    options are listed) and exit status 2, as every other bad input's: not the whole usage text."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} ({self.prog} --help lists the options)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="torchlight", description="Inverse lighting by voting, and forward simulation.")
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="direct illumination of a mesh by lights: irradiance.ply, samples.csv, render.png")
    sim.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    sim.add_argument("--lights", help="lights.json (optional for builtin: scenes)")
    sim.add_argument("--out", required=True, help="output folder")
    sim.add_argument("--at", help="CSV of points x,y,z,nx,ny,nz: samples.csv then holds E at these, in order")
    sim.add_argument("--albedo", default=None, help="surface reflectance in [0, 1), or face:NAME for a per-face PLY property "
                                                    "(default: the mesh's materials where it has them, else 0.7)")
    sim.add_argument("--reflectance", action="append", metavar="CLASS=R",
                     help="a reflectance for a class of surface: ceiling, walls, floor, furniture or part:NAME (repeatable; "
                          "over the mesh's materials and the defaults 0.7, 0.5, 0.2, 0.5)")
    sim.add_argument("--bounces", type=int, default=0, help="interreflected bounces (0 = direct light only)")
    sim.add_argument("--patch-texels", type=positive(int), default=4, help="patch edge for the indirect part, texels (4)")
    sim.add_argument("--rays-per-patch", type=positive(int), default=256, help="gather rays per patch (256)")
    sim.add_argument("--light-size", type=positive(float), help="edge of every light square, m (default: lights.json, else 0.2)")
    sim.add_argument("--luminaire", metavar="FILE", help="every light is this luminaire (an .ies or .ldt file), aimed "
                                                          "along its normal, C = 0 along its aim (lights.json) or the plane; "
                                                          "a light without power in lights.json emits the file's candela")
    sim.add_argument("--samples-per-side", type=positive(int), default=3, help="quadrature nodes per light edge (3)")
    sim.add_argument("--maintenance", type=positive(float), default=1.0, metavar="MF",
                     help="maintenance factor (e.g. 0.8): the lights' power is initial flux, the light written "
                          "maintained, MF times theirs (1: none)")
    mesh_arguments(sim)
    run_arguments(sim)
    sim.set_defaults(func=cmd_simulate)

    tgt = sub.add_parser("target", help="look a target up on the atlas: samples.csv and target.png")
    tgt.add_argument("mesh", help="mesh file or builtin:NAME")
    tgt.add_argument("--target", required=True, help=TARGET_HELP)
    tgt.add_argument("--out", required=True, help="output folder")
    tgt.add_argument("--albedo", default="0.7",
                     help="reflectance in (0, 1), or face:NAME, converting painted colours to irradiance (0.7)")
    mesh_arguments(tgt)
    run_arguments(tgt, bars=False)
    tgt.set_defaults(func=cmd_target)

    pnt = sub.add_parser("paint", help="apply a paint spec to a mesh: samples.csv, painted.ply, target.png")
    pnt.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    pnt.add_argument("--spec", required=True, help="paint spec .json (see torchlight.intent.paint) or builtin:NAME")
    pnt.add_argument("--out", required=True, help="output folder")
    mesh_arguments(pnt)
    run_arguments(pnt, bars=False)
    pnt.set_defaults(func=cmd_paint)

    scn = sub.add_parser("scene", help="write a built-in scene as PLY + lights.json")
    scn.add_argument("name", help="room, office, dining, teaser or floor")
    scn.add_argument("--out", required=True)
    scn.set_defaults(func=cmd_scene)

    def locate_arguments(cmd, with_power=True, catalogue=False):
        if with_power:
            cmd.add_argument("--power", type=positive(float), default=None,
                             help="the standard luminaire's flux, lm (omitted: chosen by a sweep scored by forward error)")
        cmd.add_argument("--density", type=positive(float), default=D.density, help=f"vote points per m² ({D.density:g})")
        cmd.add_argument("--threshold", type=positive(float), default=D.threshold,
                         help=f"peak threshold: a fraction (< 1) of the strongest first-pass peak, or votes ({D.threshold:g})")
        cmd.add_argument("--passes", type=positive(int), default=D.passes,
                         help=f"most voting passes on the residual; 1 = the paper's single pass ({D.passes})")
        cmd.add_argument("--seed", type=int, default=D.seed, help=f"seed of the vote points ({D.seed})")
        cmd.add_argument("--light-size", type=float, default=D.light_size,
                         help=f"light square edge in the forward model, m ({D.light_size:g})")
        cmd.add_argument("--luminaire", metavar="FILE", default=None, action="append" if catalogue else "store",
                         help="every light is this manufacturer's luminaire (an .ies or .ldt file) at its output: the "
                              "file's flux, or --power (locate: dimmed only within --dimming), aimed along the normal of "
                              "the surface it is on with C0 along the plane's first axis (default: a Lambertian square "
                              "of --light-size, each light's flux fitted)"
                              + ("; repeat it for a catalogue: each product is tried and the best kept" if catalogue else ""))
        cmd.add_argument("--contour", choices=list(CONTOUR_MODES), default=D.contour,
                         help="contour rasterization: exact iso-lines, or the paper's deformed ellipse from the vote "
                              f"table (ellipse) or fitted per vote (ellipse-fit) ({D.contour})")
        cmd.add_argument("--no-refine", action="store_true", help="skip the joint least-squares refinement")
        cmd.add_argument("--same-power", action="store_true",
                         help="all lights keep the standard power (default: each light's power is fitted)")
        cmd.add_argument("--mount", action="append", metavar="RULE",
                         help="where lights may go (repeatable): ceiling, walls[:MIN_HEIGHT], plane:N, part:NAME, midair, "
                              "any (default: ceiling, walls from 1.8 m and the mid-air planes)")
        cmd.add_argument("--snap", type=positive(float), default=None, metavar="M",
                         help="put the lights in the middle of the cells of a ceiling module of M metres (e.g. 0.6)")
        cmd.add_argument("--max-lights", type=positive(int), default=None, metavar="N", help=f"at most N lights ({D.max_lights})")
        cmd.add_argument("--layout", choices=list(LAYOUTS), default=D.layout,
                         help="free: lights where the votes put them (with --luminaire, a regular array instead where it "
                              "does better); array: the best regular array (rows x columns, equal spacing) on the "
                              f"largest ceiling ({D.layout})")
        cmd.add_argument("--min-gain", type=float, default=D.min_gain,
                         help="a light is added or kept only if it lowers the painted-area relative RMSE by at least "
                              f"this much ({D.min_gain:g}: a fifth of a percentage point, the forward model's own accuracy)")
        run_arguments(cmd)

    loc = sub.add_parser("locate", help="find standard lights that produce a target: lights.json, votes.png")
    loc.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    loc.add_argument("--target", required=True, action="append",
                     help=TARGET_HELP + "; repeat it for variants of one scene, located in one run (the scene is "
                          "built once), each written to a subfolder of --out named after it")
    loc.add_argument("--out", required=True, help="output folder")
    loc.add_argument("--midair", action="append", metavar="Z|Z0:Z1:STEP",
                     help="add a non-occluding horizontal plane at height Z (lights face down), or a stack of them "
                          "from Z0 to Z1 every STEP m (a light's height is where it is in focus); repeatable")
    loc.add_argument("--albedo", default=None,
                     help="one surface reflectance in [0, 1) for every surface, or face:NAME for a per-face PLY "
                          "property, instead of the mesh's reflectances and the class defaults")
    loc.add_argument("--bounces", type=int, default=None,
                     help=f"the interreflected bounces the target holds (default {ALL_BOUNCES}: all of them, the "
                          "finished room's light; 0 is --direct-only)")
    loc.add_argument("--direct-only", action="store_true",
                     help="read the target as direct light only (the paper's reading), no interreflections")
    loc.add_argument("--reflectance", action="append", metavar="CLASS=R",
                     help="a reflectance for a class of surface: ceiling, walls, floor, furniture or part:NAME (repeatable; "
                          "over the mesh's materials and the defaults 0.7, 0.5, 0.2, 0.5)")
    loc.add_argument("--dimming", default=None, metavar="MIN:MAX",
                     help="with --luminaire: each light's output within these fractions of full output (e.g. "
                          "0.2:1; default 1:1, every light at full output: the count and the places do the work)")
    loc.add_argument("--one-product", action="store_true",
                     help="with several --luminaire: one product for every light, the best of them (without it a "
                          "design for requirements may make each light any of the products; a painted target keeps one)")
    loc.add_argument("--maintenance", type=positive(float), default=1.0, metavar="MF",
                     help="maintenance factor (e.g. 0.8): the target is maintained illuminance, MF times what new "
                          "luminaires give; lights.json's power is each light's initial flux (1: none)")
    mesh_arguments(loc)
    locate_arguments(loc, catalogue=True)
    loc.set_defaults(func=cmd_locate)

    dia = sub.add_parser("diagnose", help="is a standard power too small, too large or fine? the paper's reading of "
                                          "the vote pattern (Fig. 4): diagnosis.png, diagnosis.json")
    dia.add_argument("mesh", help="mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or builtin:NAME")
    dia.add_argument("--target", required=True, help=TARGET_HELP)
    dia.add_argument("--power", type=positive(float), required=True, help="the standard luminaire's flux to judge, lm")
    dia.add_argument("--out", required=True, help="output folder")
    dia.add_argument("--midair", action="append", metavar="Z|Z0:Z1:STEP",
                     help="non-occluding horizontal plane(s), as for locate; repeatable")
    dia.add_argument("--albedo", default="0.7", help="reflectance or face:NAME, converts painted colours (0.7)")
    dia.add_argument("--density", type=positive(float), default=D.density, help=f"vote points per m² ({D.density:g})")
    dia.add_argument("--threshold", type=positive(float), default=D.threshold, help=f"peak threshold, as for locate ({D.threshold:g})")
    dia.add_argument("--seed", type=int, default=D.seed, help=f"seed of the vote points ({D.seed})")
    dia.add_argument("--contour", choices=list(CONTOUR_MODES), default=D.contour, help=f"contour rasterization ({D.contour})")
    mesh_arguments(dia)
    run_arguments(dia)
    dia.set_defaults(func=cmd_diagnose)

    demo = sub.add_parser("demo", help="the built-in office painted (paint, locate, report), then a round trip of "
                                       "its known lights")
    demo.add_argument("--out", default="demo", help="output folder (demo)")
    demo.add_argument("--scene", default="office", help="built-in scene (office)")
    demo.add_argument("--spec", default=None, help="built-in paint spec for the painted part (the scene's own, or office)")
    locate_arguments(demo, with_power=False)
    demo.set_defaults(func=cmd_demo)

    std = sub.add_parser("studio", help="paint the light you want in a browser, see where the luminaires go "
                                        "(a local web app; its API: torchlight.studio.server)")
    std.add_argument("mesh", nargs="?", default="builtin:office", help="mesh file or builtin:NAME (builtin:office)")
    std.add_argument("--host", default="127.0.0.1", help="address to serve on (127.0.0.1: this machine only)")
    std.add_argument("--luminaire", metavar="FILE", default=None,
                     help="locate, show and export this luminaire (.ies or .ldt) instead of the Lambertian square")
    std.add_argument("--unit", choices=list(LENGTH_UNITS), default="m",
                     help="unit of the mesh's coordinates (m); the studio shows metres")
    std.add_argument("--port", type=port, default=8000, help="port (8000)")
    std.add_argument("--max-upload", type=positive(float), default=64.0, metavar="MB",
                     help="largest mesh the page may drop, MB (64)")
    std.set_defaults(func=cmd_studio)

    exp = sub.add_parser("export", help="a locate's lights on its mesh for other tools: glTF (Blender) and Radiance")
    exp.add_argument("dir", help="a folder with lights.json (torchlight locate's --out)")
    exp.add_argument("--mesh", help="the mesh (default: the one its locate.json names)")
    exp.add_argument("--gltf", metavar="FILE.glb", help="the mesh with the achieved illuminance per vertex, the lights "
                                                        "as KHR_lights_punctual spots in candela: binary for .glb, "
                                                        "JSON with the buffer embedded for .gltf")
    exp.add_argument("--radiance", metavar="FILE.rad", help="the surfaces (albedo) and lights as Radiance scene text")
    exp.add_argument("--albedo", default=None, help="one surface reflectance for Radiance and the bounces (default: the "
                     "mesh's reflectances, the class defaults ceiling 0.7, walls 0.5, floor 0.2, furniture 0.5 where it gives none)")
    exp.add_argument("--bounces", type=int, default=0, help="interreflected bounces in the glTF's illuminance (0)")
    mesh_arguments(exp)
    exp.add_argument("--quiet", action="store_true", help="no progress bars")
    exp.set_defaults(func=cmd_export)

    lst = sub.add_parser("scenes", help="list the built-in scenes")
    lst.set_defaults(func=cmd_scenes)
    return parser
