//! Where a glTF file's buffers and images come from: a `data:` URI, or (natively) a file
//! beside the model. Shared by the importer (`gltf_import`, buffers) and the materials
//! (`gltf_material`, images), which therefore do not import each other.

use base64::Engine;

/// Where external buffers (`"uri": "model.bin"`) are read from.
pub enum BufferSource<'a> {
    /// The directory of the `.gltf` file (native).
    Directory(&'a std::path::Path),
    /// None: only `.glb` and embedded (`data:`) buffers work (the browser, dropped files).
    None,
}

/// The bytes a URI names: a `data:` URI's, or (natively) a file's beside the model.
pub(super) fn read_uri(uri: &str, external: &BufferSource) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or("a data: URI that is not base64")?;
        return base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| format!("bad base64: {e}"));
    }
    match external {
        BufferSource::None => Err(
            "an external file, which cannot be read here: use a .glb or a .gltf with embedded buffers"
                .into(),
        ),
        #[cfg(not(target_arch = "wasm32"))]
        BufferSource::Directory(dir) => {
            let name = percent_encoding::percent_decode_str(uri)
                .decode_utf8_lossy()
                .into_owned();
            if name.contains("..") || name.starts_with('/') || name.contains(':') {
                return Err("a file outside the model's directory".into());
            }
            let path = dir.join(&name);
            std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
        }
        #[cfg(target_arch = "wasm32")]
        BufferSource::Directory(_) => Err("an external file, which cannot be read here".into()),
    }
}
