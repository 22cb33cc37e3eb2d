// Page glue: check that the browser can render at all, then start the wasm app.
const status = document.getElementById('status');
const message = document.getElementById('message');

function fail(text) {
  status.dataset.state = 'error';
  status.dataset.error = text;
  message.textContent = text;
  message.hidden = false;
  console.warn(text);
}

function hasWebGL2() {
  try {
    return !!document.createElement('canvas').getContext('webgl2');
  } catch (e) {
    return false;
  }
}

async function main() {
  const webgpu = 'gpu' in navigator && !!(await navigator.gpu.requestAdapter().catch(() => null));
  status.dataset.webgpu = String(webgpu);
  if (!webgpu && !hasWebGL2()) {
    fail('This browser has neither WebGPU nor WebGL2, so it cannot draw the demo. ' +
         'Try a current Chrome, Edge or Firefox with hardware acceleration enabled.');
    return;
  }
  try {
    const wasm = await import('../pkg/ssm.js');
    await wasm.default();
    // A model picked with the page's input is read here (asynchronously, as browsers read
    // files) and handed to the app, which loads it at its next frame.
    document.getElementById('gltf-file').addEventListener('change', async (e) => {
      const file = e.target.files && e.target.files[0];
      if (!file) return;
      const bytes = new Uint8Array(await file.arrayBuffer());
      wasm.load_model(file.name, bytes);
      e.target.value = '';
    });
    await wasm.start('ssm_canvas');
  } catch (e) {
    fail('The demo could not start: ' + (e && e.message ? e.message : String(e)));
  }
}

main();
