//! glTF files the tests write themselves: a unit cube as .glb and as .gltf with an embedded
//! buffer (no file made by others goes into the repository).

use base64::Engine;
use glam::Vec3;
use serde_json::{Value, json};

/// A unit cube centred on the origin: 24 vertices (positions then normals, f32) and 36 u16
/// indices, counter-clockwise seen from outside.
pub fn cube() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u16>) {
    let mut pos = Vec::new();
    let mut nor = Vec::new();
    let mut idx = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0f32; 3];
            n[axis] = sign;
            let n3 = Vec3::from(n);
            let u = Vec3::from([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]][axis]);
            let v = n3.cross(u);
            let base = pos.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                pos.push((0.5 * (n3 + u * a + v * b)).to_array());
                nor.push(n);
            }
            idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (pos, nor, idx)
}

pub fn bytes_of<T: bytemuck::Pod>(v: &[T]) -> Vec<u8> {
    bytemuck::cast_slice(v).to_vec()
}

/// The cube's binary buffer and a document using it through `buffer` (its JSON object).
pub fn cube_document(buffer: Value, node: Value) -> (Value, Vec<u8>) {
    let (pos, nor, idx) = cube();
    let mut bin = bytes_of(&pos);
    let nor_off = bin.len();
    bin.extend(bytes_of(&nor));
    let idx_off = bin.len();
    bin.extend(bytes_of(&idx));
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut buffer = buffer;
    buffer["byteLength"] = json!(bin.len());
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [node],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1},
            "indices": 2,
            "material": 0
        }]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.1, 1.0]}}],
        "buffers": [buffer],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": nor_off},
            {"buffer": 0, "byteOffset": nor_off, "byteLength": idx_off - nor_off},
            {"buffer": 0, "byteOffset": idx_off, "byteLength": idx.len() * 2}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": pos.len(), "type": "VEC3",
             "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": nor.len(), "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": idx.len(), "type": "SCALAR"}
        ]
    });
    (doc, bin)
}

/// A GLB container: header, JSON chunk (space padded), BIN chunk (zero padded).
pub fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).expect("json");
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(bin);
    out
}

pub fn cube_glb(node: Value) -> Vec<u8> {
    let (doc, bin) = cube_document(json!({}), node);
    glb(&doc, &bin)
}

pub fn embedded(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut doc = doc.clone();
    let b64 = base64::engine::general_purpose::STANDARD.encode(bin);
    doc["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{b64}"));
    serde_json::to_vec(&doc).expect("json")
}

/// A PNG of `w` x `h` texels: the left half opaque red, the right half green with alpha 0.
pub fn half_clear_png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, _| {
        if x < w / 2 {
            image::Rgba([230, 20, 20, 255])
        } else {
            image::Rgba([20, 230, 20, 0])
        }
    });
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png");
    png
}

/// A "leaf card": a 2 m x 2 m upright quad (x in [-1, 1], y in [0, 2], facing +z), textured
/// with [`half_clear_png`] (u from 0 at x = -1 to 1 at x = 1) through a white base colour
/// factor, `alpha_mode` "MASK" (cutoff 0.5) or "OPAQUE". As .glb, the PNG in a buffer view.
pub fn card_glb(alpha_mode: &str) -> Vec<u8> {
    let pos: [[f32; 3]; 4] = [
        [-1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 2.0, 0.0],
        [-1.0, 2.0, 0.0],
    ];
    let nor = [[0.0f32, 0.0, 1.0]; 4];
    let uv: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let png = half_clear_png(16, 16);
    let mut bin = Vec::new();
    let mut views = Vec::new();
    for part in [
        bytes_of(&pos),
        bytes_of(&nor),
        bytes_of(&uv),
        bytes_of(&idx),
        png,
    ] {
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": part.len()}));
        bin.extend(part);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
    }
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
            "indices": 3,
            "material": 0
        }]}],
        "materials": [{
            "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                                     "baseColorTexture": {"index": 0}},
            "alphaMode": alpha_mode,
            "alphaCutoff": 0.5,
            "doubleSided": true
        }],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{}],
        "images": [{"bufferView": 4, "mimeType": "image/png"}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-1.0, 0.0, 0.0], "max": [1.0, 2.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    });
    glb(&doc, &bin)
}
