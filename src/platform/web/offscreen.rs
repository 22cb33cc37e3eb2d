//! The off-screen textures the renderer draws into and egui shows.

/// An off-screen colour texture registered with egui.
pub struct Offscreen {
    _texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub id: egui::TextureId,
    pub size: (u32, u32),
}

impl Offscreen {
    /// Makes `slot` a texture of `size`, registered with egui (its id kept when resized).
    pub fn ensure(
        slot: &mut Option<Offscreen>,
        rs: &egui_wgpu::RenderState,
        size: (u32, u32),
        label: &str,
    ) {
        if slot.as_ref().is_some_and(|o| o.size == size) {
            return;
        }
        let (texture, view) = crate::render::texture_2d(
            &rs.device,
            label,
            size,
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let mut egui_renderer = rs.renderer.write();
        let id = match slot.take() {
            Some(old) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(
                    &rs.device,
                    &view,
                    wgpu::FilterMode::Linear,
                    old.id,
                );
                old.id
            }
            None => {
                egui_renderer.register_native_texture(&rs.device, &view, wgpu::FilterMode::Linear)
            }
        };
        *slot = Some(Offscreen {
            _texture: texture,
            view,
            id,
            size,
        });
    }
}
