//! Surface materials of imported models: base colour textures and alpha masks.
//!
//! Only a scene that needs them has them ([`Scene::materials`](crate::scene::Scene::materials) is
//! `None` for the procedural scenes, and for a glTF model whose materials are plain colours and
//! opaque): then the GPU gets a second vertex stream, [`Surface`] (texture coordinate and material,
//! 12 bytes a vertex), one 2D texture array holding every base colour texture as one layer, and a
//! table of materials.
//!
//! - **One layer size.** Every texture is resampled to one square power-of-two size, so one
//!   array holds them all and a material is a layer index (WebGL2 has texture arrays but no
//!   bindless textures). The size is the largest texture's longer side rounded up to a power of
//!   two, at most [`MAX_LAYER_SIZE`], halved until the array with its mip chain fits
//!   [`TEXTURE_BUDGET_BYTES`]. Texture coordinates are unchanged by this: a layer covers `[0, 1]`
//!   as the texture did, and the sampler repeats as glTF's default does.
//! - **Layer 0 is white** (1 in every channel), the layer of a material without a texture, so the
//!   shader always samples (a sample under a branch on the material would leave uniform
//!   control flow, which implicit derivatives need).
//! - **Mip levels** are made here with a triangle filter on the sRGB bytes (not in linear light:
//!   a small darkening of high-contrast texture detail at a distance, which shading hides).
//! - **Alpha mask** (glTF `alphaMode: MASK`): a fragment is kept where the base colour's alpha
//!   (factor times texture) is at least the cutoff. The shadow pass tests it only for objects
//!   whose material is masked ([`super::Object::masked`]); every other caster keeps the
//!   depth-only path. `BLEND` is drawn as opaque (a shadow map holds one depth a texel).

use image::{RgbaImage, imageops::FilterType};

/// The largest layer side, texels.
pub const MAX_LAYER_SIZE: u32 = 1024;

/// The most bytes the texture array may take with its mips (RGBA8).
pub const TEXTURE_BUDGET_BYTES: u64 = 96 << 20;

/// The most materials a scene has; further materials of a file are drawn as the default one
/// (white, opaque), so the table fits one uniform buffer on every backend.
pub const MAX_MATERIALS: usize = 256;

/// The most layers (textures plus the white one): WebGPU's and WebGL2's guaranteed minimum.
pub const MAX_LAYERS: usize = 256;

/// One vertex's texture coordinate and material (the second vertex stream, 12 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Surface {
    /// Base colour texture coordinate (glTF's: origin at the image's top left).
    pub uv: [f32; 2],
    /// Index into [`Materials::materials`]; 0 is the default material.
    pub material: u32,
}

/// A material as the shaders read it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// The layer of the base colour texture; 0 (white) where there is none.
    pub layer: u32,
    /// Alpha factor, multiplied by the texture's alpha.
    pub alpha: f32,
    /// `Some(cutoff)` where the material is alpha-masked: kept where alpha >= cutoff.
    pub alpha_cutoff: Option<f32>,
}

impl Material {
    /// The default material: white, opaque.
    pub const DEFAULT: Material = Material {
        layer: 0,
        alpha: 1.0,
        alpha_cutoff: None,
    };

    /// Whether fragments of this material are tested against its alpha.
    pub fn masked(&self) -> bool {
        self.alpha_cutoff.is_some()
    }

    /// The shader's vec4: layer, cutoff (-1 when not masked), alpha factor, 0.
    pub fn packed(&self) -> [f32; 4] {
        [
            self.layer as f32,
            self.alpha_cutoff.unwrap_or(-1.0),
            self.alpha,
            0.0,
        ]
    }
}

/// A scene's textures and materials.
#[derive(Clone, Debug, PartialEq)]
pub struct Materials {
    /// The side of every layer, texels (a power of two).
    pub layer_size: u32,
    /// Per layer, its mip levels from full size down to 1x1, each RGBA8 in sRGB, rows top down.
    /// Layer 0 is white.
    pub layers: Vec<Vec<Vec<u8>>>,
    /// The material table; entry 0 is [`Material::DEFAULT`].
    pub materials: Vec<Material>,
}

impl Materials {
    /// Builds the layers from decoded textures (each becomes layer `1 + its index`) and the
    /// table from `materials`, whose `layer` fields already count from 1 for textures.
    pub fn new(textures: &[RgbaImage], materials: Vec<Material>) -> Materials {
        let layers = 1 + textures.len();
        let size = layer_size(textures.iter().map(|t| t.width().max(t.height())), layers);
        let white = RgbaImage::from_pixel(size, size, image::Rgba([255; 4]));
        let layers = std::iter::once(&white)
            .chain(textures)
            .map(|t| mip_chain(t, size))
            .collect();
        let mut table = vec![Material::DEFAULT];
        table.extend(materials);
        Materials {
            layer_size: size,
            layers,
            materials: table,
        }
    }

