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

import os

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from body_mesh import body_mesh  # noqa: E402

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

# The mesh, from the body's bones at rest (body_mesh.py).
RADII = [("pelvis", 0.11), ("hip", 0.10), ("spine", 0.11), ("neck", 0.05), ("head", 0.09),
         ("clavicle", 0.06), ("thigh", 0.075), ("calf", 0.055), ("foot", 0.045),
         ("ball", 0.035), ("upperarm", 0.05), ("lowerarm", 0.04)]
body = body_mesh(arm, RADII)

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
