"""Blender Cycles side of scripts/cycles-compare.sh (issue 4, section 6).

Renders a mesh exported by `sylva mesh` (OBJ or glTF) with Cycles on the CPU under the settings
of our renderer: the same camera (given in Sylva's Y-up world coordinates), a sun disc and a
horizon-to-zenith gradient sky, a ground plane, equal resolution, samples, bounces and threads,
no denoising, no adaptive sampling. Prints one line of timings:

    cycles import S render S

import: reading the mesh into Blender; render: bpy.ops.render.render as a whole (Cycles' scene
synchronisation, BVH build, light and background maps, path tracing, saving). Cycles' own
status lines ("Fra:1 ... | Time:00:05.95 | ... | Sample 0/16", "... | Finished") give the split
between preparation and path tracing; scripts/cycles-compare.sh reads them and adds the wall
time of the whole Blender process.

Run:  blender -b --factory-startup --python bench/cycles_scene.py -- --mesh plant.obj
      --out cycles.png --size 1280x720 --samples 16 --bounces 0 --threads 2
      --camera px py pz tx ty tz fov --ground Y
"""

import argparse
import math
import sys
import time

import bpy
from mathutils import Vector


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="cycles_scene.py")
    p.add_argument("--mesh", required=True, help=".obj, .glb or .gltf")
    p.add_argument("--out", required=True, help="image to write (PNG)")
    p.add_argument("--size", default="1280x720")
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--bounces", type=int, default=0, help="diffuse bounces (0: direct only)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--camera", type=float, nargs=7, required=True,
                   metavar=("PX", "PY", "PZ", "TX", "TY", "TZ", "FOVY"),
                   help="eye and target in Sylva's Y-up coordinates, vertical field of view")
    p.add_argument("--ground", type=float, default=None, help="ground height (Sylva's Y)")
    # render::Environment (render/scene.h); cycles-compare.sh passes the values render_bench
    # --cycles-match prints, so that both renderers light the same scene.
    p.add_argument("--sun", type=float, nargs=2, default=(-30.0, 45.0), metavar=("AZ", "EL"),
                   help="degrees: azimuth clockwise from +Z toward +X seen from above, elevation")
    p.add_argument("--sun-radius", type=float, default=0.5, help="angular radius, degrees")
    p.add_argument("--sun-intensity", type=float, default=3.0)
    p.add_argument("--sun-color", type=float, nargs=3, default=(1.0, 0.95, 0.88))
    p.add_argument("--sky-zenith", type=float, nargs=3, default=(0.25, 0.45, 0.95))
    p.add_argument("--sky-horizon", type=float, nargs=3, default=(0.75, 0.85, 1.0))
    p.add_argument("--sky-intensity", type=float, default=0.6)
    p.add_argument("--ground-color", type=float, nargs=3, default=(0.11, 0.12, 0.055))
    return p.parse_args(argv)


def y_up(x, y, z):
    """Sylva's Y-up coordinates to Blender's Z-up ones, as the OBJ and glTF importers map them."""
    return Vector((x, -z, y))


def clear_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)


def import_mesh(path):
    if path.endswith(".obj"):
        # Blender 3.4's C++ OBJ importer; Y up in the file, as Sylva writes it.
        bpy.ops.wm.obj_import(filepath=path, forward_axis="NEGATIVE_Z", up_axis="Y")
    else:
        bpy.ops.import_scene.gltf(filepath=path)
    # The skeleton (glTF) plays no part in a still render: drop armature modifiers.
    for o in bpy.context.scene.objects:
        for m in list(getattr(o, "modifiers", [])):
            if m.type == "ARMATURE":
                o.modifiers.remove(m)


def add_camera(a, aspect):
    eye, target = y_up(*a.camera[0:3]), y_up(*a.camera[3:6])
    data = bpy.data.cameras.new("camera")
    data.sensor_fit = "VERTICAL"
    data.angle_y = math.radians(a.camera[6])
    data.clip_start = 1e-3
    data.clip_end = 1e6
    cam = bpy.data.objects.new("camera", data)
    cam.location = eye
    cam.rotation_euler = (target - eye).to_track_quat("-Z", "Y").to_euler()
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam


