// Headless Chromium driver for the browser test (tests/all/browser.rs runs it).
//
//   node web/test/browser.mjs --url http://127.0.0.1:PORT/ --out DIR --mode webgpu|webgl
//                             [--model FILE.glb --broken FILE]
//
// Opens the page, waits for the app to draw, walks through states by changing the URL
// fragment (the app follows it), takes a screenshot of each, and prints one JSON object:
// { mode, backend, adapter, first_frame_ms, states: [{ name, fragment, frames, ms, file }],
//   plan_bench: [{ case, held_us, fresh_us }], errors: [...] }. Exit code 0 unless the browser could not be driven at all.
//
// Each state waits until `#status` shows that the page applied the fragment it set
// (`data-hash`) and has drawn frames with it since (`data-hash-frame`), and, for the figures
// that arrive a few frames late, until they are there; never a fixed number of frames, which
// a slow frame outruns. A wait that runs out fails the driver with the status last seen.
//
// Times are reported, never bounded tightly: the only bound is liveness, LIVENESS_MS for the
// first frames and for each state's wait (a loaded 2-core machine with software WebGPU
// compiles the first pipelines slowly).
import { chromium } from 'playwright-core';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { tmpdir } from 'node:os';
import { mkdtempSync } from 'node:fs';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []),
);
const url = args.url;
const out = args.out;
const mode = args.mode || 'webgpu';
mkdirSync(out, { recursive: true });
const LIVENESS_MS = 60000;
// The bound for figures behind a compute pipeline's first use (the measured m, the live flips,
// the compared half): SwiftShader compiling it on a loaded 2-core machine took 71 s once
// (2026-12-18, the WebGPU 'measured' state), past the minute.
const LATE_MS = 3 * LIVENESS_MS;

const common = [
  '--headless=new', '--no-sandbox', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];
// The exact flags with which Debian's Chromium gives headless WebGPU on SwiftShader.
const webgpu = ['--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--use-angle=swiftshader'];
// The "browser without WebGPU" case: ANGLE's WebGL2 on SwiftShader only.
const webgl = ['--disable-features=WebGPU', '--use-angle=swiftshader'];

