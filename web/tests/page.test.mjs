// The page in a real browser: bundled examples render via `#scene=` and by
// a dropped folder to the bytes of `prism render`, a bad scene shows the
// CLI's diagnostic on its line, Stop ends a long render, and no test sees
// a console error.
import { after, afterEach, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { canvasRgb, cliErrors, cliRender, dist, newPage, openBrowser, waitForEnd } from './browser.mjs';

let browser;
let page;

before(async () => { browser = await openBrowser(); });
after(async () => { await browser?.close(); });
afterEach(async () => {
  const errors = page?.errors ?? [];
  await page?.close();
  page = null;
  assert.deepEqual(errors, [], 'console errors on the page');
});

async function renderHash(hash) {
  page = await newPage(browser);
  await page.goto(`${browser.server.url}#${hash}`);
  assert.equal(await waitForEnd(page), 'done', await page.textContent('#diagnostics'));
  return canvasRgb(page);
}

function assertSameImage(got, want) {
  assert.equal(got.width, want.width);
  assert.equal(got.height, want.height);
  const differing = got.rgb.reduce((n, b, i) => n + (b !== want.rgb[i] ? 1 : 0), 0);
  assert.equal(differing, 0, `${differing} of ${got.rgb.length} bytes differ from prism render`);
}

const example = (path) => join(dist, path);

describe('bundled examples via #scene= render the bytes of prism render', () => {
  test('the built-in scene', async () => {
    const got = await renderHash('width=160&height=120');
    assertSameImage(got, cliRender(null, ['--width', '160', '--height', '120']).image);
  });

  for (const [scene, size] of [['spd/balls.nff', 128], ['spd/gears.nff', 96], ['bunny/bun_zipper.ply', 96]]) {
    test(scene, async () => {
      const got = await renderHash(`scene=examples/${scene}&width=${size}&height=${size}&samples=2`);
      const want = cliRender(example(`examples/${scene}`), ['--width', `${size}`, '--height', `${size}`, '--samples', '2']);
      assertSameImage(got, want.image);
    });
  }

  test('a course scene with included files, depth 2, no shadows', async () => {
    const got = await renderHash('scene=examples/course/test.ray&width=120&height=90&depth=2&shadows=0');
    const want = cliRender(example('examples/course/test.ray'),
      ['--width', '120', '--height', '90', '--depth', '2', '--no-shadows']);
    assertSameImage(got, want.image);
  });

  test('the depth AOV view', async () => {
    const got = await renderHash('scene=examples/spd/balls.nff&width=100&height=80&aov=depth');
    const want = cliRender(example('examples/spd/balls.nff'), ['--width', '100', '--height', '80', '--aov', 'depth'], 'depth');
    assertSameImage(got, want.aov);
  });
});

// Drops `files` (name -> bytes) on the page as a drag and drop would.
async function drop(files) {
  const payload = Object.entries(files).map(([name, bytes]) => [name, [...bytes]]);
  const dataTransfer = await page.evaluateHandle((entries) => {
    const dt = new DataTransfer();
    for (const [name, bytes] of entries) dt.items.add(new File([new Uint8Array(bytes)], name));
    return dt;
  }, payload);
  await page.dispatchEvent('body', 'drop', { dataTransfer });
}

async function blankPage() {
  page = await newPage(browser);
  await page.goto(`${browser.server.url}#width=64&height=48`);
  assert.equal(await waitForEnd(page), 'done');
  // Set without events, so no render of the old scene can end after the
  // state is cleared.
  await page.evaluate(() => {
    document.getElementById('width').value = '120';
    document.getElementById('height').value = '90';
    document.documentElement.dataset.state = '';
  });
}

test('a dropped scene with its included files renders the bytes of prism render', async () => {
  await blankPage();
  const dir = example('examples/course');
  await drop(Object.fromEntries(['sphere.ray', 'test.ray', 'square.ray'].map((f) => [f, readFileSync(join(dir, f))])));
  assert.equal(await waitForEnd(page), 'done', await page.textContent('#diagnostics'));
  assert.equal(await page.textContent('#scene-name'), 'test.ray');
  assertSameImage(await canvasRgb(page), cliRender(join(dir, 'test.ray'), ['--width', '120', '--height', '90']).image);
});

test('a syntax error shows the CLI diagnostic, marked on its line in the editor', async () => {
  const scene = '#camera 0 0 5  0 0 -1  0 1 0  0.5\n#background 0 0 0\n'
    + '#shape_sphere 0 0 0 zero 1\n';
  const dir = mkdtempSync(join(tmpdir(), 'prism-web-bad-'));
  try {
    writeFileSync(join(dir, 'bad.ray'), scene);
    const cli = cliErrors(dir, 'bad.ray');
    assert.equal(cli.status, 2);
    assert.match(cli.stderr, /^bad\.ray:3:\d+: error: /);
    await blankPage();
    await drop({ 'bad.ray': Buffer.from(scene) });
    assert.equal(await waitForEnd(page), 'error');
    assert.equal(await page.textContent('#diagnostics'), cli.stderr);
    await page.waitForSelector('.cm-lintRange-error');
    const marked = await page.evaluate(() => {
      const mark = document.querySelector('.cm-lintRange-error');
      const lines = [...document.querySelectorAll('.cm-content .cm-line')];
      return { line: lines.indexOf(mark.closest('.cm-line')) + 1, text: mark.textContent };
    });
    assert.equal(marked.line, 3);
    const column = Number(/^bad\.ray:3:(\d+):/.exec(cli.stderr)[1]);
    assert.equal(marked.text, scene.split('\n')[2].slice(column - 1).split(' ')[0]);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('an edit in the editor re-renders the edited scene', async () => {
  page = await newPage(browser);
  await page.goto(`${browser.server.url}#scene=examples/spd/balls.nff&width=64&height=64`);
  assert.equal(await waitForEnd(page), 'done');
  await page.evaluate(() => { document.documentElement.dataset.state = ''; });
  await page.click('.cm-content');
  await page.keyboard.press('Control+a');
  await page.keyboard.type('s 0 0 0 zero\n');
  assert.equal(await waitForEnd(page), 'error');
  assert.match(await page.textContent('#diagnostics'), /^balls\.nff:1:9: error: .* found `zero`/);
});

test('Stop ends a long render before it finishes', async () => {
  page = await newPage(browser);
  await page.goto(`${browser.server.url}#scene=examples/bunny/bun_zipper.ply&width=2048&height=2048&samples=16`);
  await page.waitForFunction(() => document.getElementById('progress').value > 0, null, { timeout: 120_000 });
  await page.click('#stop');
  assert.equal(await waitForEnd(page, 10_000), 'stopped');
  assert.ok(await page.evaluate(() => document.getElementById('progress').value) < 1);
  // The workers are free again within a tile: a small render right after
  // finishes (had they gone on with the big frame it would wait minutes).
  await page.evaluate(() => {
    document.documentElement.dataset.state = '';
    window.location.hash = 'width=32&height=24&samples=1';
  });
  assert.equal(await waitForEnd(page, 30_000), 'done');
});

test('the module is fetched and compiled once for all the workers', async () => {
  page = await newPage(browser);
  const fetched = [];
  page.on('request', (r) => { if (r.url().endsWith('.wasm')) fetched.push(r.url()); });
  await page.goto(`${browser.server.url}#width=64&height=48`);
  assert.equal(await waitForEnd(page), 'done');
  assert.deepEqual(fetched.map((u) => u.split('/').pop()), ['prism_web_bg.wasm']);
});
