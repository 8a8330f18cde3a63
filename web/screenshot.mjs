// Screenshot of a replay at a given time and view, in headless Debian chromium (the docs' figure):
//   node web/screenshot.mjs REPLAY.html OUT.png [t_s] [view: 3d|xy|xz|yz] [WIDTHxHEIGHT]
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { pathToFileURL } from 'node:url';

const [file, out, t = '30', view = '3d', size = '1100x640'] = process.argv.slice(2);
if (!file || !out) {
  console.error('usage: node web/screenshot.mjs REPLAY.html OUT.png [t_s] [view] [WIDTHxHEIGHT]');
  process.exit(2);
}
const { chromium } = createRequire(import.meta.url)('playwright-core');
const [width, height] = size.split('x').map(Number);
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'uavp-shot-'));
const ctx = await chromium.launchPersistentContext(dir, {
  executablePath: process.env.UAVP_CHROMIUM || '/usr/bin/chromium', headless: true, offline: true, viewport: { width, height },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
});
const page = await ctx.newPage();
await page.goto(pathToFileURL(path.resolve(file)).href);
await page.waitForFunction(() => window.__replay && window.__replay.ready);
await page.evaluate(([t, v]) => { window.__replay.setView(v); window.__replay.setTime(t); }, [parseFloat(t), view]);
await page.waitForTimeout(300);
await page.screenshot({ path: out });
await ctx.close();
fs.rmSync(dir, { recursive: true, force: true });
console.log('wrote ' + out);
