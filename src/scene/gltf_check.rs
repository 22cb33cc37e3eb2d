//! Our own checks of a glTF document's JSON before the `gltf` crate validates it, and the guard
//! around every call into that crate.
//!
//! The crate's validation indexes its arrays with the file's indices before it has checked them
//! (gltf-json 1.4.1 panics with "index out of bounds" on a primitive whose `POSITION` names an
//! accessor that does not exist). So every index the format has is checked here first, on the
//! document's JSON, against the array it points into: a file that fails gets one line naming
//! the place (`meshes[0].primitives[0].attributes.POSITION = 7, but there are 3 accessors`).
//! And [`guarded`] turns any panic left inside the crate into the same kind of one-line error,
//! without the panic message and backtrace on standard error.

use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Once;

use serde_json::Value;

/// Every place in a glTF 2.0 document that holds an index, and the top-level array it points
/// into. In the paths `*` is every element of an array and `~` every value of an object; a
/// target `animations/#/samplers` is the samplers of the same animation (the first `*`).
const REFERENCES: &[(&str, &str)] = &[
    ("scene", "scenes"),
    ("scenes/*/nodes/*", "nodes"),
    ("nodes/*/camera", "cameras"),
    ("nodes/*/children/*", "nodes"),
    ("nodes/*/skin", "skins"),
    ("nodes/*/mesh", "meshes"),
    (
        "nodes/*/extensions/EXT_mesh_gpu_instancing/attributes/~",
        "accessors",
    ),
    ("meshes/*/primitives/*/attributes/~", "accessors"),
    ("meshes/*/primitives/*/indices", "accessors"),
    ("meshes/*/primitives/*/material", "materials"),
    ("meshes/*/primitives/*/targets/*/~", "accessors"),
    ("accessors/*/bufferView", "bufferViews"),
    ("accessors/*/sparse/indices/bufferView", "bufferViews"),
    ("accessors/*/sparse/values/bufferView", "bufferViews"),
    ("bufferViews/*/buffer", "buffers"),
    (
        "materials/*/pbrMetallicRoughness/baseColorTexture/index",
        "textures",
    ),
    (
        "materials/*/pbrMetallicRoughness/metallicRoughnessTexture/index",
        "textures",
    ),
    ("materials/*/normalTexture/index", "textures"),
    ("materials/*/occlusionTexture/index", "textures"),
    ("materials/*/emissiveTexture/index", "textures"),
    ("textures/*/sampler", "samplers"),
    ("textures/*/source", "images"),
    ("images/*/bufferView", "bufferViews"),
    ("skins/*/inverseBindMatrices", "accessors"),
    ("skins/*/skeleton", "nodes"),
    ("skins/*/joints/*", "nodes"),
    ("animations/*/channels/*/sampler", "animations/#/samplers"),
    ("animations/*/channels/*/target/node", "nodes"),
    ("animations/*/samplers/*/input", "accessors"),
    ("animations/*/samplers/*/output", "accessors"),
];

/// The places the paths of `REFERENCES` name (for the tests: every one of them is tried).
pub fn reference_paths() -> impl Iterator<Item = (&'static str, &'static str)> {
    REFERENCES.iter().copied()
}

/// One value found at a path: where it is (for the message), the index of the first `*`
/// (for a target local to that element), and the value.
struct Found<'a> {
    place: String,
    first: Option<usize>,
    value: &'a Value,
}

fn walk<'a>(
    v: &'a Value,
    steps: &[&str],
    place: String,
    first: Option<usize>,
    out: &mut Vec<Found<'a>>,
) {
    let Some((step, rest)) = steps.split_first() else {
        out.push(Found {
            place,
            first,
            value: v,
        });
        return;
    };
    match *step {
        "*" => {
            if let Some(items) = v.as_array() {
                for (i, item) in items.iter().enumerate() {
                    walk(item, rest, format!("{place}[{i}]"), first.or(Some(i)), out);
                }
            }
        }
        "~" => {
            if let Some(map) = v.as_object() {
                for (key, item) in map {
                    walk(item, rest, format!("{place}.{key}"), first, out);
                }
            }
        }
        key => {
            if let Some(item) = v.get(key) {
                let place = if place.is_empty() {
                    key.to_string()
                } else {
                    format!("{place}.{key}")
                };
                walk(item, rest, place, first, out);
            }
        }
    }
}

