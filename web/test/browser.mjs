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
// Times are reported, never bounded tightly: the only bound is liveness, LIVENESS_MS for the
// first frames and for each state's frames (a loaded 2-core machine with software WebGPU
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
  const waitFrames = async (n, timeout) => {
    await page.waitForFunction(
      (n) => {
        const s = document.getElementById('status').dataset;
        return s.state === 'error' || Number(s.frames || 0) >= n;
      },
      n,
      { timeout },
    );
  };

  // adaptive=0: exactly the subdivisions asked for (on this view the adaptive default keeps the
  // uniform map, which predicts less); the state 'adaptive' checks that default.
  const base = 'scene=boxes&method=ssm&k=2&view=final&angle=30&azimuth=60&atlaswin=0&camera=orbit&adaptive=0';
  const t0 = Date.now();
  await page.goto(`${url}#${base}`);
  await waitFrames(3, LIVENESS_MS);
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
    ];
    for (const [name, fragment] of states) {
      await page.evaluate((f) => { window.location.hash = f; }, fragment);
      const start = await frames();
      const t = Date.now();
      // The measured figures and the live flips arrive a few frames late (asynchronous
      // readbacks, behind the first use of their pipelines): those states wait longer.
      const late = name.startsWith('stable') || name.startsWith('compare') || name === 'measured';
      await waitFrames(start + (late ? 12 : 4), LIVENESS_MS);
      // With compute (WebGPU) the plans are fitted to an earlier frame's pixels by default, and
      // their readback arrives some frames late (on SwiftShader under load more than the four
      // frames waited: the fresh-clone runs of 2026-12-18 read 'visible' at 'final'): the
      // states whose fit the test checks wait for it, within the liveness bound only.
      if (mode === 'webgpu' && (name === 'final' || name === 'fit_path')) {
        await page.waitForFunction(
          () => document.getElementById('status').dataset.fit === 'samples', null, { timeout: LIVENESS_MS },
        );
      }
      const ms = Date.now() - t;
      const file = join(out, `${mode}_${name}.png`);
      await page.screenshot({ path: file });
      result.states.push({
        name, fragment, frames: await frames(), ms, file,
        status: await page.evaluate(() => ({ ...document.getElementById('status').dataset })),
      });
    }
    // A glTF model picked with the page's file input (--model), then the same view without
    // shadows (a URL that names no scene keeps the model), then a broken file (--broken).
    if (args.model) {
      const noScene = base.replace('scene=boxes&', '');
      const shot = async (name, fragment) => {
        const start = await frames();
        const t = Date.now();
        await waitFrames(start + 4, LIVENESS_MS);
        const file = join(out, `${mode}_${name}.png`);
        await page.screenshot({ path: file });
        result.states.push({
          name, fragment, frames: await frames(), ms: Date.now() - t, file,
          status: await page.evaluate(() => ({ ...document.getElementById('status').dataset })),
        });
      };
      await page.evaluate((f) => { window.location.hash = f; }, noScene);
      await waitFrames((await frames()) + 2, LIVENESS_MS);
      await page.setInputFiles('#gltf-file', args.model);
      await page.waitForFunction(
        () => document.getElementById('status').dataset.scene === 'gltf', null, { timeout: LIVENESS_MS },
      );
      await shot('gltf', noScene);
      const dark = `${noScene}&shadows=0`;
      await page.evaluate((f) => { window.location.hash = f; }, dark);
      await shot('gltf_no_shadows', dark);
      if (args.broken) {
        await page.setInputFiles('#gltf-file', args.broken);
        await shot('gltf_broken', dark);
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
