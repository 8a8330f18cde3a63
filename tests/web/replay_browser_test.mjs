// Drives replay HTML files in headless Debian chromium (playwright-core, never a downloaded browser) from
// file:// with the network off, and checks what a user would see: no console errors, a canvas that is not
// blank, the capture marker once scrubbed to the end (and not before), the follow camera, the XY/XZ/YZ
// projections, the side-by-side layout (one viewport per run: not blank, the capture marker in each, linked and
// free cameras, the address's ?layout=), keyboard shortcuts, the links drawn against the recording's link masks
// (--csv), the first-frame time over several openings and the frame rate at 1x. Screenshots go to --out.
// Usage: node replay_browser_test.mjs --web WEB_DIR --chromium PATH --out DIR [--reps N]
//            [--csv REPLAY.html=RUN1.csv,RUN2.csv ...] REPLAY_3V1.html [REPLAY_5V2.html]
//        --timing-only: only the start-up times and the 1x frame rate, no checks (also for files of an older viewer,
//        to compare two builds in one browser under the same load).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const opt = { web: null, chromium: '/usr/bin/chromium', out: '.', files: [], csv: {}, reps: 3 };
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--web') opt.web = args[++i];
  else if (args[i] === '--reps') opt.reps = parseInt(args[++i], 10);
  else if (args[i] === '--timing-only') opt.timingOnly = true;
  else if (args[i] === '--csv') { const [h, list] = args[++i].split('='); opt.csv[path.basename(h)] = list.split(','); }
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

