"""Blender (3.x): one smooth mesh along an armature's bones at rest, the body a character's
rig deforms: a vertex at each bone's head and tail, an edge along each bone, thickened by
Blender's Skin modifier (a radius per bone, by what its name says it is) and smoothed once."""

import bpy
from mathutils import Vector


def body_mesh(arm, radii, default=0.03):
    """The mesh object `Body` along `arm`'s bones; `radii` pairs a word of a bone's name (lower
    case) with its radius in metres, the first match deciding, else `default`."""
    verts, edges, radius, index = [], [], [], {}

    def vertex(p, r):
        key = tuple(round(c, 5) for c in p)
        if key not in index:
            index[key] = len(verts)
            verts.append(Vector(p))
            radius.append(r)
        return index[key]

    for bone in arm.data.bones:
        if (bone.tail_local - bone.head_local).length < 1e-4:
            continue
        r = next((r for key, r in radii if key in bone.name.lower()), default)
        edges.append((vertex(arm.matrix_world @ bone.head_local, r),
                      vertex(arm.matrix_world @ bone.tail_local, r * 0.85)))
    mesh = bpy.data.meshes.new("Body")
    mesh.from_pydata([tuple(v) for v in verts], edges, [])
    body = bpy.data.objects.new("Body", mesh)
    bpy.context.scene.collection.objects.link(body)
    body.modifiers.new("Skin", "SKIN")
    for v, r in zip(body.data.skin_vertices[0].data, radius):
        v.radius = (r, r)
    body.modifiers.new("Smooth", "SUBSURF").levels = 1
    bpy.context.view_layer.objects.active = body
    body.select_set(True)
    bpy.ops.object.modifier_apply(modifier="Skin")
    bpy.ops.object.modifier_apply(modifier="Smooth")
    return body
