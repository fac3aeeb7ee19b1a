// Benchmarks of the page (BENCHMARKS.md, "prism in the browser"):
//   node bench.mjs [--rounds N]
// 1. one worker against native single-thread `prism render --threads 1`,
//    interleaved per round, on SPD scenes and the 100k-triangle dragon:
//    the worker's time of the render call alone against the render time of
//    the CLI's closing line (loading and building excluded on both sides);
// 2. the time from navigation to the default scene's finished render;
// 3. dist/'s size, gzip -9 per file.
// Needs dist/ built and a release `prism` (PRISM_BIN, default
// ../target/release/prism).
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, readdirSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { gzipSync } from 'node:zlib';
import { dist, newPage, openBrowser, waitForEnd } from './tests/browser.mjs';

const root = resolve(import.meta.dirname, '..');
const shared = process.env.PRISM_SHARED ?? resolve(root, '../shared');
const prism = process.env.PRISM_BIN ?? join(process.env.CARGO_TARGET_DIR ?? join(root, 'target'), 'release/prism');
const rounds = Number(process.argv[process.argv.indexOf('--rounds') + 1]) || 3;
const SIZE = 256;
const scenes = [
  ...['balls', 'rings', 'teapot', 'gears', 'mount', 'lattice'].map((s) => `scenes/spd/nff/${s}.nff`),
  'models/dragon/dragon_100k.obj',
];

const scratch = mkdtempSync(join(tmpdir(), 'prism-bench-'));

function native(path) {
  const r = spawnSync(prism, ['render', path, '--threads', '1', '--width', `${SIZE}`, '--height', `${SIZE}`,
    '-o', join(scratch, 'out.ppm')], { encoding: 'utf8' });
  return Number(/render ([0-9.]+) s\)/.exec(r.stderr)[1]);
}

// One worker of the page renders the whole frame in one call.
async function inWorker(page, name, bytes) {
  return page.evaluate(async ({ name, bytes, size }) => {
    const w = new Worker('worker.js', { type: 'module' });
    const reply = () => new Promise((ok) => { w.onmessage = (e) => ok(e.data); });
    const options = { width: size, height: size, samples: 1, depth: 5, shadows: true, aov: '' };
    w.postMessage({ type: 'load', gen: 1, name, text: new Uint8Array(bytes), files: [], options });
    const loaded = await reply();
    if (loaded.type !== 'loaded') throw new Error(loaded.error.text);
    w.postMessage({ type: 'tile', gen: 1, x0: 0, y0: 0, x1: size, y1: size });
    const tile = await reply();
    w.terminate();
    return tile.ms / 1000;
  }, { name, bytes: [...bytes], size: SIZE });
}

const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

const browser = await openBrowser();
try {
  const page = await newPage(browser);
  await page.goto(`${browser.server.url}#width=16&height=16`);
  await waitForEnd(page);
  console.log(`| scene (${SIZE}², 1 sample, depth 5) | native 1 thread, s | one worker, s | worker speed / native |`);
  console.log('|---|---|---|---|');
  for (const scene of scenes) {
    const path = join(shared, scene);
    const bytes = readFileSync(path);
    const name = scene.split('/').pop();
    const n = [];
    const w = [];
    for (let r = 0; r < rounds; r += 1) {
      n.push(native(path));
      w.push(await inWorker(page, name, bytes));
    }
    const ratio = median(n.map((x, i) => x / w[i]));
    console.log(`| ${name} | ${median(n).toFixed(3)} | ${median(w).toFixed(3)} | ${ratio.toFixed(2)} |`);
  }
  await page.close();

  const first = [];
  for (let r = 0; r < rounds; r += 1) {
    const p = await newPage(browser);
    await p.goto(browser.server.url);
    await p.waitForFunction(() => document.documentElement.dataset.state === 'done', null, { polling: 'raf', timeout: 60_000 });
    first.push(await p.evaluate(() => performance.now() / 1000));
    await p.close();
  }
  console.log(`\nfirst render of the default scene (640×480), navigation to done: median ${median(first).toFixed(3)} s of ${first.map((s) => s.toFixed(3)).join(', ')}`);
} finally {
  await browser.close();
}

function files(dir) {
  return readdirSync(dir).flatMap((f) => {
    const p = join(dir, f);
    return statSync(p).isDirectory() ? files(p) : [p];
  });
}
const all = files(dist);
const raw = all.reduce((n, f) => n + statSync(f).size, 0);
const gz = all.reduce((n, f) => n + gzipSync(readFileSync(f), { level: 9 }).length, 0);
const wasm = all.filter((f) => f.endsWith('.wasm'));
const wasmGz = wasm.reduce((n, f) => n + gzipSync(readFileSync(f), { level: 9 }).length, 0);
const mb = (b) => (b / 1e6).toFixed(2);
console.log(`dist/: ${all.length} files, ${mb(raw)} MB, ${mb(gz)} MB gzip -9 (the module ${mb(wasmGz)} MB of it)`);