    /// Number of mip levels of every layer.
    pub fn mip_levels(&self) -> u32 {
        self.layer_size.ilog2() + 1
    }

    /// Bytes of the array with its mips.
    pub fn texture_bytes(&self) -> u64 {
        self.layers.iter().flatten().map(|l| l.len() as u64).sum()
    }

    /// Whether any material is alpha-masked.
    pub fn any_masked(&self) -> bool {
        self.materials.iter().any(Material::masked)
    }
}

/// The layer side for textures whose longer sides are `sides`, in an array of `layers`: the
/// largest side rounded up to a power of two, at most [`MAX_LAYER_SIZE`], halved while the array
/// with its mips (4/3 of the top level) exceeds [`TEXTURE_BUDGET_BYTES`]; at least 1.
pub fn layer_size(sides: impl Iterator<Item = u32>, layers: usize) -> u32 {
    let largest = sides.max().unwrap_or(1).max(1);
    let mut size = largest.next_power_of_two().min(MAX_LAYER_SIZE);
    let bytes = |s: u32| u64::from(s) * u64::from(s) * 4 * 4 / 3 * layers as u64;
    while size > 1 && bytes(size) > TEXTURE_BUDGET_BYTES {
        size /= 2;
    }
    size
}

/// `image` resampled to `size` x `size`, then halved down to 1x1.
fn mip_chain(image: &RgbaImage, size: u32) -> Vec<Vec<u8>> {
    let mut level = if image.width() == size && image.height() == size {
        image.clone()
    } else {
        image::imageops::resize(image, size, size, FilterType::Triangle)
    };
    let mut chain = Vec::with_capacity(size.ilog2() as usize + 1);
    loop {
        let side = level.width();
        let next = (side > 1)
            .then(|| image::imageops::resize(&level, side / 2, side / 2, FilterType::Triangle));
        chain.push(level.into_raw());
        match next {
            Some(n) => level = n,
            None => return chain,
        }
    }
}

/// Decodes a texture (PNG or JPEG, found from its bytes), refusing one larger than 8192 texels
/// a side or needing more than 256 MB, as a one-line error.
pub fn decode(bytes: &[u8]) -> Result<RgbaImage, String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read the image: {e}"))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(8192);
    limits.max_image_height = Some(8192);
    limits.max_alloc = Some(256 << 20);
    reader.limits(limits);
    let decoded = reader
        .decode()
        .map_err(|e| format!("cannot decode the image: {e}"))?;
    Ok(decoded.into_rgba8())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_size_is_the_largest_side_in_budget() {
        assert_eq!(layer_size([100, 300].into_iter(), 3), 512);
        assert_eq!(layer_size([4096].into_iter(), 2), MAX_LAYER_SIZE);
        assert_eq!(layer_size(std::iter::empty(), 1), 1);
        // 200 layers of 1024 would be 1.1 GB: halved to 256 (70 MB).
        let s = layer_size([1024].into_iter(), 200);
        assert_eq!(s, 256);
        assert!(u64::from(s * s) * 4 * 4 / 3 * 200 <= TEXTURE_BUDGET_BYTES);
    }

    #[test]
    fn layers_have_full_mip_chains_and_layer_zero_is_white() {
        let red = RgbaImage::from_pixel(5, 3, image::Rgba([255, 0, 0, 128]));
        let m = Materials::new(
            &[red],
            vec![Material {
                layer: 1,
                alpha: 1.0,
                alpha_cutoff: Some(0.5),
            }],
        );
        assert_eq!(m.layer_size, 8);
        assert_eq!(m.mip_levels(), 4);
        assert_eq!(m.layers.len(), 2);
        for layer in &m.layers {
            let sides: Vec<usize> = layer.iter().map(|l| l.len() / 4).collect();
            assert_eq!(sides, vec![64, 16, 4, 1]);
        }
        assert!(m.layers[0].iter().flatten().all(|&b| b == 255));
        // A uniform image stays uniform at every level.
        assert!(
            m.layers[1]
                .iter()
                .all(|l| l.chunks(4).all(|p| p == [255, 0, 0, 128]))
        );
        assert_eq!(m.materials[0], Material::DEFAULT);
        assert!(m.any_masked());
        assert_eq!(m.materials[1].packed(), [1.0, 0.5, 1.0, 0.0]);
    }

    #[test]
    fn broken_and_huge_images_are_one_line_errors() {
        let e = decode(b"not an image").expect_err("not an image");
        assert!(e.starts_with("cannot "), "{e}");
        // A PNG header claiming 100000 x 100000 texels.
        let mut png = Vec::new();
        image::RgbaImage::new(1, 1)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .expect("png");
        png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
        png[20..24].copy_from_slice(&100_000u32.to_be_bytes());
        let e = decode(&png).expect_err("too large");
        assert!(!e.contains('\n'), "{e}");
    }
}