/// The length of the array at a `/`-separated path of the root (0 where there is none).
fn array_len(root: &Value, target: &str, first: Option<usize>) -> usize {
    let mut v = root;
    for step in target.split('/') {
        let next = if step == "#" {
            first.and_then(|i| v.get(i))
        } else {
            v.get(step)
        };
        match next {
            Some(n) => v = n,
            None => return 0,
        }
    }
    v.as_array().map_or(0, Vec::len)
}

/// Checks every index of the document against the array it points into.
pub fn check_indices(root: &Value) -> Result<(), String> {
    if !root.is_object() {
        return Err("the JSON is not an object".into());
    }
    for (path, target) in REFERENCES {
        let steps: Vec<&str> = path.split('/').collect();
        let mut found = Vec::new();
        walk(root, &steps, String::new(), None, &mut found);
        for f in found {
            let len = array_len(root, target, f.first);
            let name = target.rsplit('/').next().unwrap_or(target);
            let Some(i) = f.value.as_u64() else {
                return Err(format!("{} = {} is not an index", f.place, f.value));
            };
            if i >= len as u64 {
                return Err(format!(
                    "{} = {i} does not exist: {name} has {len} {}",
                    f.place,
                    if len == 1 { "entry" } else { "entries" }
                ));
            }
        }
    }
    Ok(())
}

/// The JSON of a `.glb` or `.gltf` file's bytes (as the `gltf` crate reads it).
pub fn document_json(bytes: &[u8]) -> Result<Value, String> {
    let json: Vec<u8> = if bytes.starts_with(b"glTF") {
        gltf::Glb::from_slice(bytes)
            .map_err(|e| format!("not a valid glTF file: {e}"))?
            .json
            .into_owned()
    } else {
        bytes.to_vec()
    };
    serde_json::from_slice(&json).map_err(|e| format!("not a valid glTF file: {e}"))
}

thread_local! {
    /// Whether this thread is inside [`guarded`]: its panics are reported as errors, not printed.
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

static QUIET_HOOK: Once = Once::new();

/// Runs `f`, turning a panic inside it (in the `gltf` crate, say) into `Err` with the panic's
/// message. The process-wide panic hook is wrapped once so that it stays silent for a panic on a
/// thread inside `guarded` and behaves as before everywhere else.
pub fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let outer = GUARDED.with(|g| g.replace(true));
    let result = catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(outer));
    result.unwrap_or_else(|payload| {
        let why = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        Err(format!(
            "the glTF reader failed on this file ({why}); the file is malformed"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_panic_becomes_an_error_and_the_hook_is_restored_after() {
        let r: Result<(), String> = guarded(|| panic!("boom {}", 7));
        let e = r.expect_err("a panic is an error");
        assert!(e.contains("boom 7"), "{e}");
        assert!(!GUARDED.with(Cell::get));
        assert_eq!(guarded(|| Ok(3)), Ok(3));
    }

    #[test]
    fn local_targets_count_the_same_animation() {
        let doc = json!({
            "animations": [
                {"channels": [{"sampler": 0, "target": {"path": "scale"}}],
                 "samplers": [{"input": 0, "output": 0}]},
                {"channels": [{"sampler": 1, "target": {"path": "scale"}}],
                 "samplers": [{"input": 0, "output": 0}]}
            ],
            "accessors": [{}]
        });
        let e = check_indices(&doc).expect_err("second animation has one sampler");
        assert_eq!(
            e,
            "animations[1].channels[0].sampler = 1 does not exist: samplers has 1 entry"
        );
    }
}
