"""Blender (3.x, run headless): a BVH skeleton as a skinned glTF character, the way an artist's
exported rig looks: an armature object node above the hips, Blender's bone frames (each joint's
Y axis along its bone), and one smooth mesh made by Blender's Skin modifier along the bones,
weighted to them by Blender's automatic (heat) weights.

    blender -b --python-exit-code 1 -P tools/blender-rig/bvh_to_glb.py -- IN.bvh OUT.glb [SCALE]

SCALE is metres per BVH unit (0.01 for centimetres, the default). Only the rest pose is
exported (no animation): the runtime drives the rig.
"""

import builtins
import sys

import bpy
from mathutils import Vector

args = sys.argv[sys.argv.index("--") + 1 :]
src, out = args[0], args[1]
scale = float(args[2]) if len(args) > 2 else 0.01

# Blender 3.4's BVH importer opens files with mode "rU", which Python 3.11 refuses.
_open = builtins.open
builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=src, global_scale=scale, axis_forward="-Z", axis_up="Y")
arm = bpy.context.selected_objects[0]
arm.animation_data_clear()
bpy.context.scene.frame_set(0)

# A vertex at each bone's head and tail (rest, world), an edge along each bone.
verts, edges, radius = [], [], []
index = {}


def vertex(p, r):
    key = tuple(round(c, 5) for c in p)
    if key not in index:
        index[key] = len(verts)
        verts.append(Vector(p))
        radius.append(r)
    return index[key]


# Radii (metres, before scaling) by what a bone's name says it is, else a limb's.
RADII = [("pelvis", 0.11), ("hip", 0.10), ("spine", 0.11), ("neck", 0.05), ("head", 0.09),
         ("clavicle", 0.06), ("thigh", 0.075), ("calf", 0.055), ("foot", 0.045),
         ("ball", 0.035), ("upperarm", 0.05), ("lowerarm", 0.04)]


def bone_radius(name):
    name = name.lower()
    return next((r for key, r in RADII if key in name), 0.03)


for bone in arm.data.bones:
    length = (bone.tail_local - bone.head_local).length
    if length < 1e-4:
        continue
    r = bone_radius(bone.name)
    a = vertex(arm.matrix_world @ bone.head_local, r)
    b = vertex(arm.matrix_world @ bone.tail_local, r * 0.85)
    edges.append((a, b))

mesh = bpy.data.meshes.new("Body")
mesh.from_pydata([tuple(v) for v in verts], edges, [])
body = bpy.data.objects.new("Body", mesh)
bpy.context.scene.collection.objects.link(body)
skin = body.modifiers.new("Skin", "SKIN")
for v, r in zip(body.data.skin_vertices[0].data, radius):
    v.radius = (r, r)
body.modifiers.new("Smooth", "SUBSURF").levels = 1
bpy.context.view_layer.objects.active = body
body.select_set(True)
bpy.ops.object.modifier_apply(modifier="Skin")
bpy.ops.object.modifier_apply(modifier="Smooth")

# Skinned to the armature by automatic weights.
bpy.ops.object.select_all(action="DESELECT")
body.select_set(True)
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
bpy.ops.object.parent_set(type="ARMATURE_AUTO")

bpy.ops.export_scene.gltf(
    filepath=out,
    export_format="GLB",
    export_animations=False,
    export_skins=True,
    export_yup=True,
)
print(f"wrote {out}: {len(arm.data.bones)} bones, {len(body.data.vertices)} vertices")
