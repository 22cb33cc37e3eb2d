//! The materials of a glTF file as [`Materials`]: base colour textures (decoded once each,
//! where a drawn primitive uses them) and alpha masks. A material that needs neither is the
//! default (index 0): its colour factor is in the vertex colour already.
//!
//! A texture that cannot be read or decoded (an external image in the browser, WebP or
//! KTX2, a broken file) leaves its material untextured and is named in [`Looks::notes`];
//! the model still loads.

use std::collections::HashMap;

use image::RgbaImage;

use super::gltf_uri::{BufferSource, read_uri};
use super::material::{self, MAX_LAYERS, MAX_MATERIALS, Material, Materials};

/// A primitive's material as the importer applies it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Look {
    /// Index into the material table (0: the default, nothing per vertex needed).
    pub material: u32,
    /// The texture coordinate set the base colour texture reads, where it has one.
    pub tex_coord: Option<u32>,
    /// Whether the material is alpha-masked.
    pub masked: bool,
}

impl Look {
    const DEFAULT: Look = Look {
        material: 0,
        tex_coord: None,
        masked: false,
    };
}

/// The materials and textures met so far.
pub(super) struct Looks<'a> {
    buffers: &'a [Vec<u8>],
    external: &'a BufferSource<'a>,
    /// Decoded textures; texture `i` is layer `i + 1`.
    textures: Vec<RgbaImage>,
    /// glTF image index to its layer (`None`: could not be decoded).
    layer_of: HashMap<usize, Option<u32>>,
    /// The table without its default entry.
    table: Vec<Material>,
    /// glTF material index to its look.
    look_of: HashMap<usize, Look>,
    /// What was left out, one line each.
    pub notes: Vec<String>,
}

impl<'a> Looks<'a> {
    pub(super) fn new(buffers: &'a [Vec<u8>], external: &'a BufferSource<'a>) -> Self {
        Self {
            buffers,
            external,
            textures: Vec::new(),
            layer_of: HashMap::new(),
            table: Vec::new(),
            look_of: HashMap::new(),
            notes: Vec::new(),
        }
    }

    /// The look of `m` (the file's default material where it has no index).
    pub(super) fn look(&mut self, m: &gltf::Material) -> Look {
        let Some(index) = m.index() else {
            return Look::DEFAULT;
        };
        if let Some(&look) = self.look_of.get(&index) {
            return look;
        }
        let pbr = m.pbr_metallic_roughness();
        let texture = pbr.base_color_texture();
        let layer = texture
            .as_ref()
            .and_then(|t| self.layer(&t.texture().source(), index));
        let masked = m.alpha_mode() == gltf::material::AlphaMode::Mask;
        let look = if layer.is_none() && !masked {
            Look::DEFAULT
        } else if self.table.len() + 1 >= MAX_MATERIALS {
            self.notes.push(format!(
                "material {index}: past the {MAX_MATERIALS} materials kept, drawn plain"
            ));
            Look::DEFAULT
        } else {
            self.table.push(Material {
                layer: layer.unwrap_or(0),
                alpha: pbr.base_color_factor()[3].clamp(0.0, 1.0),
                alpha_cutoff: masked.then(|| m.alpha_cutoff().unwrap_or(0.5)),
            });
            Look {
                material: self.table.len() as u32,
                tex_coord: layer.and(texture.map(|t| t.tex_coord())),
                masked,
            }
        };
        self.look_of.insert(index, look);
        look
    }

    /// The layer of image `image`, decoded on first use.
    fn layer(&mut self, image: &gltf::Image, material: usize) -> Option<u32> {
        if let Some(&layer) = self.layer_of.get(&image.index()) {
            return layer;
        }
        let layer = if self.textures.len() + 1 >= MAX_LAYERS {
            self.notes.push(format!(
                "image {}: past the {MAX_LAYERS} textures kept",
                image.index()
            ));
            None
        } else {
            match self.bytes(image).and_then(|b| material::decode(&b)) {
                Ok(decoded) => {
                    self.textures.push(decoded);
                    Some(self.textures.len() as u32)
                }
                Err(e) => {
                    self.notes.push(format!(
                        "image {} (material {material}) left out: {e}",
                        image.index()
                    ));
                    None
                }
            }
        };
        self.layer_of.insert(image.index(), layer);
        layer
    }

    /// The encoded bytes of an image, from its buffer view or URI.
    fn bytes(&self, image: &gltf::Image) -> Result<Vec<u8>, String> {
        match image.source() {
            gltf::image::Source::View { view, .. } => {
                let data = self
                    .buffers
                    .get(view.buffer().index())
                    .ok_or("its buffer does not exist")?;
                data.get(view.offset()..view.offset() + view.length())
                    .map(<[u8]>::to_vec)
                    .ok_or_else(|| "its buffer view lies past its buffer".into())
            }
            gltf::image::Source::Uri { uri, .. } => read_uri(uri, self.external),
        }
    }

    /// The scene's materials, or `None` where no drawn primitive needs one.
    pub(super) fn finish(self) -> Option<Materials> {
        (!self.table.is_empty()).then(|| Materials::new(&self.textures, self.table))
    }
}
