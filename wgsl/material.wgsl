// Materials of a textured scene (src/scene/material.rs): group 1 of the textured main
// pipelines and of the masked shadow pipeline. Entry points that do not use them (every
// pipeline of a scene without textures) need no such group.

// One vec4 per material: x the texture layer, y the alpha cutoff (-1: not masked), z the alpha
// factor. Must match Material::packed and MAX_MATERIALS.
struct MaterialTable {
    entries: array<vec4<f32>, 256>,
}

@group(1) @binding(0) var<uniform> materials: MaterialTable;
@group(1) @binding(1) var base_color_textures: texture_2d_array<f32>;
@group(1) @binding(2) var base_color_sampler: sampler;

// Base colour of material m at uv: rgb linear (the texture is sRGB), a the alpha. Always
// sampled, in uniform control flow: a material without a texture reads layer 0, white.
fn base_color_at(m: u32, uv: vec2<f32>) -> vec4<f32> {
    let e = materials.entries[min(m, 255u)];
    let t = textureSample(base_color_textures, base_color_sampler, uv, i32(e.x));
    return vec4<f32>(t.rgb, t.a * e.z);
}

// Whether a fragment of material m with alpha a is cut away by the material's mask.
fn masked_out(m: u32, a: f32) -> bool {
    return a < materials.entries[min(m, 255u)].y;
}
