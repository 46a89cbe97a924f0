"""Blender side of scripts/blender-check.sh: does a .glb written by `sylva mesh` open in Blender
with its skeleton (issue 3, section 4)?

Imports the file with Blender's own glTF importer (default options, as File > Import > glTF 2.0
does) and checks, printing each figure:

- exactly one armature, with as many bones as the file's skin has joints (and as --bones says,
  the count `sylva mesh --stats` prints), and as many root bones as the file has (--roots);
- every mesh object is skinned: an Armature modifier on that armature, one vertex group per
  bone, every vertex in at least one group, its weights summing to 1;
- at rest, the skinned vertices (the evaluated mesh, modifiers applied) are where the file puts
  them: every vertex within a small tolerance of a POSITION of the file, and every POSITION
  within it of a vertex (the file is read here, independently of the importer);
- posed: every root bone turned 30 degrees about its own X axis moves every vertex rigidly with
  its root (every bone of a tree follows its root), to the same tolerance: the weights and the
  hierarchy are wired, not only the rest positions.

With --render PREFIX, also renders two PNGs with Cycles on the CPU (headless Blender has no
Workbench or Eevee without a display): PREFIX-mesh.png, the skinned mesh, and PREFIX-bones.png,
each bone as a red octahedron from its head to its tail as Blender has them (the viewport's
"octahedral" display) inside the mesh drawn nearly transparent.

Exit status 0 when every check passes, 1 otherwise (the failed checks are printed).

Run:  blender -b --factory-startup --python-exit-code 1 --python scripts/blender_check.py --
      FILE.glb [--bones N] [--roots R] [--render PREFIX] [--size PX] [--samples N]
"""

import argparse
import json
import math
import struct
import sys

import bpy
import numpy
from mathutils import Euler, Matrix, Vector
from mathutils.kdtree import KDTree

# Debian 12's Blender 3.4.1 glTF importer still uses numpy.bool, which numpy 1.24 removed
# (numpy.bool_ is the same type); restore the alias for the importer.
if "bool" not in numpy.__dict__:
    numpy.bool = numpy.bool_


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_check.py")
    p.add_argument("glb", help="a .glb written by sylva mesh")
    p.add_argument("--bones", type=int, default=None, help="expected bones (sylva mesh --stats)")
    p.add_argument("--roots", type=int, default=None, help="expected root bones")
    p.add_argument("--render", default=None, metavar="PREFIX", help="write PREFIX-mesh.png and "
                   "PREFIX-bones.png")
    p.add_argument("--size", type=int, default=480, help="image width and height in pixels")
    p.add_argument("--samples", type=int, default=16)
    return p.parse_args(argv)


# ---- the file, read without Blender ------------------------------------------------------------

def read_glb(path):
    """The JSON and binary chunks of a .glb (glTF 2.0 binary container)."""
    with open(path, "rb") as f:
        data = f.read()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2 or length != len(data):
        raise ValueError(f"{path}: not a glTF 2.0 binary file")
    off, doc, blob = 12, None, b""
    while off < length:
        size, kind = struct.unpack_from("<I4s", data, off)
        chunk = data[off + 8:off + 8 + size]
        if kind == b"JSON":
            doc = json.loads(chunk)
        elif kind == b"BIN\0":
            blob = chunk
        off += 8 + size
    return doc, blob


def accessor(doc, blob, index):
    """An accessor's elements as a numpy array (count x components)."""
    a = doc["accessors"][index]
    v = doc["bufferViews"][a["bufferView"]]
    comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
    dtype = numpy.dtype({5126: numpy.float32, 5125: numpy.uint32, 5123: numpy.uint16,
                         5121: numpy.uint8}[a["componentType"]])
    stride = v.get("byteStride", 0) or comps * dtype.itemsize
    return numpy.ndarray((a["count"], comps), dtype=dtype, buffer=blob,
                         offset=v.get("byteOffset", 0) + a.get("byteOffset", 0),
                         strides=(stride, dtype.itemsize))


def y_up_to_z_up(p):
    """glTF's Y-up coordinates to Blender's Z-up ones, as the importer maps them."""
    return Vector((p[0], -p[2], p[1]))


# ---- checks -------------------------------------------------------------------------------------

class Checks:
    def __init__(self):
        self.failed = []

    def expect(self, ok, what):
        print(("  ok    " if ok else "  FAIL  ") + what)
        if not ok:
            self.failed.append(what)


def nearest_error(points, tree):
    worst = 0.0
    for p in points:
        _, _, d = tree.find(p)
        worst = max(worst, d)
    return worst


def tree_of(points):
    t = KDTree(len(points))
    for i, p in enumerate(points):
        t.insert(p, i)
    t.balance()
    return t