// Pixel statistics of the WebGL canvas, read back in the task that draws it (the page keeps no drawing buffer
// after compositing: preserveDrawingBuffer costs frame rate in software WebGL): the standard
// deviation of the luminance, the share of pixels that differ from the background, and how many pixels have
// the capture marker's colour (#f2b705, unlit) inside an optional window [x0, y0, x1, y1] of CSS pixels.
async function canvasStats(page, win = null) {
  return page.evaluate((win) => {
    window.__replay.redraw();
    const src = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = src.width; c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const k = src.width / src.clientWidth;
    const [x0, y0, x1, y1] = win ? win.map((v) => Math.round(v * k)) : [0, 0, c.width, c.height];
    let n = 0, s = 0, s2 = 0, nonbg = 0, gold = 0, link = 0;
    for (let y = Math.max(0, y0); y < Math.min(c.height, y1); ++y) {
      for (let x = Math.max(0, x0); x < Math.min(c.width, x1); ++x) {
        const i = 4 * (y * c.width + x);
        const r = d[i], gg = d[i + 1], b = d[i + 2];
        const l = 0.299 * r + 0.587 * gg + 0.114 * b;
        ++n; s += l; s2 += l * l;
        if (Math.abs(r - 0xf3) + Math.abs(gg - 0xf5) + Math.abs(b - 0xf8) > 24) ++nonbg;
        if (Math.abs(r - 0xf2) < 14 && Math.abs(gg - 0xb7) < 14 && b < 40) ++gold;
        if (Math.abs(r - 73) < 24 && Math.abs(gg - 186) < 24 && Math.abs(b - 209) < 24) ++link;  // #00a0c0 at 0.7 on the background
      }
    }
    const mean = s / n;
    return { std: Math.sqrt(Math.max(0, s2 / n - mean * mean)), nonbg: nonbg / n, gold, link, n };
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
// When the page's rendering updates end (the frame committed to the compositor): a message posted from each
// animation frame is handled after that frame's style, layout, paint and commit. Timed from the navigation.
await context.addInitScript(() => {
  window.__committed = [];
  const ch = new MessageChannel();
  ch.port1.onmessage = () => window.__committed.push(performance.now());
  const tick = () => { ch.port2.postMessage(0); if (window.__committed.length < 400) requestAnimationFrame(tick); };
  requestAnimationFrame(tick);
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

// The links a recording says got through at decision time t: pursuers a < b (in the file's order) both in the
// game (an 'active' row at t that is not their last), drawn when bit b of a's mask or bit a of b's is set.
function expectedLinks(csvFile) {
  const lines = fs.readFileSync(csvFile, 'utf8').trim().split('\n');
  const head = lines[0].split(','), col = (k) => head.indexOf(k);
  const rows = lines.slice(1).map((l) => l.split(',')).filter((c) => c[col('episode')] === lines[1].split(',')[col('episode')]);
  const pursuers = [...new Set(rows.filter((c) => c[col('role')] === 'pursuer').map((c) => c[col('uav')]))];
  const lastT = {};
  for (const c of rows) lastT[c[col('uav')]] = +c[col('t_s')];
  return (t) => {
    const at = {};
    for (const c of rows) {
      if (Math.abs(+c[col('t_s')] - t) > 1e-6 || c[col('role')] !== 'pursuer') continue;
      if (c[col('status')] !== 'active' || +c[col('t_s')] >= lastT[c[col('uav')]]) continue;
      at[pursuers.indexOf(c[col('uav')])] = +c[col('links')];
    }
    const out = [];
    for (let a = 0; a < pursuers.length; ++a) {
      for (let b = a + 1; b < pursuers.length; ++b) {
        if (at[a] === undefined || at[b] === undefined) continue;
        if (((at[a] >> b) & 1) || ((at[b] >> a) & 1)) out.push(pursuers[a] + '-' + pursuers[b]);
      }
    }
    return out;
  };
}

const median = (v) => { const s = [...v].sort((a, b) => a - b); return s[(s.length - 1) >> 1]; };
const stats = (iv) => {
  const s = [...iv].sort((a, b) => a - b), mean = iv.reduce((a, b) => a + b, 0) / iv.length;
  return { n: iv.length, mean, median: s[(s.length - 1) >> 1], p95: s[Math.floor(0.95 * (s.length - 1))] };
};
const firstFrames = {};

try {
  // Start-up time, the browser's own clock (performance.now() from the navigation start): each file opened
  // --reps times in a fresh page, the files alternating; the very first opening also starts the browser's
  // GPU process and shader caches (reported as "cold"). Marks: when the viewer's module started (the HTML
  // read and parsed), the WebGL context made, three.js imported, the scene built, the first frame drawn
  // (firstFrame: its draw calls returned) and committed to the compositor (the end of the rendering update
  // after it: what the screen shows next).
  for (let rep = 0; rep < opt.reps; ++rep) {
    for (const file of rep % 2 ? [...opt.files].reverse() : opt.files) {
      const page = await context.newPage();
      await page.goto(pathToFileURL(path.resolve(file)).href);
      const m = await page.evaluate(async () => {
        const r = () => window.__replay, first = () => r() && r().firstFrameMs;
        const shown = () => window.__committed.find((x) => x > first());
        while (!r() || ((first() === undefined || shown() === undefined || !r().ready) && !r().errors.length)) await new Promise((res) => setTimeout(res, 10));
        return { ...(r().marks || {}), firstFrame: first(), shown: shown() };  // an older viewer has no marks
      });
      (firstFrames[file] ||= []).push({ ...m, cold: rep === 0 && file === opt.files[0] });
      await page.close();
    }
  }
  for (const file of opt.files) {
    const v = firstFrames[file], base = path.basename(file, '.html');
    const ms = (k) => v.map((m) => m[k]);
    const ph = (k) => `${k} ${median(ms(k)).toFixed(0)}`;
    console.log(`     ${base}: first frame over ${v.length} openings: min ${Math.min(...ms('firstFrame')).toFixed(0)} ms, median ` +
      `${median(ms('firstFrame')).toFixed(0)} ms, max ${Math.max(...ms('firstFrame')).toFixed(0)} ms (all: ${ms('firstFrame').map((x) => x.toFixed(0)).join(' ')}` +
      `${v[0].cold ? '; the first one cold' : ''}); committed to the compositor: min ${Math.min(...ms('shown')).toFixed(0)} ms, median ${median(ms('shown')).toFixed(0)} ms`);
    if (v[0].module !== undefined) {
      console.log(`     ${base}: median marks (ms after navigation start): ` +
        ['module', 'context', 'three', 'renderer', 'scene', 'ui', 'firstFrame', 'shown', 'panel'].filter((k) => v[0][k] !== undefined).map(ph).join(', '));
    }
  }
  if (opt.timingOnly) {
    for (let rep = 0; rep < 2; ++rep) {
      for (const file of rep % 2 ? [...opt.files].reverse() : opt.files) {
        const page = await context.newPage();
        await page.goto(pathToFileURL(path.resolve(file)).href);
        await page.waitForFunction(() => window.__replay && window.__replay.ready, null, { timeout: 15000 });
        const iv = await page.evaluate(async () => {
          const r = window.__replay;
          r.setTime(0); r.setSpeed(1); if (r.resetFrames) r.resetFrames(); r.play();
          const n0 = r.frameIntervals(100000).length;
          await new Promise((res) => setTimeout(res, 3000));
          r.pause();
          const all = r.frameIntervals(100000);
          return r.resetFrames ? all.slice(1) : all.slice(n0 + 1);
        });
        const f = stats(iv);
        console.log(`     ${path.basename(file, '.html')}: 1x playback: ${f.n} frames, mean interval ${f.mean.toFixed(1)} ms (${(1000 / f.mean).toFixed(1)} fps), ` +
          `median ${f.median.toFixed(1)} ms, p95 ${f.p95.toFixed(1)} ms`);
        await page.close();
      }
    }
    opt.files = [];
  }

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
    const medFirst = median(firstFrames[file].map((m) => m.firstFrame));
    await check(`${base}: first frame within 5 s (target 1 s; median of ${firstFrames[file].length} openings ${medFirst.toFixed(0)} ms)`, async () => {
      assert.ok(medFirst < 5000);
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

    const csvs = opt.csv[path.basename(file)];
    if (csvs) {
      await check(`${base}: the links drawn are the recording's (link masks of ${csvs.length} CSV files), on screen`, async () => {
        if (!(await page.isChecked('#show-links'))) await page.keyboard.press('l');
        const want = csvs.map(expectedLinks);
        const dt = await page.evaluate(() => window.__replay.decisionInterval);
        let compared = 0, some = 0;
        for (let k = 1; k * dt < 20; k += 3) {
          const st = await page.evaluate((x) => { window.__replay.setTime(x); return window.__replay.state(); }, k * dt);
          for (let r = 0; r < csvs.length; ++r) {
            assert.deepEqual(st.links[r], want[r](k * dt), `run ${r} at t = ${(k * dt).toFixed(2)} s`);
            ++compared;
            some += st.links[r].length;
          }
        }
        assert.ok(some > 0, 'no link in the recording to compare');
        // On screen: the link colour appears with the links on and (nearly) not with them off.
        const k = await page.evaluate((dt) => { const r = window.__replay; for (let k = 1; k * dt < 20; ++k) { r.setTime(k * dt); if (r.state().linksDrawn >= 2) return k; } return 1; }, dt);
        await page.evaluate((x) => window.__replay.setTime(x), k * dt);
        const on = await canvasStats(page);
        await shot('links');
        await page.keyboard.press('l');
        const off = await canvasStats(page);
        await page.keyboard.press('l');
        assert.ok(on.link > off.link + 30, `link-coloured pixels: ${on.link} with links, ${off.link} without`);
        console.log(`     ${base}: ${compared} decision/run link sets equal to the CSV's; ${on.link - off.link} link pixels at t = ${(k * dt).toFixed(2)} s`);
      });
    }

    const nRuns = await page.evaluate(() => window.__replay.state().panes[0].runs.length);
    if (nRuns > 1) {
      await check(`${base}: side by side (key s): one non-blank viewport per run, the capture marker in each`, async () => {
        await page.evaluate(() => { window.__replay.follow(''); window.__replay.setView('3d'); });
        await page.keyboard.press('s');
        let st = await page.evaluate(() => { window.__replay.setTime(window.__replay.duration / 2); return window.__replay.state(); });
        assert.equal(st.layout, 'side-by-side');
        assert.equal(st.panes.length, nRuns);
        assert.equal(await page.inputValue('#layout'), 'side-by-side');
        for (let i = 0; i < nRuns; ++i) {
          const { x, y, w, h } = st.panes[i].rect;
          assert.deepEqual(st.panes[i].runs, [i]);
          const s = await canvasStats(page, [x, y, x + w, y + h]);
          assert.ok(s.std > 4 && s.nonbg > 0.01, `pane ${i} blank: luminance std ${s.std.toFixed(2)}, non-background ${(100 * s.nonbg).toFixed(2)} %`);
        }
        assert.ok(st.panes[1].rect.x >= st.panes[0].rect.x + st.panes[0].rect.w, 'panes side by side');
        await shot('side_by_side');
        // The end through the slider; each pane follows its run's first captured evader from above (cameras
        // free: each its own UAV), the gold marker inside that pane's window, and not 0.3 s before.
        const dur = await page.evaluate(() => window.__replay.duration);
        await page.locator('#scrub').fill(String(dur));
        await page.keyboard.press('k');
        assert.equal((await page.evaluate(() => window.__replay.state())).linked, false);
        await page.keyboard.press('2');
        st = await page.evaluate(() => window.__replay.state());
        for (let i = 0; i < nRuns; ++i) {
          const cap = st.visibleEvents.find((e) => e.type === 'capture' && e.run === i);
          assert.ok(cap, `no capture visible in run ${i} at the end`);
          await page.selectOption(`#pane-headers .pane-header:nth-child(${i + 1}) select`, `${i}:${cap.uav}`);
        }
        st = await page.evaluate(() => window.__replay.state());
        await shot('side_by_side_end');
        for (let i = 0; i < nRuns; ++i) {
          const cap = st.visibleEvents.find((e) => e.type === 'capture' && e.run === i);
          assert.equal(st.panes[i].follow, `${i}:${cap.uav}`);
          const [cx, cy] = await page.evaluate(([p, i]) => window.__replay.project(p, i), [cap.p, i]);
          const r = st.panes[i].rect;
          assert.ok(cx > r.x && cx < r.x + r.w && cy > r.y && cy < r.y + r.h, `capture of run ${i} outside its pane`);
          const win = [Math.max(r.x, cx - 50), cy - 50, Math.min(r.x + r.w, cx + 50), cy + 50];
          const s = await canvasStats(page, win);
          assert.ok(s.gold >= 20, `pane ${i}: only ${s.gold} pixels of the capture marker's colour`);
          const before = await page.evaluate((t) => { window.__replay.setTime(t - 0.3); return window.__replay.state(); }, cap.t);
          if (!before.visibleEvents.some((e) => e.type === 'capture' && e.run === i && e.t <= cap.t - 0.3))
            assert.equal((await canvasStats(page, win)).gold, 0, `pane ${i}: capture marker drawn before the capture`);
          await page.evaluate((d) => window.__replay.setTime(d), dur);
        }
      });

      await check(`${base}: side by side: linked cameras move together, free ones each on their own`, async () => {
        await page.keyboard.press('1');
        await page.keyboard.press('Escape');
        await page.evaluate(() => window.__replay.setTime(5));
        const ids = await page.evaluate(() => window.__replay.uavIds());
        const drag = async (pane) => {
          const r = (await page.evaluate(() => window.__replay.state())).panes[pane].rect;
          await page.mouse.move(r.x + r.w / 2, r.y + r.h / 2);
          await page.mouse.down();
          await page.mouse.move(r.x + r.w / 2 + 60, r.y + r.h / 2 + 20, { steps: 4 });
          await page.mouse.up();
          await page.evaluate(() => window.__replay.redraw());
        };
        const offset = (p) => p.cameraPosition.map((v, i) => v - p.target[i]);
        // Free (k pressed above): dragging pane 0 leaves pane 1 alone.
        let a = (await page.evaluate(() => window.__replay.state())).panes;
        await drag(0);
        let b = (await page.evaluate(() => window.__replay.state())).panes;
        assert.ok(Math.hypot(...offset(b[0]).map((v, i) => v - offset(a[0])[i])) > 1, 'the drag turned pane 0');
        assert.deepEqual(offset(b[1]).map((v) => v.toFixed(3)), offset(a[1]).map((v) => v.toFixed(3)), 'free pane 1 moved with pane 0');
        // Linked: following the first pursuer (the menu: the same UAV in each run), a drag in pane 1 turns both.
        await page.keyboard.press('k');
        await page.selectOption('#follow', ids[0]);
        await page.evaluate(() => window.__replay.setTime(6));
        await drag(1);
        b = (await page.evaluate(() => window.__replay.state())).panes;
        assert.equal(b[0].follow, ids[0]);
        assert.equal(b[1].follow, ids[0].replace(/^0:/, '1:'));
        for (let i = 0; i < 3; ++i) assert.ok(Math.abs(offset(b[0])[i] - offset(b[1])[i]) < 1e-3, 'linked panes keep one camera offset');
        assert.ok(Math.hypot(...b[0].target.map((v, i) => v - b[1].target[i])) > 1, 'each pane follows its own run\'s UAV');
        await shot('side_by_side_follow');
        await page.keyboard.press('Escape');
        await page.keyboard.press('s');
        assert.equal((await page.evaluate(() => window.__replay.state())).layout, 'overlay');
      });

      await check(`${base}: ?layout=side-by-side&link=0&view=xz opens side by side`, async () => {
        const p2 = await context.newPage();
        p2.on('pageerror', (e) => errors.push(String(e)));
        await p2.goto(pathToFileURL(path.resolve(file)).href + '?layout=side-by-side&link=0&view=xz');
        await p2.waitForFunction(() => window.__replay && window.__replay.ready, null, { timeout: 15000 });
        const st = await p2.evaluate(() => window.__replay.state());
        assert.equal(st.layout, 'side-by-side');
        assert.equal(st.linked, false);
        assert.equal(st.view, 'xz');
        assert.equal(st.panes.length, nRuns);
        await p2.close();
      });
    } else {
      await check(`${base}: one run: no layout menu, ?layout=side-by-side ignored`, async () => {
        assert.equal(await page.isVisible('#layout'), false);
        await page.keyboard.press('s');
        assert.equal((await page.evaluate(() => window.__replay.state())).layout, 'overlay');
      });
    }

    // Frame rate at 1x: the page's own requestAnimationFrame intervals over 3 s of playback (counted from the
    // start of the playback), and the script's own time per frame (scene update, draw calls, labels).
    const layouts = nRuns > 1 ? ['overlay', 'side-by-side'] : ['overlay'];
    for (const lay of layouts) {
      const fr = await page.evaluate(async (lay) => {
        const r = window.__replay;
        r.setLayout(lay); r.setTime(0); r.setSpeed(1); r.resetFrames(); r.play();
        await new Promise((res) => setTimeout(res, 3000));
        r.pause();
        const out = { iv: r.frameIntervals(1000).slice(1), cpu: r.cpuTimes(1000) };
        r.setLayout('overlay');
        return out;
      }, lay);
      const f = stats(fr.iv), c = stats(fr.cpu);
      console.log(`     ${base} (${lay}): 1x playback: ${f.n} frames, mean interval ${f.mean.toFixed(1)} ms (${(1000 / f.mean).toFixed(1)} fps), ` +
        `median ${f.median.toFixed(1)} ms, p95 ${f.p95.toFixed(1)} ms; script per frame mean ${c.mean.toFixed(2)} ms, p95 ${c.p95.toFixed(2)} ms`);
      if (file === opt.files[opt.files.length - 1] && lay === 'overlay') {
        await check(`${base}: plays at >= 8 fps at 1x (target 60; measured ${(1000 / f.mean).toFixed(1)})`, async () => {
          assert.ok(1000 / f.mean >= 8);
        });
      }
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
