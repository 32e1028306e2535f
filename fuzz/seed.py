#!/usr/bin/env python3
"""Builds the seed corpora of the fuzz targets under fuzz/corpus/<target>/ from the examples,
the test meshes and a few small generated PLY, glTF, PNG and TGA files (see FUZZING.md)."""

import base64
import glob
import json
import os
import struct
import sys
import zlib

FUZZ = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(FUZZ)
CORPUS = os.path.join(FUZZ, "corpus")


def put(target, name, data):
    folder = os.path.join(CORPUS, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def png(width, height, rgb, bit_depth=8, colour_type=2):
    """A PNG of `rgb` rows (bytes per row already packed)."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    raw = b"".join(b"\x00" + row for row in rgb)
    header = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw))
            + chunk(b"IEND", b""))


def tga(width, height):
    header = struct.pack("<BBBHHBHHHHBB", 0, 0, 2, 0, 0, 0, 0, 0, width, height, 24, 0)
    return header + bytes([255, 0, 0] * (width * height))


TINY_PNG = png(2, 2, [bytes([255, 0, 0, 0, 255, 0]), bytes([0, 0, 255, 255, 255, 255])])
GREY16_PNG = png(1, 2, [b"\x12\x34", b"\xff\xff"], bit_depth=16, colour_type=0)

# --- scene and render: every example scene, the bench and CLI scenes, and some small ones.
scenes = sorted(glob.glob(os.path.join(ROOT, "examples", "*.toml")))
scenes += [os.path.join(ROOT, "crates/phong-cli/src/builtin.toml"),
           os.path.join(ROOT, "crates/phong/benches/spheres.toml"),
           os.path.join(ROOT, "docs/seeing-why/demo.toml")]
for path in scenes:
    if os.path.exists(path):
        for target in ("scene", "render"):
            put(target, os.path.basename(path), read(path))
SMALL_SCENE = """[render]
width = 6
height = 4
samples = 2
max_depth = 3
model = "blinn-phong"
[camera]
position = [0.0, 0.5, 4.0]
look_at = [0.5, 0.5, 0.0]
[ambient]
intensity = 0.1
[[lights]]
type = "spot"
position = [1.0, 3.0, 3.0]
direction = [0.0, -1.0, -1.0]
cutoff = 30.0
[[lights]]
type = "directional"
direction = [0.0, -1.0, 0.0]
[materials.mirror]
kr = 0.8
[materials.matte]
kd = [0.7, 0.2, 0.2]
ks = 0.3
ns = 20.0
[[objects]]
type = "mesh"
file = "quad.obj"
shading = "gouraud"
rotate = [0.0, 30.0, 0.0]
scale = 1.5
[[objects]]
type = "mesh"
file = "quad.ply"
shading = "flat"
translate = [0.0, 0.0, -1.0]
material = "matte"
[[objects]]
type = "sphere"
center = [0.5, 0.5, 0.5]
radius = 0.3
material = "mirror"
[[objects]]
type = "plane"
point = [0.0, -0.5, 0.0]
normal = [0.0, 1.0, 0.0]
material = "matte"
"""
for target in ("scene", "render"):
    put(target, "small-meshes.toml", SMALL_SCENE)

# --- obj: the test meshes (with their MTL after a NUL byte) and the example sphere.
for obj in sorted(glob.glob(os.path.join(ROOT, "crates/phong/tests/data/*.obj"))):
    mtl = obj[:-4] + ".mtl"
    body = read(obj)
    if len(body) <= 16384:
        put("obj", os.path.basename(obj), body + (b"\x00" + read(mtl) if os.path.exists(mtl) else b""))
for obj in sorted(glob.glob(os.path.join(ROOT, "examples/meshes/*.obj"))):
    put("obj", os.path.basename(obj), read(obj))
put("obj", "features.obj", b"""# polygons, negative indices, groups, continuation lines
mtllib a.mtl
o quad
v 0 0 0
v 1 0 0 \\
  
v 1 1 0 0.5 0.5 0.5
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vn 0 0 1
usemtl red
f 1/1/1 2/2/1 3/3/1 4//1
f -4 -3 -2
s 1
g second
usemtl missing
f 1//1 3//1 4//1
l 1 2
p 3
\x00newmtl red
Kd 1 0 0
Ka 0.1 0.1 0.1
Ks 0.5 0.5 0.5
Ns 50
illum 3
map_Kd tex.png
""")

# --- mtl: the test libraries, and libraries with a texture after a NUL byte.
for mtl in sorted(glob.glob(os.path.join(ROOT, "crates/phong/tests/data/*.mtl"))):
    put("mtl", os.path.basename(mtl), read(mtl))
LIBRARY = b"newmtl a\nKa 0.1 0.2 0.3\nKd 0.5 0.5 0.5\nKs 1 1 1\nNs 100\nKe 0 0 0\nd 1\nillum 2\nmap_Kd -s 1 1 1 tex.png\n"
put("mtl", "png-texture.mtl", LIBRARY + b"\x00" + TINY_PNG)
put("mtl", "grey16-texture.mtl", LIBRARY + b"\x00" + GREY16_PNG)
put("mtl", "tga-texture.mtl", LIBRARY.replace(b"tex.png", b"tex.tga") + b"\x00" + tga(2, 1))


# --- ply: a quad with normals, colours and uv in each format, and a cube of quads.
def ply(fmt, pack):
    vertices = [(0, 0, 0, 0, 0, 1, 255, 0, 0, 0, 0), (1, 0, 0, 0, 0, 1, 0, 255, 0, 1, 0),
                (1, 1, 0, 0, 0, 1, 0, 0, 255, 1, 1), (0, 1, 0, 0, 0, 1, 255, 255, 255, 0, 1)]
    faces = [(0, 1, 2, 3), (0, 2, 3)]
    head = (f"ply\nformat {fmt} 1.0\ncomment fuzz seed\nelement vertex {len(vertices)}\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            "property float s\nproperty float t\n"
            f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
            "element extra 1\nproperty double weight\nend_header\n").encode()
    if fmt == "ascii":
        body = "".join(" ".join(str(v) for v in vertex) + "\n" for vertex in vertices)
        body += "".join(f"{len(face)} " + " ".join(map(str, face)) + "\n" for face in faces)
        return head + (body + "0.5\n").encode()
    body = b"".join(struct.pack(pack + "6f3B2f", *vertex) for vertex in vertices)
    body += b"".join(struct.pack(pack + "B" + "i" * len(face), len(face), *face) for face in faces)
    return head + body + struct.pack(pack + "d", 0.5)


put("ply", "quad-ascii.ply", ply("ascii", ""))
put("ply", "quad-le.ply", ply("binary_little_endian", "<"))
put("ply", "quad-be.ply", ply("binary_big_endian", ">"))
put("ply", "minimal.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
    b"property double z\nelement face 1\nproperty list uint8 uint32 vertex_index\nend_header\n"
    b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")


# --- gltf: small embedded documents and a GLB.
def gltf_document(buffer_uri, indexed=True, mode=4, with_texture=True):
    positions = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    normals = struct.pack("<9f", 0, 0, 1, 0, 0, 1, 0, 0, 1)
    uvs = struct.pack("<6f", 0, 0, 1, 0, 0, 1)
    colours = struct.pack("<12f", 1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1)
    indices = struct.pack("<3H", 0, 1, 2) + b"\x00\x00"
    data = positions + normals + uvs + colours + indices
    views = [(0, 36), (36, 36), (72, 24), (96, 48), (144, 6)]
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"children": [1], "translation": [0, 0, -1], "rotation": [0, 0.7071068, 0, 0.7071068],
             "scale": [1, -1, 1]},
            {"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.5, 0, 0, 1]},
        ],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "COLOR_0": 3},
            "mode": mode, "material": 0}]}],
        "materials": [{"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.5, 0.2, 1.0]},
                       "emissiveFactor": [0.1, 0, 0]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC4"},
            {"bufferView": 4, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in views],
        "buffers": [{"byteLength": len(data)}],
    }
    if buffer_uri:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    if indexed:
        doc["meshes"][0]["primitives"][0]["indices"] = 4
    if with_texture:
        doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(TINY_PNG).decode()}]
        doc["textures"] = [{"source": 0}]
        doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    return doc, data


doc, _ = gltf_document(True)
put("gltf", "triangle.gltf", json.dumps(doc, indent=1))
doc, _ = gltf_document(True, indexed=False, mode=5, with_texture=False)
put("gltf", "strip.gltf", json.dumps(doc))
doc, _ = gltf_document(True, mode=6, with_texture=False)
del doc["scene"], doc["scenes"]
put("gltf", "fan-no-scene.gltf", json.dumps(doc))
doc, data = gltf_document(False, with_texture=False)
text = json.dumps(doc).encode()
text += b" " * (-len(text) % 4)
data += b"\x00" * (-len(data) % 4)
glb = (struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + 8 + len(data))
       + struct.pack("<I4s", len(text), b"JSON") + text
       + struct.pack("<I4s", len(data), b"BIN\x00") + data)
put("gltf", "triangle.glb", glb)

for target in sorted(os.listdir(CORPUS)):
    print(f"{target}: {len(os.listdir(os.path.join(CORPUS, target)))} seeds", file=sys.stderr)
