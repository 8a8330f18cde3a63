// Drives replay HTML files in headless Debian chromium (playwright-core, never a downloaded browser) from
// file:// with the network off, and checks what a user would see: no console errors, a canvas that is not
// blank, the capture marker once scrubbed to the end (and not before), the follow camera, the XY/XZ/YZ
// projections, keyboard shortcuts, links, the first-frame time and the frame rate at 1x. Screenshots go to --out.
// Usage: node replay_browser_test.mjs --web WEB_DIR --chromium PATH --out DIR REPLAY_3V1.html [REPLAY_5V2.html]
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const opt = { web: null, chromium: '/usr/bin/chromium', out: '.', files: [] };
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--web') opt.web = args[++i];
  else if (args[i] === '--chromium') opt.chromium = args[++i];
  else if (args[i] === '--out') opt.out = args[++i];
  else opt.files.push(args[i]);
}
if (!opt.web || opt.files.length === 0) {
  console.error('usage: replay_browser_test.mjs --web WEB_DIR --chromium PATH --out DIR REPLAY.html...');
  process.exit(2);
}
const { chromium } = createRequire(path.join(path.resolve(opt.web), 'package.json'))('playwright-core');

let passed = 0, failed = 0;
async function check(name, fn) {
  try {
    await fn();
    ++passed;
    console.log(`ok   ${name}`);
  } catch (e) {
    ++failed;
    console.log(`FAIL ${name}: ${e.message.split('\n').slice(0, 6).join(' | ')}`);
  }
}

// Pixel statistics of the WebGL canvas (read back in the page: preserveDrawingBuffer is on): the standard
// deviation of the luminance, the share of pixels that differ from the background, and how many pixels have
// the capture marker's colour (#f2b705, unlit) inside an optional window [x0, y0, x1, y1] of CSS pixels.
async function canvasStats(page, win = null) {
  return page.evaluate((win) => {
    const src = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = src.width; c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const k = src.width / src.clientWidth;
    const [x0, y0, x1, y1] = win ? win.map((v) => Math.round(v * k)) : [0, 0, c.width, c.height];
    let n = 0, s = 0, s2 = 0, nonbg = 0, gold = 0;
    for (let y = Math.max(0, y0); y < Math.min(c.height, y1); ++y) {
      for (let x = Math.max(0, x0); x < Math.min(c.width, x1); ++x) {
        const i = 4 * (y * c.width + x);
        const r = d[i], gg = d[i + 1], b = d[i + 2];
        const l = 0.299 * r + 0.587 * gg + 0.114 * b;
        ++n; s += l; s2 += l * l;
        if (Math.abs(r - 0xf3) + Math.abs(gg - 0xf5) + Math.abs(b - 0xf8) > 24) ++nonbg;
        if (Math.abs(r - 0xf2) < 14 && Math.abs(gg - 0xb7) < 14 && b < 40) ++gold;
      }
    }
    const mean = s / n;
    return { std: Math.sqrt(Math.max(0, s2 / n - mean * mean)), nonbg: nonbg / n, gold, n };
  }, win);
}

