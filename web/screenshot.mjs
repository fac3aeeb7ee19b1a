// Takes the README's screenshot of the page: node screenshot.mjs
// (dist/ built) writes ../docs/web-page.png.
import { resolve } from 'node:path';
import { newPage, openBrowser, waitForEnd } from './tests/browser.mjs';

const browser = await openBrowser();
try {
  const page = await newPage(browser);
  await page.setViewportSize({ width: 1280, height: 760 });
  await page.goto(`${browser.server.url}#scene=examples/course/test.ray&width=480&height=360&samples=4`);
  if (await waitForEnd(page) !== 'done') throw new Error(await page.textContent('#diagnostics'));
  await page.screenshot({ path: resolve(import.meta.dirname, '../docs/web-page.png') });
} finally {
  await browser.close();
}