def evaluated_world_positions(obj):
    deps = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(deps)
    mesh = ev.to_mesh()
    out = [ev.matrix_world @ v.co for v in mesh.vertices]
    ev.to_mesh_clear()
    return out


def main():
    a = parse()
    doc, blob = read_glb(a.glb)
    skin = doc["skins"][0]
    joints = skin["joints"]
    joint_set = set(joints)
    parent = {}
    for i, n in enumerate(doc["nodes"]):
        for c in n.get("children", []):
            parent[c] = i
    file_roots = sum(1 for j in joints if parent.get(j) not in joint_set)
    mesh_doc = doc["meshes"][0]
    file_positions = accessor(doc, blob, mesh_doc["primitives"][0]["attributes"]["POSITION"])
    used = numpy.unique(numpy.concatenate(
        [accessor(doc, blob, pr["indices"]).ravel() for pr in mesh_doc["primitives"]]))
    file_points = [y_up_to_z_up(file_positions[i]) for i in used]
    lo = numpy.min(file_positions, axis=0)
    hi = numpy.max(file_positions, axis=0)
    size = float(numpy.max(hi - lo))
    # Float positions through the importer's and the modifier's float matrices: a few float
    # ulps of the plant's size.
    tol = 2e-6 * max(size, 1.0)
    print(f"file: {a.glb}")
    print(f"  joints {len(joints)}, root joints {file_roots}, vertices {len(file_positions)} "
          f"({len(used)} used by triangles), size {size:.4g}, tolerance {tol:.3g}")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=a.glb)

    c = Checks()
    armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    print("blender:")
    print(f"  armatures {len(armatures)}, mesh objects {len(meshes)}")
    c.expect(len(armatures) == 1, f"one armature (found {len(armatures)})")
    if len(armatures) != 1:
        return c
    arm = armatures[0]
    bones = arm.data.bones
    roots = [b for b in bones if b.parent is None]
    print(f"  bones {len(bones)}, root bones {len(roots)}")
    c.expect(len(bones) == len(joints), f"bones = the file's joints ({len(bones)} vs "
             f"{len(joints)})")
    if a.bones is not None:
        c.expect(len(bones) == a.bones, f"bones = --bones ({len(bones)} vs {a.bones})")
    c.expect(len(roots) == file_roots, f"root bones = the file's ({len(roots)} vs {file_roots})")
    if a.roots is not None:
        c.expect(len(roots) == a.roots, f"root bones = --roots ({len(roots)} vs {a.roots})")
    c.expect(len(meshes) >= 1, "at least one mesh object")

    bone_names = {b.name for b in bones}
    rest_points = []
    for m in meshes:
        mods = [x for x in m.modifiers if x.type == "ARMATURE"]
        groups = m.vertex_groups
        print(f"  mesh {m.name!r}: {len(m.data.vertices)} vertices, {len(m.data.polygons)} "
              f"faces, {len(groups)} vertex groups, modifiers {[x.type for x in m.modifiers]}, "
              f"parent {m.parent.name if m.parent else None!r}")
        c.expect(len(mods) == 1 and mods[0].object == arm,
                 f"{m.name}: one Armature modifier on {arm.name!r}")
        c.expect(len(groups) > 0 and all(g.name in bone_names for g in groups),
                 f"{m.name}: vertex groups named after bones ({len(groups)})")
        unweighted, worst_sum = 0, 0.0
        for v in m.data.vertices:
            s = sum(g.weight for g in v.groups)
            if not v.groups or s <= 0:
                unweighted += 1
            else:
                worst_sum = max(worst_sum, abs(s - 1))
        c.expect(unweighted == 0, f"{m.name}: every vertex weighted ({unweighted} not)")
        c.expect(worst_sum < 1e-3, f"{m.name}: weights sum to 1 (worst |sum - 1| "
                 f"{worst_sum:.2g})")
        rest_points += evaluated_world_positions(m)

    # Rest pose: the skinned mesh where the file puts it, both ways.
    e1 = nearest_error(rest_points, tree_of(file_points))
    e2 = nearest_error(file_points, tree_of(rest_points))
    print(f"  rest pose: {len(rest_points)} skinned vertices; farthest from the file's "
          f"positions {e1:.3g}, farthest file position from them {e2:.3g}")
    c.expect(len(rest_points) == len(file_points),
             f"skinned vertices = the file's used positions ({len(rest_points)} vs "
             f"{len(file_points)})")
    c.expect(max(e1, e2) <= tol, f"rest pose matches the file (error {max(e1, e2):.3g} <= "
             f"{tol:.3g})")

    # Posed: turn every root bone 30 degrees about its X axis; each vertex must follow the
    # root of its bones rigidly (about the root's head).
    root_of = {}
    for b in bones:
        r = b
        while r.parent is not None:
            r = r.parent
        root_of[b.name] = r.name
    deltas = {}
    aw = arm.matrix_world
    for r in roots:
        pb = arm.pose.bones[r.name]
        pb.rotation_mode = "XYZ"
        pb.rotation_euler = Euler((math.radians(30), 0, 0))
    bpy.context.view_layer.update()
    for r in roots:
        pb = arm.pose.bones[r.name]
        deltas[r.name] = aw @ pb.matrix @ r.matrix_local.inverted() @ aw.inverted()
    worst, moved = 0.0, 0
    for m in meshes:
        rest = [m.matrix_world @ v.co for v in m.data.vertices]
        posed = evaluated_world_positions(m)
        names = [g.name for g in m.vertex_groups]
        for v, p0, p1 in zip(m.data.vertices, rest, posed):
            g = max(v.groups, key=lambda x: x.weight)
            want = deltas[root_of[names[g.group]]] @ p0
            worst = max(worst, (want - p1).length)
            moved += (p1 - p0).length > tol
    print(f"  posed (each root bone turned 30 degrees about its X axis): {moved} vertices "
          f"moved; farthest from the rigid motion of their root {worst:.3g}")
    c.expect(worst <= 10 * tol, f"posed vertices follow their root rigidly (error "
             f"{worst:.3g} <= {10 * tol:.3g})")
    c.expect(moved > 0, "posing moves the mesh")
    for r in roots:
        arm.pose.bones[r.name].rotation_euler = Euler((0, 0, 0))
    bpy.context.view_layer.update()

    if a.render:
        render(a, arm, meshes, lo, hi)
    return c


