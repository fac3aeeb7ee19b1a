// The page: picks or receives a scene, shows it in the editor, renders it
// with the worker pool, and keeps the testing contract: `#scene=<URL>`
// renders that scene on open, `<html data-state>` becomes "done" or
// "error" when a render ends ("stopped" after Stop), the image is
// `<canvas id="image">`. "Compare with my image" (compare.js) compares a
// student's own render with the page's.
import { createCompare, isImage } from './compare.js';
import { createEditor } from './editor.js';
import { RenderPool, workerCount } from './render.js';
import { asText, chooseScene, droppedFiles, pickedFiles } from './files.js';

const $ = (id) => document.getElementById(id);
const canvas = $('image');
const context = canvas.getContext('2d');
const pool = new RenderPool(workerCount());
const compare = createCompare(pool, canvas);
const EDIT_DELAY_MS = 500;

// The scene on the page: its name (empty: the built-in scene), bytes, the
// files it may name, and whether the editor holds its text.
let scene = { name: '', bytes: new Uint8Array(), files: new Map(), text: true };
let editTimer = 0;

const editor = createEditor($('editor'), () => {
  clearTimeout(editTimer);
  editTimer = setTimeout(() => {
    // Text typed over the built-in scene is a scene of its own.
    if (!scene.name) scene.name = 'scene.ray';
    scene.bytes = new TextEncoder().encode(editor.text());
    render();
  }, EDIT_DELAY_MS);
});

function setState(state) {
  document.documentElement.dataset.state = state;
}

function options() {
  const n = (id) => Number($(id).value) || 0;
  return {
    width: n('width'), height: n('height'), samples: n('samples') || 1, depth: n('depth'),
    shadows: $('shadows').checked, aov: $('aov').value,
  };
}

function showDiagnostics(notes, text) {
  $('diagnostics').textContent = text;
  editor.mark(notes, scene.name);
}

function render() {
  clearTimeout(editTimer);
  setState('rendering');
  $('stop').disabled = false;
  $('download').disabled = true;
  $('progress').value = 0;
  $('stats').textContent = 'loading…';
  showDiagnostics([], '');
  const job = { name: scene.name, text: scene.bytes, files: scene.files, options: options() };
  pool.start(job, {
    loaded(width, height, warnings) {
      canvas.width = width;
      canvas.height = height;
      context.fillStyle = '#000';
      context.fillRect(0, 0, width, height);
      showDiagnostics(warnings, warnings.map((w) => w.text).join(''));
      $('stats').textContent = `rendering ${width}×${height}…`;
    },
    tile(x, y, w, h, rgba) {
      context.putImageData(new ImageData(new Uint8ClampedArray(rgba.buffer), w, h), x, y);
    },
    progress(done, total) {
      $('progress').value = done / total;
    },
    finished(r) {
      $('stop').disabled = true;
      if (r.ok) {
        if (r.aov) {
          context.putImageData(new ImageData(new Uint8ClampedArray(r.aov.buffer), canvas.width, canvas.height), 0, 0);
        }
        $('stats').textContent = statsLine(r.stats);
        $('download').disabled = false;
        setState('done');
        compare.renderEnded('done');
      } else if (r.stopped) {
        $('stats').textContent = 'stopped';
        setState('stopped');
        compare.renderEnded('stopped');
      } else {
        $('stats').textContent = 'the scene cannot be rendered';
        showDiagnostics(r.error.diagnostics, r.error.text);
        setState('error');
        compare.renderEnded('error');
      }
    },
  });
  // After the start: starting stops the previous render, which ends it.
  compare.renderStarted();
}

// The closing line of `prism render`, with the page's own clock (the
// WebAssembly build has none: load and build are timed together).
function statsLine(s) {
  const [camera, shadow, reflected, transmitted] = s.rays;
  const mrays = (camera + shadow + reflected + transmitted) / Math.max(s.render, 1e-9) / 1e6;
  return `${scene.name || '<built-in>'}: ${s.width}×${s.height} in ${s.total.toFixed(3)} s `
    + `(load and build ${s.load.toFixed(3)} s, render ${s.render.toFixed(3)} s); rays: ${camera} camera, `
    + `${shadow} shadow, ${reflected} reflected, ${transmitted} transmitted; ${mrays.toFixed(2)} Mrays/s `
    + `(${pool.workers.length} workers)`;
}

