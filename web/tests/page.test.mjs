// The page in a real browser: bundled examples render via `#scene=` and by
// a dropped folder to the bytes of `prism render`, a bad scene shows the
// CLI's diagnostic on its line, Stop ends a long render, "Compare with my
// image" shows the numbers of `prism diff`, and no test sees a console
// error.
import { after, afterEach, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { canvasRgb, cli, cliErrors, cliRender, dist, newPage, openBrowser, waitForEnd } from './browser.mjs';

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
  await dropOn('body', files);
}

async function dropOn(selector, files) {
  const payload = Object.entries(files).map(([name, bytes]) => [name, [...bytes]]);
  const dataTransfer = await page.evaluateHandle((entries) => {
    const dt = new DataTransfer();
    for (const [name, bytes] of entries) dt.items.add(new File([new Uint8Array(bytes)], name));
    return dt;
  }, payload);
  await page.dispatchEvent(selector, 'drop', { dataTransfer });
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

// The compare section's outcome once it settles.
async function compared() {
  await page.waitForFunction(
    () => ['done', 'error'].includes(document.getElementById('compare').dataset.state),
    null,
    { timeout: 60_000 },
  );
  return page.evaluate(() => {
    const c = document.getElementById('compare');
    return { state: c.dataset.state, json: c.dataset.json, text: document.getElementById('compare-text').textContent };
  });
}

// An 8-bit binary PPM of RGB bytes.
function ppm(width, height, rgb) {
  return Buffer.concat([Buffer.from(`P6\n${width} ${height}\n255\n`), Buffer.from(rgb)]);
}

test('Compare with my image shows the numbers of prism diff', async () => {
  const [w, h] = [64, 48];
  const scene = example('examples/spd/balls.nff');
  const dir = mkdtempSync(join(tmpdir(), 'prism-web-compare-'));
  try {
    const reference = join(dir, 'reference.png');
    assert.equal(cli(['render', scene, '--width', `${w}`, '--height', `${h}`, '-q', '-o', reference]).status, 0);
    page = await newPage(browser);
    await page.goto(`${browser.server.url}#scene=examples/spd/balls.nff&width=${w}&height=${h}`);
    assert.equal(await waitForEnd(page), 'done');

    // The CLI's own render, dropped on the compare zone: identical.
    await dropOn('#compare-drop', { 'reference.png': readFileSync(reference) });
    let got = await compared();
    assert.equal(got.state, 'done', got.text);
    assert.match(got.text, /^the page's render vs reference\.png: 64×48, tolerance 2 levels\n/);
    assert.match(got.text, /\nagree: 0 of 3072 pixels differ by more than 2 /);
    assert.match(got.text, /\nFLIP {2}not computed in the browser \(use `prism diff`\)\n/);
    // The same render as the other files prism render writes: read alike.
    for (const ext of ['bmp', 'pfm', 'exr']) {
      const file = join(dir, `reference.${ext}`);
      assert.equal(cli(['render', scene, '--width', `${w}`, '--height', `${h}`, '-q', '-o', file]).status, 0);
      await page.evaluate(() => { document.getElementById('compare').dataset.state = ''; });
      await dropOn('#compare-drop', { [`reference.${ext}`]: readFileSync(file) });
      got = await compared();
      assert.equal(got.state, 'done', got.text);
      assert.match(got.text, /\nagree: 0 of 3072 pixels differ by more than 2 /, ext);
    }

    // Some pixels changed, one of them by one level: prism diff's numbers.
    const rgb = Buffer.from(cliRender(scene, ['--width', `${w}`, '--height', `${h}`]).image.rgb);
    const nudge = (i, d) => { rgb[i] = rgb[i] > 127 ? rgb[i] - d : rgb[i] + d; };
    nudge(0, 1);
    nudge(3 * 100 + 1, 1);
    nudge(3 * 500 + 2, 40);
    nudge(3 * 1000, 120);
    for (let i = 3 * 2000; i < 3 * 2040; i += 1) nudge(i, 3);
    const mine = join(dir, 'mine.ppm');
    writeFileSync(mine, ppm(w, h, rgb));
    await page.evaluate(() => { document.getElementById('compare').dataset.state = ''; });
    await page.setInputFiles('#compare-file', { name: 'mine.ppm', mimeType: 'image/x-portable-pixmap', buffer: readFileSync(mine) });
    got = await compared();
    assert.equal(got.state, 'done', got.text);
    const diff = cli(['diff', reference, mine, '--json']);
    assert.equal(diff.status, 3, diff.stderr); // 3: the images differ
    const want = JSON.parse(diff.stdout);
    const page_ = JSON.parse(got.json);
    for (const key of ['width', 'height', 'tolerance', 'differing_pixels', 'agree', 'min_within', 'attribution']) {
      assert.deepEqual(page_[key], want[key], key);
    }
    assert.ok(page_.differing_pixels > 0 && !page_.agree);
    assert.equal(page_.flip, null);
    for (const part of ['r', 'g', 'b', 'overall']) {
      const [p, c] = part === 'overall' ? [page_.overall, want.overall] : [page_.channels[part], want.channels[part]];
      for (const k of ['within', 'mean', 'max', 'psnr_db', 'ssim']) {
        const close = p[k] === c[k] || Math.abs(p[k] - c[k]) <= 1e-12 * Math.max(1, Math.abs(c[k]));
        assert.ok(close, `${part}.${k}: page ${p[k]}, prism diff ${c[k]}`);
      }
    }
    // The table as the CLI prints it, but for its first line and ꟻLIP's.
    const text = cli(['diff', reference, mine]).stdout.split('\n');
    const shown = got.text.split('\n');
    assert.equal(shown.length, text.length);
    for (let i = 1; i < text.length; i += 1) {
      if (!text[i].startsWith('FLIP')) assert.equal(shown[i], text[i]);
    }
    // The difference map: black where identical, coloured where not.
    const map = await page.evaluate(() => {
      const c = document.getElementById('compare-heatmap');
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      return { width: c.width, height: c.height, first: [...d.slice(0, 4)], changed: [...d.slice(4000, 4004)], same: [...d.slice(8, 12)] };
    });
    assert.deepEqual([map.width, map.height], [w, h]);
    assert.deepEqual(map.same, [0, 0, 0, 255]);
    assert.notDeepEqual(map.first, [0, 0, 0, 255]);
    assert.notDeepEqual(map.changed, [0, 0, 0, 255]);

    // A picture of another size, dropped anywhere on the page: a message.
    const small = ppm(32, 24, Buffer.alloc(32 * 24 * 3, 7));
    await page.evaluate(() => { document.getElementById('compare').dataset.state = ''; });
    await dropOn('body', { 'small.ppm': small });
    got = await compared();
    assert.equal(got.state, 'error');
    assert.equal(got.text, "prism: error: the images differ in size: the page's render is 64×48, small.ppm is 32×24; "
      + 'set Width and Height to 32 and 24 to render at your image\'s size\n');
    assert.equal(await page.evaluate(() => document.documentElement.dataset.state), 'done');
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
