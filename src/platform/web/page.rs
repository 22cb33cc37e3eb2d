//! The page around the canvas: its `#status` element, the URL fragment, and the device's
//! errors gathered for the panel.

use std::sync::Mutex;

use wasm_bindgen::JsValue;

/// Calls `f` with the page's `#status` element, where there is one.
pub fn status(f: impl FnOnce(&web_sys::Element)) {
    if let Some(el) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("status"))
    {
        f(&el);
    }
}

/// The URL fragment, with its `#`.
pub fn location_hash() -> String {
    web_sys::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default()
}

/// The plan benchmark asked for by the URL's query (`?planbench=N`: `N` plans of each case,
/// 1 to 1000; see [`crate::app::plan_bench`]): `Ok(None)` where none is asked, a one-line
/// error where `N` is not such a number.
pub fn plan_bench_reps() -> Result<Option<usize>, String> {
    let search = web_sys::window()
        .and_then(|w| w.location().search().ok())
        .unwrap_or_default();
    let Some(value) = search
        .trim_start_matches('?')
        .split('&')
        .find_map(|kv| kv.strip_prefix("planbench="))
    else {
        return Ok(None);
    };
    match value.parse::<usize>() {
        Ok(n) if (1..=1000).contains(&n) => Ok(Some(n)),
        _ => Err(format!(
            "planbench={value}: the plans per case must be a whole number from 1 to 1000; no benchmark run"
        )),
    }
}

/// Replaces the URL fragment with `#fragment`, without a new history entry.
pub fn replace_fragment(fragment: &str) {
    if let Some(h) = web_sys::window().and_then(|w| w.history().ok()) {
        let _ = h.replace_state_with_url(&JsValue::NULL, "", Some(&format!("#{fragment}")));
    }
}

/// The device's uncaptured errors and its loss, one line each as they happen (also on the
/// console), for the panel.
pub fn watch_device(device: &wgpu::Device) -> crate::render::device_errors::DeviceErrors {
    crate::render::device_errors::DeviceErrors::watch(device, |line| {
        web_sys::console::error_1(&line.into());
    })
}

/// Opens the page's file picker (`#gltf-file`; `web/main.js` reads the file picked). Called in
/// the frame after the panel's button was clicked, which is within the click's transient user
/// activation, as browsers require of a file picker.
pub fn open_model_picker() {
    use wasm_bindgen::JsCast;
    if let Some(input) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("gltf-file"))
        .and_then(|e| e.dyn_into::<web_sys::HtmlElement>().ok())
    {
        input.click();
    }
}

/// Models the page handed over ([`super::load_model`]) and not loaded yet.
static MODELS: Mutex<Vec<Model>> = Mutex::new(Vec::new());

/// A model's file name and its bytes, or why they could not be read.
pub type Model = (String, Result<Vec<u8>, String>);

/// Queues a model for the next frame.
pub fn queue_model(name: String, bytes: Result<Vec<u8>, String>) {
    if let Ok(mut q) = MODELS.lock() {
        q.push((name, bytes));
    }
}

/// The models to load this frame: those read since the last (from the page's file input, and
/// from files dropped on the canvas, which are read asynchronously as the browser requires and
/// queued when read).
pub fn models(ui: &egui::Ui) -> Vec<Model> {
    for file in ui.input(|i| i.raw.dropped_files.clone()) {
        let name = file.path().display().to_string();
        wasm_bindgen_futures::spawn_local(async move {
            let bytes = file.bytes_async().await;
            queue_model(
                name,
                bytes.map_err(|e| format!("cannot read the file: {e}")),
            );
        });
    }
    MODELS
        .lock()
        .map(|mut q| q.drain(..).collect())
        .unwrap_or_default()
}
