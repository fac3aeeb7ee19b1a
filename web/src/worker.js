// One render worker: loads the scene the page sends into prism-web, then
// renders the tiles the page hands it, one message per tile, so the page
// can stop a render between tiles and share them among workers. It also
// compares a student's image with the page's render when asked
// (`{ type: 'compare' }`, answered by `{ type: 'compared' }`).
import init, { Files, Scene, aovPicture, comparePictures } from './pkg/prism_web.js';

// The instantiation: of the compiled module the page sends first, or, for
// a worker started without one (bench.mjs), of the module it fetches.
let ready = null;
let scene = null;
let generation = -1;

// A thrown value as something postMessage can carry: prism-web throws
// `{ text, diagnostics }`; anything else (a trap) becomes its text.
function failure(err) {
  if (err && typeof err === 'object' && typeof err.text === 'string') {
    return { text: err.text, diagnostics: err.diagnostics ?? [] };
  }
  return { text: `prism: internal error in the worker: ${err}\n`, diagnostics: [] };
}

function load(m) {
  scene?.free();
  scene = null;
  generation = m.gen;
  const started = performance.now();
  try {
    const files = new Files();
    for (const [name, bytes] of m.files) files.add(name, bytes);
    const o = m.options;
    scene = new Scene(m.name, m.text, files, o.width, o.height, o.samples, o.depth, o.shadows, o.aov);
    postMessage({
      type: 'loaded', gen: m.gen, width: scene.width, height: scene.height,
      warnings: scene.warnings(), ms: performance.now() - started,
    });
  } catch (err) {
    postMessage({ type: 'failed', gen: m.gen, error: failure(err) });
  }
}

function tile(m) {
  if (m.gen !== generation || scene === null) return;
  const started = performance.now();
  try {
    const t = scene.render(m.x0, m.y0, m.x1, m.y1);
    const rgba = t.rgba();
    const aov = t.aov();
    const rays = t.rays();
    t.free();
    postMessage({
      type: 'tile', gen: m.gen, x0: m.x0, y0: m.y0, x1: m.x1, y1: m.y1,
      rgba, aov, rays, ms: performance.now() - started,
    }, [rgba.buffer, aov.buffer]);
  } catch (err) {
    postMessage({ type: 'failed', gen: m.gen, error: failure(err) });
  }
}

function aov(m) {
  try {
    const rgba = aovPicture(m.kind, m.width, m.height, m.raw);
    postMessage({ type: 'aov', gen: m.gen, rgba }, [rgba.buffer]);
  } catch (err) {
    postMessage({ type: 'failed', gen: m.gen, error: failure(err) });
  }
}

function compare(m) {
  const started = performance.now();
  try {
    const r = comparePictures(m.reference, m.width, m.height, m.name, m.bytes);
    postMessage({
      type: 'compared', id: m.id, ok: true, text: r.text, json: r.json, width: r.width, height: r.height,
      heatmap: r.heatmap, mine: r.mine, ms: performance.now() - started,
    }, [r.heatmap.buffer, r.mine.buffer]);
  } catch (err) {
    postMessage({ type: 'compared', id: m.id, ok: false, error: failure(err) });
  }
}

self.onmessage = async (e) => {
  const m = e.data;
  if (m.type === 'module') {
    ready = init({ module_or_path: m.module });
    return;
  }
  ready ??= init();
  await ready;
  if (m.type === 'load') load(m);
  else if (m.type === 'tile') tile(m);
  else if (m.type === 'aov') aov(m);
  else if (m.type === 'compare') compare(m);
};