function open(name, bytes, files) {
  scene = { name, bytes, files, text: true };
  const text = name ? asText(bytes) : '';
  scene.text = text !== null;
  $('scene-name').textContent = name || 'built-in Cornell-style scene (no file: edit to write your own)';
  editor.setText(text ?? `(binary file, ${bytes.length} bytes: rendered as it is, not editable)`, scene.text);
  render();
}

async function fetchBytes(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: ${r.status} ${r.statusText}`);
  return new Uint8Array(await r.arrayBuffer());
}

let examples = [];

// A scene by URL; a bundled example also brings its companion files.
async function openUrl(url) {
  if (!url) {
    open('', new Uint8Array(), new Map());
    return;
  }
  const folder = url.includes('/') ? url.slice(0, url.lastIndexOf('/') + 1) : '';
  const example = examples.find((e) => e.scene === url);
  const files = new Map();
  await Promise.all((example?.files ?? []).map(async (f) => files.set(f, await fetchBytes(folder + f))));
  open(url.slice(folder.length), await fetchBytes(url), files);
}

function openFiles(files) {
  const name = chooseScene(files);
  if (!name) {
    // An image dropped on the page is one to compare with the render.
    const image = [...files.keys()].find(isImage);
    if (image && files.size === 1) {
      compare.use(image, files.get(image));
      return;
    }
    setState('error');
    $('diagnostics').textContent = 'prism: error: none of the files is a scene (.ray, .nff, .obj, .ply)\n';
    return;
  }
  const rest = new Map(files);
  rest.delete(name);
  open(name, files.get(name), rest);
}

// `#scene=URL&width=…&height=…&samples=…&depth=…&shadows=0&aov=…`.
function applyHash() {
  const p = new URLSearchParams(location.hash.slice(1));
  for (const id of ['width', 'height', 'samples', 'depth', 'aov']) if (p.has(id)) $(id).value = p.get(id);
  if (p.has('shadows')) $('shadows').checked = p.get('shadows') !== '0';
  return p.get('scene') ?? '';
}

function fail(err) {
  setState('error');
  $('diagnostics').textContent = `prism: error: ${err.message ?? err}\n`;
}

function wire() {
  $('example').onchange = () => openUrl($('example').value).catch(fail);
  $('pick-files').onchange = async (e) => openFiles(await pickedFiles(e.target.files));
  $('pick-folder').onchange = async (e) => openFiles(await pickedFiles(e.target.files));
  $('stop').onclick = () => pool.stop();
  $('options').onchange = () => render();
  $('options').onsubmit = (e) => { e.preventDefault(); render(); };
  $('download').onclick = () => canvas.toBlob((blob) => {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `${(scene.name || 'prism').split('/').pop().replace(/\.[^.]*$/, '')}.png`;
    a.click();
    URL.revokeObjectURL(a.href);
  }, 'image/png');
  const overlay = $('drop-overlay');
  document.addEventListener('dragover', (e) => { e.preventDefault(); overlay.hidden = false; });
  document.addEventListener('dragleave', (e) => { if (!e.relatedTarget) overlay.hidden = true; });
  document.addEventListener('drop', async (e) => {
    e.preventDefault();
    overlay.hidden = true;
    openFiles(await droppedFiles(e.dataTransfer));
  });
  window.addEventListener('hashchange', () => openUrl(applyHash()).catch(fail));
}

async function start() {
  wire();
  examples = await (await fetch('examples/index.json')).json();
  for (const e of examples) $('example').add(new Option(e.title, e.scene));
  const url = applyHash();
  $('example').value = examples.some((e) => e.scene === url) ? url : '';
  await openUrl(url);
}

start().catch(fail);
