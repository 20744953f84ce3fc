#!/usr/bin/env python3
"""Writes the hostile import fixtures beside this script (they are committed;
rerun after changing one). Each is a small file that breaks one rule."""
import base64
import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

# One triangle: 3 float positions (36 bytes), 3 u16 indices (6 bytes + 2 pad).
POSITIONS = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
INDICES = struct.pack("<3H", 0, 1, 2) + b"\0\0"
BIN = POSITIONS + INDICES


def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(b).decode()


def triangle(buffer, position_count=3, view0_length=36, indices=INDICES, **extra):
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "Tri", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": position_count, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": view0_length},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
        ],
        "buffers": [buffer],
    }
    doc.update(extra)
    return doc


def write(name, content):
    """Bytes and text as they are, anything else as JSON."""
    if isinstance(content, bytes):
        mode = "wb"
    elif isinstance(content, str):
        mode = "w"
    else:
        mode = "w"
        content = json.dumps(content, indent=1) + "\n"
    with open(os.path.join(HERE, name), mode) as f:
        f.write(content)


def glb(doc, bin_bytes, json_length_delta=0, bin_length_delta=0):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    body = struct.pack("<II", len(js) + json_length_delta, 0x4E4F534A) + js
    body += struct.pack("<II", len(bin_bytes) + bin_length_delta, 0x004E4942) + bin_bytes
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


inline = {"byteLength": len(BIN), "uri": data_uri(BIN)}

# URIs that leave the project.
write("image_escape.gltf",
      triangle(inline, images=[{"uri": "../../../../etc/passwd"}]))
write("buffer_file_uri.gltf", triangle({"byteLength": len(BIN), "uri": "file:///etc/passwd"}))
# Percent-encoded "../meshes/Box.gltf": a real file, outside the fixtures' folder.
write("buffer_encoded_dotdot.gltf",
      triangle({"byteLength": 648, "uri": "%2e%2E/meshes/Box.gltf"}))

# Sizes that lie.
write("accessor_overrun.gltf", triangle(inline, position_count=1000, view0_length=36))
write("view_overrun.gltf", triangle(inline, view0_length=4096))
write("bytelength_lie.gltf", triangle({"byteLength": 4096, "uri": data_uri(BIN)}))
write("huge_count.gltf", triangle(inline, position_count=2**53))
write("negative_count.gltf", triangle(inline, position_count=-3))
write("index_overrun.gltf",
      triangle({"byteLength": len(BIN), "uri": data_uri(POSITIONS + struct.pack("<3H", 0, 1, 3)
                                                         + b"\0\0")}))
glb_doc = triangle({"byteLength": len(BIN)})
# BIN chunk length 8 bytes longer than the data, and buffer 0 as long: tinygltf
# 2.7 alone copies those 8 bytes from past the end of the file (ASan: a
# heap-buffer-overflow read in LoadFromString).
write("bin_chunk_overrun.glb",
      glb(triangle({"byteLength": len(BIN) + 8}), BIN, bin_length_delta=8))
# Buffer 0 claims more than the BIN chunk holds.
write("glb_bytelength_lie.glb", glb(triangle({"byteLength": 4096}), BIN))
# JSON chunk length past the end of the file.
write("json_chunk_overrun.glb", glb(glb_doc, BIN, json_length_delta=1 << 20))

# OBJ.
write("bad_indices.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n")
write("negative_indices.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -3\nf -1 -2 -4\n")
write("mtllib_absolute.obj", "mtllib /etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
write("mtllib_dotdot.obj", "# a model\nmtllib ok.mtl ../../x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
write("mtllib_uri.obj", "mtllib file:///etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