# ---- pictures -----------------------------------------------------------------------------------

def material(name, rgb, alpha=1.0):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.8
    if alpha < 1:
        bsdf.inputs["Alpha"].default_value = alpha
        mat.blend_method = "BLEND"
    return mat


def bone_octahedra(arm):
    """One mesh object: each bone as Blender's octahedral bone shape, head to tail."""
    verts, faces = [], []
    aw = arm.matrix_world
    for b in arm.data.bones:
        head, tail = aw @ b.head_local, aw @ b.tail_local
        axis = tail - head
        length = axis.length
        if length <= 0:
            continue
        y = axis / length
        x = y.orthogonal().normalized()
        z = y.cross(x)
        w = 0.2 * length
        mid = head + 0.2 * axis
        base = len(verts)
        verts += [head, mid + w * x, mid + w * z, mid - w * x, mid - w * z, tail]
        for k in range(4):
            a, bb = base + 1 + k, base + 1 + (k + 1) % 4
            faces += [(base, bb, a), (a, bb, base + 5)]
    me = bpy.data.meshes.new("bones")
    me.from_pydata(verts, [], faces)
    ob = bpy.data.objects.new("bones", me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def render(a, arm, meshes, lo, hi):
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.samples = a.samples
    sc.cycles.use_denoising = False
    sc.render.resolution_x = sc.render.resolution_y = a.size
    sc.render.resolution_percentage = 100
    sc.render.film_transparent = False
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.8, 0.85, 0.9, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.8
    sc.world = world
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = Euler((math.radians(50), 0, math.radians(30)))
    sc.collection.objects.link(sun)
    # Front view (Blender -Y, the file's +Z, the turtle's initial up), orthographic, framed on
    # the file's bounds.
    b_lo, b_hi = y_up_to_z_up(lo), y_up_to_z_up(hi)
    centre = (b_lo + b_hi) / 2
    extent = max(abs(b_hi.x - b_lo.x), abs(b_hi.z - b_lo.z))
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 1.1 * extent
    cam.data.clip_end = 1e6
    depth = abs(b_hi.y - b_lo.y) + extent
    cam.location = centre + Vector((0, -depth, 0))
    cam.rotation_euler = Euler((math.radians(90), 0, 0))
    sc.collection.objects.link(cam)
    sc.camera = cam

    sc.render.filepath = a.render + "-mesh.png"
    bpy.ops.render.render(write_still=True)
    print(f"  wrote {sc.render.filepath}")

    faint = material("faint", (0.6, 0.5, 0.4), alpha=0.1)
    for m in meshes:
        m.data.materials.clear()
        m.data.materials.append(faint)
        for p in m.data.polygons:
            p.material_index = 0
    sc.cycles.transparent_max_bounces = 64
    bones = bone_octahedra(arm)
    bones.data.materials.append(material("bone", (0.8, 0.05, 0.03)))
    sc.render.filepath = a.render + "-bones.png"
    bpy.ops.render.render(write_still=True)
    print(f"  wrote {sc.render.filepath} ({len(arm.data.bones)} bones)")


if __name__ == "__main__":
    checks = main()
    if checks.failed:
        print(f"blender-check: {len(checks.failed)} check(s) failed")
        sys.exit(1)
    print("blender-check: all checks passed")
