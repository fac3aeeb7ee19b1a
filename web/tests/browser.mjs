// What the browser tests share: the page served from dist/ in headless
// Chromium (Debian's, driven by playwright-core), and `prism render` of
// the same scene for the expected bytes.
import { chromium } from 'playwright-core';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { serve } from './serve.mjs';

const here = dirname(fileURLToPath(import.meta.url));
export const dist = resolve(here, '../dist');
const root = resolve(here, '../..');
const prism = process.env.PRISM_BIN ?? join(process.env.CARGO_TARGET_DIR ?? join(root, 'target'), 'debug/prism');

export const CHROMIUM_ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];

export async function openBrowser() {
  const server = await serve(dist);
  const profile = mkdtempSync(join(tmpdir(), 'prism-web-profile-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: CHROMIUM_ARGS,
    headless: true,
  });
  return {
    server,
    context,
    async close() {
      await context.close();
      await server.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

// A page that records every console error and uncaught exception.
export async function newPage(browser) {
  const page = await browser.context.newPage();
  page.errors = [];
  page.on('console', (m) => { if (m.type() === 'error') page.errors.push(m.text()); });
  page.on('pageerror', (e) => page.errors.push(String(e)));
  return page;
}

export async function waitForEnd(page, timeout = 120_000) {
  await page.waitForFunction(
    () => ['done', 'error', 'stopped'].includes(document.documentElement.dataset.state),
    null,
    { timeout },
  );
  return page.evaluate(() => document.documentElement.dataset.state);
}

// The canvas as RGB8 bytes, row 0 at the top.
export async function canvasRgb(page) {
  const data = await page.evaluate(() => {
    const c = document.getElementById('image');
    const rgba = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    return { width: c.width, height: c.height, rgba: Array.from(rgba) };
  });
  const rgb = Buffer.alloc(data.width * data.height * 3);
  for (let i = 0, j = 0; i < data.rgba.length; i += 4, j += 3) {
    rgb[j] = data.rgba[i];
    rgb[j + 1] = data.rgba[i + 1];
    rgb[j + 2] = data.rgba[i + 2];
  }
  return { width: data.width, height: data.height, rgb };
}

function readPpm(path) {
  const bytes = readFileSync(path);
  const header = [];
  let i = 0;
  while (header.length < 4) {
    while (/\s/.test(String.fromCharCode(bytes[i]))) i += 1;
    let token = '';
    while (!/\s/.test(String.fromCharCode(bytes[i]))) token += String.fromCharCode(bytes[i++]);
    header.push(token);
  }
  if (header[0] !== 'P6' || header[3] !== '255') throw new Error(`${path}: not an 8-bit P6 file`);
  return { width: Number(header[1]), height: Number(header[2]), rgb: bytes.subarray(i + 1) };
}

// `prism render` of `scene` (a path, or null for the built-in scene) with
// `args`: the colour image and, with `--aov`, the AOV image, as RGB8.
export function cliRender(scene, args, aov) {
  const dir = mkdtempSync(join(tmpdir(), 'prism-web-cli-'));
  try {
    const out = join(dir, 'out.ppm');
    execFileSync(prism, ['render', ...(scene ? [scene] : []), ...args, '-q', '-o', out], { stdio: 'pipe' });
    return { image: readPpm(out), aov: aov ? readPpm(join(dir, `out.${aov}.ppm`)) : null };
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

// `prism ARGS...`: its exit status and output.
export function cli(args) {
  const r = spawnSync(prism, args, { encoding: 'utf8' });
  return { status: r.status, stdout: r.stdout, stderr: r.stderr };
}

// What `prism render FILE` prints on standard error, run in `cwd`.
export function cliErrors(cwd, file) {
  const r = spawnSync(prism, ['render', file, '-q', '-o', join(cwd, 'out.ppm')], { cwd, encoding: 'utf8' });
  return { status: r.status, stderr: r.stderr };
}
