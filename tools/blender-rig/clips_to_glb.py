"""Blender (3.x, run headless): BVH clips of one skeleton as one game character, the way a pack
exported from Blender looks: one armature under a `Master` bone, a control rig's helper bones
(foot and hand IK controls, knee poles, foot-roll cursors, a spine mechanism bone; none of them
deforms the mesh, and the skin lists them all), one smooth mesh weighted to the body's bones by
Blender's automatic weights, and one animation per clip, baked with the helpers following the
body (their constraints evaluated), sampled by Blender's glTF exporter at the scene's rate.

    blender -b --python-exit-code 1 -P tools/blender-rig/clips_to_glb.py -- OUT.glb FPS \
        NAME=CLIP.bvh:FIRST:LAST ...

FIRST and LAST are frames of the BVH file (its own rate); the clip is cut to them. Lengths in
the BVH are centimetres.
"""

import builtins
import sys

import os

import bpy
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from body_mesh import body_mesh  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1 :]
out, fps, specs = args[0], int(args[1]), args[2:]

# Blender 3.4's BVH importer opens files with mode "rU", which Python 3.11 refuses.
_open = builtins.open
builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps


def bvh_rate(path):
    for line in _open(path):
        if line.startswith("Frame Time:"):
            return 1.0 / float(line.split()[2])
    raise SystemExit(f"{path}: no Frame Time")


def import_bvh(path):
    bpy.ops.object.select_all(action="DESELECT")
    bpy.ops.import_anim.bvh(filepath=path, global_scale=0.01, axis_forward="-Z", axis_up="Y",
                            use_fps_scale=True, update_scene_fps=False,
                            update_scene_duration=False)
    return bpy.context.selected_objects[0]


# Every clip's action, on the first clip's armature (the bone names are the same).
clips = []
arm = None
for spec in specs:
    name, rest = spec.split("=", 1)
    path, first, last = rest.rsplit(":", 2)
    scale = fps / bvh_rate(path)
    obj = import_bvh(path)
    action = obj.animation_data.action
    action.name = f"{name}_source"
    action.use_fake_user = True
    if arm is None:
        arm = obj
        arm.name = "Armature"
    else:
        bpy.data.objects.remove(obj, do_unlink=True)
    clips.append((name, action, round(int(first) * scale), round(int(last) * scale)))
arm.animation_data.action = None
for pb in arm.pose.bones:
    pb.location, pb.rotation_quaternion, pb.rotation_euler = (0, 0, 0), (1, 0, 0, 0), (0, 0, 0)
bpy.context.view_layer.update()

# The mesh, from the body's bones at rest (body_mesh.py).
RADII = [("root", 0.11), ("hip", 0.10), ("back", 0.11), ("thorax", 0.11), ("neck", 0.05),
         ("head", 0.09), ("clavicle", 0.06), ("femur", 0.075), ("tibia", 0.055),
         ("foot", 0.045), ("toes", 0.035), ("humerus", 0.05), ("radius", 0.04)]
body = body_mesh(arm, RADII)

# The control rig's helpers: they move with the body, deform nothing.
bpy.context.view_layer.objects.active = arm
bpy.ops.object.mode_set(mode="EDIT")
eb = arm.data.edit_bones


def helper(name, head, parent, length=0.1):
    b = eb.new(name)
    b.head = head
    b.tail = head + Vector((0.0, length, 0.0))
    b.parent = parent
    b.use_deform = False
    return b


master = helper("Master", Vector((0.0, 0.0, 0.0)), None, 0.3)
eb["root"].parent = master
for side, s in (("l", "L"), ("r", "R")):
    helper(f"Ctrl_Foot_IK.{s}", eb[f"{side}foot"].head.copy(), master)
    helper(f"Knee_Pole.{s}", eb[f"{side}tibia"].head + Vector((0.0, -0.4, 0.0)), master)
    helper(f"Ctrl_Hand_IK.{s}", eb[f"{side}hand"].head.copy(), master)
    helper(f"Foot_Roll_Cursor.{s}", eb[f"{side}foot"].head + Vector((0.0, 0.05, -0.05)),
           eb[f"{side}foot"], 0.05)
helper("MCH-Spine_Twist", eb["upperback"].head.copy(), eb["lowerback"], 0.05)
bpy.ops.object.mode_set(mode="OBJECT")
for bone in arm.data.bones:
    if not bone.name.startswith(("Master", "Ctrl_", "Knee_", "Foot_Roll", "MCH-")):
        bone.use_deform = True


def follow(name, kind, target):
    c = arm.pose.bones[name].constraints.new(kind)
    c.target, c.subtarget = arm, target


for side, s in (("l", "L"), ("r", "R")):
    follow(f"Ctrl_Foot_IK.{s}", "COPY_TRANSFORMS", f"{side}foot")
    follow(f"Knee_Pole.{s}", "COPY_LOCATION", f"{side}tibia")
    follow(f"Ctrl_Hand_IK.{s}", "COPY_TRANSFORMS", f"{side}hand")
follow("MCH-Spine_Twist", "COPY_ROTATION", "upperback")

bpy.ops.object.select_all(action="DESELECT")
body.select_set(True)
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
bpy.ops.object.parent_set(type="ARMATURE_AUTO")

# Each clip baked (the helpers' constraints evaluated at every frame), one NLA track each.
bpy.ops.object.select_all(action="DESELECT")
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
bpy.ops.object.mode_set(mode="POSE")
bpy.ops.pose.select_all(action="SELECT")
for name, source, first, last in clips:
    arm.animation_data.action = source
    bpy.ops.nla.bake(frame_start=first, frame_end=last, only_selected=False,
                     visual_keying=True, clear_constraints=False, use_current_action=False,
                     bake_types={"POSE"})
    baked = arm.animation_data.action
    baked.name = name
    baked.use_fake_user = True
    track = arm.animation_data.nla_tracks.new()
    track.name = name
    track.strips.new(name, first, baked)
    track.mute = True
bpy.ops.object.mode_set(mode="OBJECT")
arm.animation_data.action = None
for a in [a for a in bpy.data.actions if a.name.endswith("_source")]:
    bpy.data.actions.remove(a)

bpy.ops.export_scene.gltf(filepath=out, export_format="GLB", export_animations=True,
                          export_skins=True, export_yup=True, export_nla_strips=True,
                          export_force_sampling=True, export_def_bones=False,
                          export_optimize_animation_size=True)
print(f"wrote {out}: {len(arm.data.bones)} bones, {len(body.data.vertices)} vertices, "
      f"{len(clips)} clips")
