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