def add_sun(a):
    az, el = math.radians(a.sun[0]), math.radians(a.sun[1])
    toward = y_up(math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az))
    data = bpy.data.lights.new("sun", type="SUN")
    data.energy = a.sun_intensity          # irradiance on a surface facing the sun
    data.color = tuple(a.sun_color)
    data.angle = math.radians(2 * a.sun_radius)  # Blender takes the disc's diameter
    sun = bpy.data.objects.new("sun", data)
    # A sun light shines along its -Z: point +Z at the sun.
    sun.rotation_euler = toward.to_track_quat("Z", "Y").to_euler()
    bpy.context.scene.collection.objects.link(sun)


def add_sky(a):
    """render.cpp's gradient: lerp(horizon, zenith, sqrt(max(dir.z, 0))) * intensity."""
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    nt = world.node_tree
    nt.nodes.clear()
    coord = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    clamp = nt.nodes.new("ShaderNodeMath")
    clamp.operation = "MAXIMUM"
    clamp.inputs[1].default_value = 0.0
    root = nt.nodes.new("ShaderNodeMath")
    root.operation = "SQRT"
    mix = nt.nodes.new("ShaderNodeMixRGB")
    mix.inputs[1].default_value = (*a.sky_horizon, 1.0)
    mix.inputs[2].default_value = (*a.sky_zenith, 1.0)
    bg = nt.nodes.new("ShaderNodeBackground")
    bg.inputs["Strength"].default_value = a.sky_intensity
    out = nt.nodes.new("ShaderNodeOutputWorld")
    nt.links.new(coord.outputs["Generated"], sep.inputs[0])
    nt.links.new(sep.outputs["Z"], clamp.inputs[0])
    nt.links.new(clamp.outputs[0], root.inputs[0])
    nt.links.new(root.outputs[0], mix.inputs[0])
    nt.links.new(mix.outputs[0], bg.inputs["Color"])
    nt.links.new(bg.outputs[0], out.inputs["Surface"])
    bpy.context.scene.world = world


def add_ground(height, extent, color):
    # A large quad, as render.cpp's analytic ground plane (two triangles in Cycles' BVH).
    mesh = bpy.data.meshes.new("ground")
    e = extent
    mesh.from_pydata([(-e, -e, height), (e, -e, height), (e, e, height), (-e, e, height)], [],
                     [(0, 1, 2, 3)])
    mat = bpy.data.materials.new("ground")
    mat.use_nodes = True
    mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (*color, 1.0)
    mat.node_tree.nodes["Principled BSDF"].inputs["Specular"].default_value = 0.0
    mesh.materials.append(mat)
    obj = bpy.data.objects.new("ground", mesh)
    bpy.context.scene.collection.objects.link(obj)


def settings(a):
    sc = bpy.context.scene
    w, h = (int(v) for v in a.size.lower().split("x"))
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.render.resolution_x, sc.render.resolution_y = w, h
    sc.render.resolution_percentage = 100
    sc.render.threads_mode = "FIXED"
    sc.render.threads = a.threads
    sc.render.film_transparent = False
    sc.render.use_persistent_data = False
    sc.cycles.samples = a.samples
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    sc.cycles.seed = 0
    b = a.bounces
    sc.cycles.max_bounces = b
    sc.cycles.diffuse_bounces = b
    sc.cycles.glossy_bounces = b
    sc.cycles.transmission_bounces = b
    sc.cycles.volume_bounces = 0
    sc.cycles.transparent_max_bounces = 0
    sc.cycles.caustics_reflective = False
    sc.cycles.caustics_refractive = False
    sc.render.image_settings.file_format = "PNG"
    sc.render.filepath = a.out
    return w, h


def main():
    a = parse()
    clear_scene()
    w, h = settings(a)
    t0 = time.perf_counter()
    import_mesh(a.mesh)
    t_import = time.perf_counter() - t0

    lo = Vector((1e30, 1e30, 1e30))
    hi = -lo
    for o in bpy.context.scene.objects:
        if o.type == "MESH":
            for c in o.bound_box:
                p = o.matrix_world @ Vector(c)
                lo = Vector(map(min, lo, p))
                hi = Vector(map(max, hi, p))
    add_camera(a, w / h)
    add_sun(a)
    add_sky(a)
    ground = a.ground if a.ground is not None else lo.z
    add_ground(ground, max((hi - lo).length, 1.0) * 500, a.ground_color)

    t0 = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    t1 = time.perf_counter()
    print(f"cycles import {t_import:.3f} render {t1 - t0:.3f}", flush=True)


main()