// A fresh profile every run.
const browser = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), 'ssm-chromium-')), {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  ignoreDefaultArgs: ['--headless'],
  args: [...common, ...(mode === 'webgpu' ? webgpu : webgl)],
  viewport: { width: 1100, height: 640 },
});
const errors = [];
const result = { mode, states: [], errors };
try {
  const page = browser.pages()[0] || (await browser.newPage());
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));

  const frames = () => page.evaluate(() => Number(document.getElementById('status').dataset.frames || 0));
  const dataset = () => page.evaluate(() => ({ ...document.getElementById('status').dataset }));
  // Waits until the status shows an error or meets `c`: `fragment` applied (`data-hash`) and
  // `n` frames drawn since (`data-hash-frame`); `frames` counted; each of `equal` as given,
  // none of `differ` as given, each of `above` a number above the one given. After
  // `timeout` ms (LIVENESS_MS unless given) it fails with `what` and the status last seen.
  const waitStatus = async (what, c, timeout = LIVENESS_MS) => {
    try {
      await page.waitForFunction(
        (c) => {
          const s = document.getElementById('status').dataset;
          const num = (k) => Number(s[k] || 0);
          if (s.state === 'error') return true;
          if (c.fragment !== undefined && (s.hash !== c.fragment || num('frames') < num('hashFrame') + c.n)) return false;
          if (c.frames !== undefined && num('frames') < c.frames) return false;
          return Object.entries(c.equal || {}).every(([k, v]) => s[k] === v)
            && Object.entries(c.differ || {}).every(([k, v]) => s[k] !== v)
            && Object.entries(c.above || {}).every(([k, v]) => num(k) > v);
        },
        c,
        { timeout },
      );
    } catch (e) {
      const last = await dataset().catch(() => ({}));
      throw new Error(`${what}: not shown within ${timeout} ms (${e.message.split('\n')[0]}); #status last seen: ${JSON.stringify(last)}`);
    }
  };
  // adaptive=0: exactly the subdivisions asked for (on this view the adaptive default leaves
  // out splits that do not pay); the state 'adaptive' checks that default.
  const base = 'scene=boxes&method=ssm&k=2&view=final&angle=30&azimuth=60&atlaswin=0&camera=orbit&adaptive=0';
  const t0 = Date.now();
  await page.goto(`${url}#${base}`);
  await waitStatus('the first frames', { fragment: base, n: 3 });
  result.first_frame_ms = Date.now() - t0;
  const st = await page.evaluate(() => ({ ...document.getElementById('status').dataset }));
  result.backend = st.backend;
  result.adapter = st.adapter;
  result.state = st.state;
  result.webgpu = st.webgpu;
  if (st.state === 'error') {
    result.error = st.error;
  } else {
    const states = [
      ['final', base],
      ['no_shadows', `${base}&shadows=0`],
      ['uniform', base.replace('method=ssm', 'method=uniform')],
      ['subdivisions', base.replace('view=final', 'view=subdivisions')],
      ['atlas', base.replace('view=final', 'view=atlas')],
      ['atlas_window', base.replace('atlaswin=0', 'atlaswin=1')],
      ['bad_url', `${base}&k=999&xi=NaN&scene=nope`],
      ['adaptive', base.replace('adaptive=0', 'adaptive=1')],
      ['measured', `${base}&measure=1&view=error`],
      ['teach_light', `${base}&teach=1&page=light`],
      ['teach_canonical', `${base}&teach=1&page=canonical`],
      ['teach_curves', `${base}&teach=1&teachpage=curves`],
      // Stable plans on the playing camera path, in the shimmer view (live flips, a few frames
      // late: it waits longer).
      ['stable_path', `${base}&stable=1&camera=path&play=1&view=shimmer`],
      // A million triangles (statue at detail 10): frames keep arriving; how long the first
      // took is in the artifacts.
      ['million', `${base.replace('scene=boxes', 'scene=statue')}&detail=10`],
      // Plans fitted to an earlier frame's pixels along a playing path (the default fit), and
      // to the visible depth range only.
      ['fit_path', `${base.replace('scene=boxes', 'scene=city')}&camera=path&play=1`],
      ['fit_visible', `${base}&fit=visible`],
      // The compare view: SSM (this base) beside TSM at its defaults and a 4K atlas, between
      // each drawn alone (its halves are checked against them; the states are adjacent so
      // that the two are drawn with the same settings but the compare split).
      ['compare_ssm_alone', base.replace('view=final', 'view=subdivisions')],
      ['compare', `${base.replace('view=final', 'view=subdivisions')}&compare=tsm&atlasb=4096`],
      ['compare_tsm_alone', 'scene=boxes&method=tsm&view=subdivisions&angle=30&azimuth=60&atlaswin=0&camera=orbit&atlas=4096'],
      // Pages inside SSM and virtual shadow maps: paged from the marks of an earlier frame
      // where the device has compute (WebGPU), else drawn without pages with one line saying
      // so (WebGL2).
      ['pages', `${base}&pages=1`],
      ['vsm', base.replace('method=ssm', 'method=vsm')],
    ];
    // What a state's status must show besides its fragment, where its figures arrive a few
    // frames late (asynchronous readbacks, behind the first use of their pipelines): the
    // measured m and the live flips (compute: WebGPU only), the compared half.
    const compute = mode === 'webgpu';
    // With compute the plans are fitted to an earlier frame's pixels by default, their
    // readback a few frames late: the states whose fit the test checks wait for it.
    const extra = {
      final: compute ? { equal: { fit: 'samples' } } : {},
      fit_path: compute ? { equal: { fit: 'samples' } } : {},
      measured: compute ? { differ: { measuredM: 'none' } } : {},
      stable_path: compute ? { differ: { flips: 'none' } } : {},
      compare: { equal: { compare: 'tsm' }, differ: { compareSubdivisions: '0' } },
      pages: compute ? { above: { pages: 0 }, equal: { pagesOff: '0' } } : { equal: { pagesOff: '1', pages: '0' } },
      vsm: compute ? { above: { pages: 0 }, equal: { pagesOff: '0' } } : { equal: { pagesOff: '1', pages: '0' } },
    };
    for (const [name, fragment] of states) {
      await page.evaluate((f) => { window.location.hash = f; }, fragment);
      const t = Date.now();
      // Late figures settle over a few more frames (a plan fitted to the pixels, the compare
      // half's own fit).
      const late = name.startsWith('stable') || name.startsWith('compare') || name === 'measured'
        || name === 'pages' || name === 'vsm';
      const n = late ? 12 : 4;
      await waitStatus(`state ${name} (#${fragment}, ${n} frames)`, { fragment, n, ...extra[name] }, late ? LATE_MS : LIVENESS_MS);
      const ms = Date.now() - t;
      const file = join(out, `${mode}_${name}.png`);
      await page.screenshot({ path: file, timeout: LIVENESS_MS });
      // The status recorded is of a frame that shows the state: a frame between the wait and
      // the screenshot may not (a plan fitted to the pixels falls back to the visible depth
      // for the frame its samples are not yet read; seen once on a loaded machine).
      await waitStatus(`state ${name} again`, { fragment, n, ...extra[name] }, late ? LATE_MS : LIVENESS_MS);
      result.states.push({
        name, fragment, frames: await frames(), ms, file,
        status: await page.evaluate(() => ({ ...document.getElementById('status').dataset })),
      });
    }
    // A glTF model picked with the page's file input (--model), then the same view without
    // shadows (a URL that names no scene keeps the model), then a broken file (--broken).
    if (args.model) {
      const noScene = base.replace('scene=boxes&', '');
      // Once the status meets `c` (the state shows), 4 more frames.
      const shot = async (name, fragment, c) => {
        const t = Date.now();
        await waitStatus(`state ${name}`, c);
        await waitStatus(`state ${name} (4 frames)`, { frames: (await frames()) + 4 });
        const file = join(out, `${mode}_${name}.png`);
        await page.screenshot({ path: file, timeout: LIVENESS_MS });
        result.states.push({
          name, fragment, frames: await frames(), ms: Date.now() - t, file,
          status: await page.evaluate(() => ({ ...document.getElementById('status').dataset })),
        });
      };
      await page.evaluate((f) => { window.location.hash = f; }, noScene);
      await waitStatus('before the model', { fragment: noScene, n: 2 });
      await page.setInputFiles('#gltf-file', args.model);
      await shot('gltf', noScene, { equal: { scene: 'gltf' } });
      const dark = `${noScene}&shadows=0`;
      await page.evaluate((f) => { window.location.hash = f; }, dark);
      await shot('gltf_no_shadows', dark, { fragment: dark, n: 1 });
      if (args.broken) {
        // The broken file's message: one more than the panel showed.
        const before = Number((await dataset()).messages || 0);
        await page.setInputFiles('#gltf-file', args.broken);
        await shot('gltf_broken', dark, { above: { messages: before } });
      }
    }
    // The plan benchmark in wasm (?planbench=N: the criterion benchmark's cases, N plans of
    // each; a new page load): its rows, for the artifacts.
    await page.goto(`${url}?planbench=100#${base}`);
    await page.waitForFunction(
      () => {
        const s = document.getElementById('status').dataset;
        return s.state === 'error' || s.planBench !== undefined;
      },
      null,
      { timeout: 3 * LIVENESS_MS },
    );
    const bench = await page.evaluate(() => document.getElementById('status').dataset.planBench);
    result.plan_bench = bench === undefined ? null : JSON.parse(bench);
  }
} catch (e) {
  errors.push(`driver: ${e.message}`);
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
