#!/usr/bin/env python3
"""Compresses every mesh of a .glb with Draco (KHR_draco_mesh_compression, required), as
third-party game characters often ship: the mesh's vertices, normals, joints and weights and
its triangles move into one Draco stream per primitive, their accessors keep only their count
and type, and the extension is listed as required. Skins, nodes and animations are untouched.

The motion reader must still read such a file's skin and clips (issue 27); Bevy's glTF loader,
which has no Draco decoder, cannot load its scene.

    pip install DracoPy numpy
    python3 tools/blender-rig/draco_mesh.py IN.glb OUT.glb
"""

import json
import struct
import sys

import DracoPy
import numpy as np

COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
DTYPES = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
# Draco's attribute types, as DracoPy reports them.
POSITION, NORMAL = 0, 1


def read_glb(path):
    data = open(path, "rb").read()
    magic, _, length = struct.unpack_from("<III", data)
    if magic != 0x46546C67 or length != len(data):
        sys.exit(f"{path}: not a whole .glb")
    at, doc, binary = 12, None, b""
    while at < length:
        size, kind = struct.unpack_from("<II", data, at)
        chunk = data[at + 8 : at + 8 + size]
        if kind == 0x4E4F534A:
            doc = json.loads(chunk)
        elif kind == 0x004E4942:
            binary = chunk
        at += 8 + size
    return doc, binary


def accessor_array(doc, binary, index):
    a = doc["accessors"][index]
    view = doc["bufferViews"][a["bufferView"]]
    n, k = a["count"], COMPONENTS[a["type"]]
    dtype = np.dtype(DTYPES[a["componentType"]])
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    stride = view.get("byteStride", k * dtype.itemsize)
    rows = [
        np.frombuffer(binary, dtype, k, start + i * stride) for i in range(n)
    ]
    return np.array(rows).reshape(n, k)


def compress(doc, binary):
    """The document and buffer with each primitive's mesh data in a Draco stream."""
    out = bytearray()
    views = []
    # Views still used by something other than a compressed primitive (skins, animations).
    mesh_accessors = set()
    streams = []
    for mesh in doc.get("meshes", []):
        for prim in mesh["primitives"]:
            attrs = prim["attributes"]
            points = accessor_array(doc, binary, attrs["POSITION"]).astype(np.float64)
            faces = accessor_array(doc, binary, prim["indices"]).reshape(-1, 3).astype(np.uint32)
            normals = None
            if "NORMAL" in attrs:
                normals = accessor_array(doc, binary, attrs["NORMAL"]).astype(np.float64)
            generic = {}
            names = {}
            for name in sorted(attrs):
                if name in ("POSITION", "NORMAL"):
                    continue
                values = accessor_array(doc, binary, attrs[name])
                if values.dtype == np.float32:
                    values = values.astype(np.float64)
                uid = 10 + len(generic)
                generic[uid] = values
                names[name] = uid
            stream = DracoPy.encode(
                points,
                faces,
                quantization_bits=14,
                compression_level=7,
                normals=normals,
                generic_attributes=generic or None,
                preserve_order=True,
            )
            decoded = DracoPy.decode(stream)
            for a in decoded.attributes:
                if a["attribute_type"] == POSITION:
                    names["POSITION"] = a["unique_id"]
                elif a["attribute_type"] == NORMAL:
                    names["NORMAL"] = a["unique_id"]
            mesh_accessors.update(attrs.values())
            mesh_accessors.add(prim["indices"])
            streams.append((prim, stream, names))
    # Copy the views something else still reads, then the Draco streams.
    kept = {}
    for i, a in enumerate(doc["accessors"]):
        if i in mesh_accessors or "bufferView" not in a:
            continue
        kept.setdefault(a["bufferView"], None)
    for img in doc.get("images", []):
        if "bufferView" in img:
            kept.setdefault(img["bufferView"], None)

    def add_view(data):
        while len(out) % 4:
            out.append(0)
        views.append({"buffer": 0, "byteOffset": len(out), "byteLength": len(data)})
        out.extend(data)
        return len(views) - 1

    for old in sorted(kept):
        v = doc["bufferViews"][old]
        start = v.get("byteOffset", 0)
        new = add_view(binary[start : start + v["byteLength"]])
        for key in ("byteStride", "target"):
            if key in v:
                views[new][key] = v[key]
        kept[old] = new
    for a in doc["accessors"]:
        if "bufferView" in a:
            if a["bufferView"] in kept:
                a["bufferView"] = kept[a["bufferView"]]
            else:
                # A compressed primitive's accessor: its data is in the stream now.
                del a["bufferView"]
                a.pop("byteOffset", None)
    for img in doc.get("images", []):
        if "bufferView" in img:
            img["bufferView"] = kept[img["bufferView"]]
    for prim, stream, names in streams:
        prim.setdefault("extensions", {})["KHR_draco_mesh_compression"] = {
            "bufferView": add_view(stream),
            "attributes": names,
        }
    while len(out) % 4:
        out.append(0)
    doc["bufferViews"] = views
    doc["buffers"] = [{"byteLength": len(out)}]
    for key in ("extensionsUsed", "extensionsRequired"):
        listed = doc.setdefault(key, [])
        if "KHR_draco_mesh_compression" not in listed:
            listed.append("KHR_draco_mesh_compression")
    return doc, bytes(out)


def write_glb(path, doc, binary):
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    length = 12 + 8 + len(text) + 8 + len(binary)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, length))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(binary), 0x004E4942) + binary)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    doc, binary = read_glb(sys.argv[1])
    if not doc.get("meshes"):
        sys.exit(f"{sys.argv[1]}: no mesh to compress")
    doc, binary = compress(doc, binary)
    write_glb(sys.argv[2], doc, binary)


if __name__ == "__main__":
    main()