const userData = fs.mkdtempSync(path.join(os.tmpdir(), 'uavp-chromium-'));
const context = await chromium.launchPersistentContext(userData, {
  executablePath: opt.chromium,
  headless: true,
  offline: true,
  viewport: { width: 1280, height: 800 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
});
// The network is off twice over: the context is offline, and every request that is not the file itself or a
// blob:/data: URL the page made is aborted and counted (a replay must not need any).
const external = [];
await context.route('**/*', (route) => {
  const u = route.request().url();
  if (u.startsWith('file:') || u.startsWith('blob:') || u.startsWith('data:')) return route.continue();
  external.push(u);
  return route.abort();
});

try {
  for (const file of opt.files) {
    const base = path.basename(file, '.html');
    const page = await context.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    const shot = (name) => page.screenshot({ path: path.join(opt.out, `${base}_${name}.png`) });
    const bytes = fs.statSync(file).size;
    await page.goto(pathToFileURL(path.resolve(file)).href);
    await check(`${base}: loads from file:// (${(bytes / 1e6).toFixed(2)} MB)`, async () => {
      await page.waitForFunction(() => window.__replay && (window.__replay.ready || window.__replay.errors.length), null, { timeout: 15000 });
      assert.deepEqual(await page.evaluate(() => window.__replay.errors), []);
      assert.ok(bytes <= 2e6, `file is ${bytes} bytes, the target is <= 2 MB`);
    });
    // performance.now() counts from the start of the navigation.
    const firstMs = await page.evaluate(async () => {
      while (window.__replay.firstFrameMs === undefined) await new Promise((r) => setTimeout(r, 10));
      return window.__replay.firstFrameMs;
    });
    console.log(`     ${base}: first frame rendered ${firstMs.toFixed(0)} ms after navigation start` +
      ((await page.evaluate(() => window.__replay.softwareGl)) ? ' (software WebGL: no antialiasing)' : ''));
    await check(`${base}: first frame within 5 s (target 1 s; measured ${firstMs.toFixed(0)} ms)`, async () => {
      assert.ok(firstMs < 5000);
    });

    const st0 = await page.evaluate(() => { window.__replay.setTime(0); return window.__replay.state(); });
    await check(`${base}: canvas is not blank`, async () => {
      const s = await canvasStats(page);
      await shot('start');
      assert.ok(s.std > 4 && s.nonbg > 0.01, `luminance std ${s.std.toFixed(2)}, non-background ${(100 * s.nonbg).toFixed(2)} %`);
    });
    await check(`${base}: no event marker at t = 0`, async () => {
      assert.equal(st0.visibleEvents.length, 0);
      assert.equal((await canvasStats(page)).gold, 0);
    });

    await check(`${base}: scrubbing to the end shows the capture marker`, async () => {
      const dur = await page.evaluate(() => window.__replay.duration);
      // Through the slider, as a user would: its value is the clock.
      await page.locator('#scrub').fill(String(dur));
      const st = await page.evaluate(() => window.__replay.state());
      assert.ok(Math.abs(st.t - dur) < 1e-6, `t = ${st.t}, duration ${dur}`);
      const caps = st.visibleEvents.filter((e) => e.type === 'capture');
      assert.ok(caps.length >= 1, 'no capture event visible: ' + JSON.stringify(st.events));
      await shot('end');
      // The first capture is drawn: only its run shown (the run checkboxes), seen from above and centred (XY
      // view following the captured evader), the screen window around it has the marker's colour.
      const boxes = page.locator('#runs input');
      for (let i = 0; i < (await boxes.count()); ++i) await boxes.nth(i).setChecked(i === caps[0].run);
      await page.evaluate((id) => { window.__replay.follow(id); window.__replay.setView('xy'); }, `${caps[0].run}:${caps[0].uav}`);
      const [cx, cy] = await page.evaluate((p) => window.__replay.project(p), caps[0].p);
      const win = [cx - 50, cy - 50, cx + 50, cy + 50];
      const s = await canvasStats(page, win);
      await shot('end_capture');
      assert.ok(s.gold >= 20, `only ${s.gold} pixels of the capture marker's colour around the capture point`);
      const before = await page.evaluate((t) => { window.__replay.setTime(t - 0.3); return window.__replay.state(); }, caps[0].t);
      assert.ok(!before.visibleEvents.some((e) => e.type === 'capture' && e.uav === caps[0].uav && e.run === caps[0].run));
      assert.equal((await canvasStats(page, win)).gold, 0, 'capture marker drawn before the capture');
      for (let i = 0; i < (await boxes.count()); ++i) await boxes.nth(i).setChecked(true);
      await page.evaluate(() => { window.__replay.follow(''); window.__replay.setView('3d'); });
    });

    await check(`${base}: follow camera tracks the chosen UAV`, async () => {
      const ids = await page.evaluate(() => window.__replay.uavIds());
      const id = ids[ids.length - 1];
      await page.selectOption('#follow', id);
      const a = await page.evaluate(() => { window.__replay.setTime(2); return window.__replay.state(); });
      const b = await page.evaluate(() => { window.__replay.setTime(8); return window.__replay.state(); });
      assert.equal(a.follow, id);
      const moved = Math.hypot(...b.target.map((v, i) => v - a.target[i]));
      const camMoved = b.cameraPosition.map((v, i) => v - a.cameraPosition[i]);
      const tgtMoved = b.target.map((v, i) => v - a.target[i]);
      assert.ok(moved > 100, `target moved ${moved} m in 6 s`);  // >= 40 m/s
      for (let i = 0; i < 3; ++i) assert.ok(Math.abs(camMoved[i] - tgtMoved[i]) < 1e-3, 'the camera keeps its offset to the UAV');
      await shot('follow');
      await page.keyboard.press('Escape');
      assert.equal((await page.evaluate(() => window.__replay.state())).follow, '');
    });

    await check(`${base}: XY/XZ/YZ projections switch (keys 2-4, buttons)`, async () => {
      const expect = { xy: [[0, 0, 1], [0, 1, 0]], xz: [[0, -1, 0], [0, 0, 1]], yz: [[1, 0, 0], [0, 0, 1]] };
      const keys = { xy: '2', xz: '3', yz: '4' };
      for (const v of Object.keys(expect)) {
        await page.keyboard.press(keys[v]);
        const st = await page.evaluate(() => { window.__replay.setTime(window.__replay.duration / 2); return window.__replay.state(); });
        assert.equal(st.view, v);
        assert.equal(st.camera, 'orthographic');
        const d = st.cameraPosition.map((x, i) => x - st.target[i]);
        const n = Math.hypot(...d);
        for (let i = 0; i < 3; ++i) {
          assert.ok(Math.abs(d[i] / n - expect[v][0][i]) < 1e-6, `${v}: looks from ${d.map((x) => (x / n).toFixed(3))}`);
          assert.equal(st.cameraUp[i], expect[v][1][i]);
        }
        const s = await canvasStats(page);
        assert.ok(s.std > 4, `${v} view blank (std ${s.std.toFixed(2)})`);
        await shot(v);
      }
      await page.click('#views button[data-view="3d"]');
      const st = await page.evaluate(() => window.__replay.state());
      assert.equal(st.view, '3d');
      assert.equal(st.camera, 'perspective');
    });

    await check(`${base}: play, speed and step keys`, async () => {
      await page.evaluate(() => window.__replay.setTime(0));
      await page.keyboard.press('ArrowRight');
      let st = await page.evaluate(() => window.__replay.state());
      const dt = await page.evaluate(() => window.__replay.decisionInterval);
      assert.ok(Math.abs(st.t - dt) < 1e-9, `one decision: t = ${st.t}`);
      await page.keyboard.press('Shift+ArrowRight');
      st = await page.evaluate(() => window.__replay.state());
      assert.ok(Math.abs(st.t - 11 * dt) < 1e-9, `eleven decisions: t = ${st.t}`);
      await page.keyboard.press('+');
      await page.keyboard.press('+');
      await page.keyboard.press('Space');
      await page.waitForTimeout(500);
      st = await page.evaluate(() => window.__replay.state());
      assert.equal(st.speed, 4);
      assert.ok(st.playing && st.t > 11 * dt + 0.8, `playing at 4x: t = ${st.t} after 0.5 s`);
      await page.keyboard.press('Space');
      assert.equal((await page.evaluate(() => window.__replay.state())).playing, false);
    });

    await check(`${base}: links follow the channel`, async () => {
      const perfect = await page.evaluate(() => window.__replay.perfectChannel);
      const checked = await page.isChecked('#show-links');
      assert.equal(checked, !perfect, 'links start hidden only under the perfect channel');
      if (!checked) await page.keyboard.press('l');
      const counts = await page.evaluate(() => {
        const r = window.__replay, out = [];
        for (let t = 0; t < Math.min(r.duration, 20); t += 4 * r.decisionInterval) { r.setTime(t); out.push(r.state().linksDrawn); }
        return out;
      });
      const max = Math.max(...counts), min = Math.min(...counts);
      assert.ok(max > 0, 'no link drawn');
      if (!perfect) assert.ok(min < max, `a lossy channel should drop links: ${counts.slice(0, 20)}`);
      console.log(`     ${base}: links drawn per decision over the first 20 s: min ${min}, max ${max}`);
    });

    // Frame rate at 1x (the last file: the 5v2 target): the page's own requestAnimationFrame intervals over 2 s.
    if (file === opt.files[opt.files.length - 1]) {
      const fr = await page.evaluate(async () => {
        const r = window.__replay;
        r.setTime(0); r.setSpeed(1); r.play();
        await new Promise((res) => setTimeout(res, 2000));
        r.pause();
        const iv = r.frameIntervals(400).slice(5);
        const sorted = [...iv].sort((a, b) => a - b);
        const mean = iv.reduce((a, b) => a + b, 0) / iv.length;
        return { frames: iv.length, mean, median: sorted[sorted.length >> 1], p95: sorted[Math.floor(0.95 * (sorted.length - 1))] };
      });
      console.log(`     ${base}: 1x playback: ${fr.frames} frames, mean interval ${fr.mean.toFixed(1)} ms (${(1000 / fr.mean).toFixed(1)} fps), ` +
        `median ${fr.median.toFixed(1)} ms, p95 ${fr.p95.toFixed(1)} ms`);
      await check(`${base}: plays at >= 8 fps at 1x (target 60; measured ${(1000 / fr.mean).toFixed(1)})`, async () => {
        assert.ok(1000 / fr.mean >= 8);
      });
    }

    await check(`${base}: no console errors, no network request`, async () => {
      assert.deepEqual(errors, []);
      assert.deepEqual(external, []);
    });
    await page.close();
  }
} finally {
  await context.close();
  fs.rmSync(userData, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
