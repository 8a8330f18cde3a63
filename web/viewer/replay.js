// The replay viewer (docs/design.md "Replay"): plays the recorded runs embedded in #replay-data on one clock.
// three.js and OrbitControls are embedded as text and loaded from blob: URLs, so the page needs no network.
// World frame as in the simulator: x east, y north, z up (metres); angles in the data are degrees.
// window.__replay is the hook the browser test (tests/web/) drives and reads.

const $ = (id) => document.getElementById(id);
const hook = (window.__replay = { ready: false, errors: [] });

function fail(msg) {
  $('error').textContent = msg;
  $('error').hidden = false;
  hook.errors.push(msg);
  console.error(msg);
}

const blobUrl = (text) => URL.createObjectURL(new Blob([text], { type: 'text/javascript' }));
let THREE, OrbitControls;
try {
  const coreUrl = blobUrl($('three-core').textContent);
  const threeUrl = blobUrl($('three-module').textContent.replaceAll('__UAVP_THREE_CORE__', coreUrl));
  const orbitUrl = blobUrl($('three-orbit').textContent.replaceAll('__UAVP_THREE__', threeUrl));
  THREE = await import(threeUrl);
  ({ OrbitControls } = await import(orbitUrl));
} catch (e) {
  fail('Could not load three.js from the page: ' + e);
  throw e;
}

const DATA = JSON.parse($('replay-data').textContent);
const SC = DATA.scenario;
const DT = SC.decision_interval_s;
const DEG = Math.PI / 180;

// ---------------------------------------------------------------------------------------------------------
// Data: one entry per UAV and run, columns decoded from base64 little-endian arrays.

function decode(b64) {
  const bin = atob(b64);
  const u = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) u[i] = bin.charCodeAt(i);
  return u.buffer;
}

const PURSUER_PALETTES = [
  ['#1f5fa8', '#2ca02c', '#17a2b8', '#0b3d6e', '#6abf4b', '#5e9bd6', '#00695c', '#8fb3de'],
  ['#7b3fa0', '#b15ec9', '#5a2a82', '#9c7bd6', '#c38fe0', '#4b1f6e', '#a05fb5', '#d0b0ea'],
  ['#8c6d1f', '#b8892a', '#6b4f12', '#d2a94a', '#a07830', '#5c4410', '#c89b3c', '#e0c27a'],
  ['#2f4f4f', '#5f8f8f', '#1f3f3f', '#7fafaf', '#4f6f6f', '#0f2f2f', '#6f9f9f', '#9fcfcf'],
];
const EVADER_PALETTES = [
  ['#d62728', '#ff7f0e', '#a50f15', '#e8a33d'],
  ['#e7298a', '#f768a1', '#ae017e', '#fa9fb5'],
  ['#8c2d04', '#cc4c02', '#662506', '#ec7014'],
  ['#b2182b', '#d6604d', '#67001f', '#f4a582'],
];

// Threat levels: index 0 is the closest (most dangerous); red through orange and yellow to green.
const LEVELS = SC.levels;
function threatColor(l) {
  if (l === 255 || l === undefined || LEVELS.length === 0) return '#9aa3ad';
  const k = LEVELS.length === 1 ? 1 : l / (LEVELS.length - 1);
  return '#' + new THREE.Color().setHSL((0.33 * k), 0.85, 0.47).getHexString();
}

const runs = DATA.runs.map((r, ri) => {
  let np = 0, ne = 0;
  const uavs = r.uavs.map((u) => {
    const f = new Float32Array(decode(u.f));
    const pal = u.role === 'pursuer' ? PURSUER_PALETTES[ri % 4] : EVADER_PALETTES[ri % 4];
    const color = pal[(u.role === 'pursuer' ? np++ : ne++) % pal.length];
    return {
      run: ri, name: u.name, role: u.role, end: u.end, n: u.n, f,
      threat: new Uint8Array(decode(u.threat)), links: new Uint32Array(decode(u.links)), color,
      id: ri + ':' + u.name,
    };
  });
  return { label: r.label, file: r.file, episode: r.episode, uavs, events: r.events, visible: true };
});
const allUavs = runs.flatMap((r) => r.uavs);
const F = 9;  // floats per row: t, x, y, z, v, gamma, psi, bank, dist
const tOf = (u, i) => u.f[i * F];
const DURATION = Math.max(...allUavs.map((u) => tOf(u, u.n - 1)));

// Index i of the last row with t_i <= t (-1 before the first row).
function rowAt(u, t) {
  let lo = 0, hi = u.n - 1;
  if (t < tOf(u, 0)) return -1;
  if (t >= tOf(u, hi)) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (tOf(u, mid) <= t) lo = mid; else hi = mid;
  }
  return lo;
}

function lerpAngle(a, b, s) {
  let d = b - a;
  while (d > 180) d -= 360;
  while (d < -180) d += 360;
  return a + d * s;
}

// The UAV's state at time t, linearly interpolated between decisions; gone = removed before t.
function sample(u, t) {
  const i = rowAt(u, t);
  if (i < 0) return null;
  const last = i === u.n - 1;
  const s = { i, gone: last && u.end !== 'active' && t > tOf(u, i) + 1e-9, ended: last, status: last ? u.end : 'active' };
  const a = i * F;
  if (last) {
    s.x = u.f[a + 1]; s.y = u.f[a + 2]; s.z = u.f[a + 3]; s.v = u.f[a + 4];
    s.gamma = u.f[a + 5]; s.psi = u.f[a + 6]; s.bank = u.f[a + 7]; s.dist = u.f[a + 8];
  } else {
    const b = a + F, w = (t - u.f[a]) / (u.f[b] - u.f[a]);
    const L = (k) => u.f[a + k] + (u.f[b + k] - u.f[a + k]) * w;
    s.x = L(1); s.y = L(2); s.z = L(3); s.v = L(4); s.gamma = L(5); s.bank = L(7);
    s.psi = lerpAngle(u.f[a + 6], u.f[b + 6], w);
    const d0 = u.f[a + 8], d1 = u.f[b + 8];
    s.dist = Number.isFinite(d0) && Number.isFinite(d1) ? d0 + (d1 - d0) * w : d0;
  }
  s.threat = u.threat[i];
  s.links = u.links[i];
  return s;
}

// Was every message delivered in every run (the perfect channel)? Then links add nothing and start hidden.
function everyLinkUp() {
  for (const r of runs) {
    const ps = r.uavs.filter((u) => u.role === 'pursuer');
    for (let a = 0; a < ps.length; ++a) {
      for (let i = 0; i < ps[a].n; ++i) {
        if (i === ps[a].n - 1 && ps[a].end !== 'active') continue;
        const t = tOf(ps[a], i);
        for (let b = 0; b < ps.length; ++b) {
          if (b === a) continue;
          const j = rowAt(ps[b], t);
          const alive = j >= 0 && tOf(ps[b], j) === t && !(j === ps[b].n - 1 && ps[b].end !== 'active');
          if (alive && !(ps[a].links[i] & (1 << b))) return false;
        }
      }
    }
  }
  return true;
}
const PERFECT = everyLinkUp();

// ---------------------------------------------------------------------------------------------------------
// Scene

// Antialiased unless WebGL runs in software (SwiftShader, llvmpipe: headless browsers, machines without a
// GPU), where multisampling costs a third of the frame rate (docs/design.md "Replay").
let renderer, softwareGl = false;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  const gl = renderer.getContext(), info = gl.getExtension('WEBGL_debug_renderer_info');
  softwareGl = /swiftshader|llvmpipe|software/i.test(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : '');
  if (softwareGl) {
    renderer.dispose();
    renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  }
} catch (e) {
  fail('WebGL is not available in this browser: ' + e.message);
  throw e;
}
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color('#f3f5f8');
scene.add(new THREE.AmbientLight(0xffffff, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(-0.5, -0.8, 1);
scene.add(sun);

// Extent of all tracks: the cameras frame it, markers scale with it.
const box = new THREE.Box3();
for (const u of allUavs) for (let i = 0; i < u.n; ++i) box.expandByPoint(new THREE.Vector3(u.f[i * F + 1], u.f[i * F + 2], u.f[i * F + 3]));
const center = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3());
const EXTENT = Math.max(size.x, size.y, size.z, 200);
const MARK = Math.max(30, EXTENT / 40);  // marker length (m)

// Ground grid (500 m cells over the arena) and the arena's bounds.
const A = SC.arena_half_width_m, Z0 = SC.floor_m, Z1 = SC.ceiling_m;
const grid = new THREE.GridHelper(2 * A, Math.max(2, Math.round((2 * A) / 500)), 0x9aa6b4, 0xd3d9e1);
grid.rotation.x = Math.PI / 2;
grid.position.z = Z0;
scene.add(grid);
const bounds = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(2 * A, 2 * A, Z1 - Z0)),
  new THREE.LineBasicMaterial({ color: 0x7f8c9a, transparent: true, opacity: 0.6 }));
bounds.position.set(0, 0, (Z0 + Z1) / 2);
scene.add(bounds);
const axes = new THREE.AxesHelper(Math.max(500, EXTENT / 8));  // x red (east), y green (north), z blue (up)
axes.setColors(new THREE.Color('#c0392b'), new THREE.Color('#27ae60'), new THREE.Color('#2c6fbb'));
axes.position.set(0, 0, Z0);
scene.add(axes);

// A UAV marker: a dart pointing along +x with its wings in the x-y plane and a fin up (oriented by heading,
// flight-path angle and bank).
function dartGeometry(L) {
  const W = 0.55 * L, H = 0.3 * L;
  const v = [L, 0, 0, -0.6 * L, W, 0, -0.3 * L, 0, 0,  L, 0, 0, -0.3 * L, 0, 0, -0.6 * L, -W, 0,
    0, 0, 0, -0.6 * L, 0, 0, -0.6 * L, 0, H];
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(v, 3));
  g.computeVertexNormals();
  return g;
}
const dartGeo = dartGeometry(MARK);
const radiusGeo = new THREE.SphereGeometry(SC.capture_radius_m, 20, 12);

for (const u of allUavs) {
  u.mesh = new THREE.Mesh(dartGeo, new THREE.MeshBasicMaterial({ color: u.color, side: THREE.DoubleSide }));
  u.mesh.rotation.order = 'ZYX';
  scene.add(u.mesh);
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array((u.n + 1) * 3), 3));
  g.setAttribute('color', new THREE.BufferAttribute(new Float32Array((u.n + 1) * 3), 3));
  u.trail = new THREE.Line(g, new THREE.LineBasicMaterial({ vertexColors: true }));
  u.trail.frustumCulled = false;
  scene.add(u.trail);
  // Per-row trail colours: a pursuer's own colour, an evader's threat level.
  u.rowColor = [];
  for (let i = 0; i < u.n; ++i) u.rowColor.push(new THREE.Color(u.role === 'evader' ? threatColor(u.threat[i]) : u.color));
  if (u.role === 'evader') {
    u.radius = new THREE.Mesh(radiusGeo, new THREE.MeshBasicMaterial({ color: 0xd62728, wireframe: true, transparent: true, opacity: 0.35 }));
    scene.add(u.radius);
  }
  u.label = document.createElement('div');
  u.label.textContent = u.name + (runs.length > 1 ? ' · ' + runs[u.run].label : '');
  u.label.style.color = u.color;
  $('labels').appendChild(u.label);
}

// Event markers, shown from their time on: capture = gold octahedron, collision = red cross, ground impact =
// dark cone pointing down onto the ground with a drop line.
const EVENT_STYLE = { capture: 0xf2b705, collision: 0xd62728, ground: 0x333333 };
const events = [];
runs.forEach((r, ri) => {
  for (const e of r.events) {
    let obj;
    if (e.type === 'capture') {
      obj = new THREE.Mesh(new THREE.OctahedronGeometry(0.8 * MARK), new THREE.MeshBasicMaterial({ color: EVENT_STYLE.capture }));
    } else if (e.type === 'collision') {
      obj = new THREE.Group();
      for (const s of [1, -1]) {
        const bar = new THREE.Mesh(new THREE.BoxGeometry(1.6 * MARK, 0.25 * MARK, 0.25 * MARK), new THREE.MeshBasicMaterial({ color: EVENT_STYLE.collision }));
        bar.rotation.z = s * Math.PI / 4;
        obj.add(bar);
      }
    } else {
      obj = new THREE.Group();
      const cone = new THREE.Mesh(new THREE.ConeGeometry(0.5 * MARK, 1.2 * MARK, 12), new THREE.MeshBasicMaterial({ color: EVENT_STYLE.ground }));
      cone.rotation.x = -Math.PI / 2;
      obj.add(cone);
    }
    obj.position.set(e.x, e.y, e.z);
    obj.visible = false;
    scene.add(obj);
    events.push({ ...e, run: ri, obj });
  }
});

// Links between pursuers whose message got through in the current decision (either direction).
const maxLinks = runs.reduce((s, r) => { const n = r.uavs.filter((u) => u.role === 'pursuer').length; return s + (n * (n - 1)) / 2; }, 0);
const linkGeo = new THREE.BufferGeometry();
linkGeo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(Math.max(1, maxLinks) * 6), 3));
const linkLines = new THREE.LineSegments(linkGeo, new THREE.LineBasicMaterial({ color: 0x00a0c0, transparent: true, opacity: 0.7 }));
linkLines.frustumCulled = false;
scene.add(linkLines);

// ---------------------------------------------------------------------------------------------------------
// Cameras: a perspective orbit camera (3D) and an orthographic one for the paper's XY/XZ/YZ projections.

const persp = new THREE.PerspectiveCamera(45, 1, 1, 1e6);
persp.up.set(0, 0, 1);
const ortho = new THREE.OrthographicCamera(-1, 1, 1, -1, -1e6, 1e6);
const VIEWS = {
  '3d': { name: '3D orbit view (x east, y north, z up)' },
  xy: { name: 'XY: top view (x east →, y north ↑)', dir: [0, 0, 1], up: [0, 1, 0] },
  xz: { name: 'XZ: side view from the south (x east →, z up ↑)', dir: [0, -1, 0], up: [0, 0, 1] },
  yz: { name: 'YZ: side view from the east (y north →, z up ↑)', dir: [1, 0, 0], up: [0, 0, 1] },
};
let view = '3d', camera = persp, controls = null, followId = '';

// The side panel covers the right of the canvas: both cameras render a frustum widened by the panel's width
// and show its left part, so the point the camera looks at sits in the middle of the free area.
function resize() {
  const w = window.innerWidth, h = window.innerHeight;
  const p = w > 900 ? $('side').offsetWidth + 16 : 0;
  renderer.setSize(w, h);
  persp.aspect = (w + p) / h;
  persp.setViewOffset(w + p, h, p, 0, w, h);
  const half = 0.65 * EXTENT;
  ortho.left = -half * ((w + p) / h); ortho.right = half * ((w + p) / h); ortho.top = half; ortho.bottom = -half;
  ortho.setViewOffset(w + p, h, p, 0, w, h);
}

function setView(v) {
  if (!VIEWS[v]) return;
  view = v;
  if (controls) controls.dispose();
  const target = followId ? currentPosition(followId) || center.clone() : center.clone();
  if (v === '3d') {
    camera = persp;
    // Following: closer, so the UAV and its neighbours fill the view.
    camera.position.copy(target).add(new THREE.Vector3(-0.55, -1.05, 0.6).multiplyScalar((followId ? 0.3 : 0.95) * EXTENT));
  } else {
    camera = ortho;
    const d = VIEWS[v].dir;
    camera.up.set(...VIEWS[v].up);
    camera.position.copy(target).add(new THREE.Vector3(...d).multiplyScalar(4 * EXTENT + 10000));
    camera.zoom = followId ? 3 : 1;
    camera.updateProjectionMatrix();
  }
  camera.lookAt(target);
  controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.enableRotate = v === '3d';
  controls.screenSpacePanning = true;
  controls.update();
  for (const b of document.querySelectorAll('#views button')) b.classList.toggle('active', b.dataset.view === v);
  $('viewname').textContent = VIEWS[v].name + (followId ? ' — following ' + followId.replace(/^\d+:/, '') : '');
}

function uavById(id) { return allUavs.find((u) => u.id === id); }
function currentPosition(id) {
  const u = uavById(id);
  const s = u && sample(u, Math.max(t, tOf(u, 0)));
  return s ? new THREE.Vector3(s.x, s.y, s.z) : null;
}

function setFollow(id) {
  followId = id && uavById(id) ? id : '';
  $('follow').value = followId;
  setView(view);
}

// ---------------------------------------------------------------------------------------------------------
// Clock and drawing

let t = 0, playing = false, speed = 1, trailS = DATA.trail_s;
const SPEEDS = [0.25, 0.5, 1, 2, 4, 8, 16];
const tmp = new THREE.Vector3();

function setTime(x) {
  t = Math.min(Math.max(0, x), DURATION);
  if (t >= DURATION && playing) setPlaying(false);
}
function setPlaying(p) {
  if (p && t >= DURATION) t = 0;
  playing = p;
  $('play').textContent = p ? '❚❚' : '▶';
}
function setSpeed(x) {
  speed = SPEEDS.reduce((a, b) => (Math.abs(b - x) < Math.abs(a - x) ? b : a));
  $('speed').value = String(speed);
}
function stepDecisions(k) {
  setPlaying(false);
  setTime((Math.round(t / DT + 1e-6 * Math.sign(k)) + k) * DT);
}

let linksDrawn = 0;
function updateScene() {
  const showRadius = $('show-radius').checked, showLinks = $('show-links').checked;
  for (const u of allUavs) {
    const vis = runs[u.run].visible;
    const s = sample(u, t);
    const alive = vis && s && !s.gone;
    u.mesh.visible = !!alive;
    u.label.style.display = alive ? '' : 'none';
    if (u.radius) u.radius.visible = !!alive && showRadius && s.status === 'active';
    u.cur = s;
    if (!s || !vis) { u.trail.visible = false; continue; }
    u.trail.visible = true;
    u.mesh.position.set(s.x, s.y, s.z);
    u.mesh.rotation.set(-s.bank * DEG, -s.gamma * DEG, s.psi * DEG);
    u.mesh.material.opacity = s.ended ? 0.5 : 1;
    if (u.radius) u.radius.position.copy(u.mesh.position);
    // Trail: the rows within trail_s before t, then the interpolated current position.
    const from = trailS > 0 ? Math.max(0, rowAt(u, t - trailS)) : 0;
    const pos = u.trail.geometry.attributes.position, col = u.trail.geometry.attributes.color;
    let k = 0;
    for (let i = from; i <= s.i; ++i, ++k) {
      pos.array.set([u.f[i * F + 1], u.f[i * F + 2], u.f[i * F + 3]], 3 * k);
      const c = u.rowColor[i];
      col.array.set([c.r, c.g, c.b], 3 * k);
    }
    if (!s.ended) {
      pos.array.set([s.x, s.y, s.z], 3 * k);
      const c = u.rowColor[s.i];
      col.array.set([c.r, c.g, c.b], 3 * k);
      ++k;
    }
    u.trail.geometry.setDrawRange(0, k);
    pos.needsUpdate = true;
    col.needsUpdate = true;
  }
  for (const e of events) e.obj.visible = runs[e.run].visible && t >= e.t - 1e-9;
  // Links of the current decision: pursuers a < b, drawn when a message got through either way.
  linksDrawn = 0;
  if (showLinks) {
    const arr = linkGeo.attributes.position.array;
    for (const r of runs) {
      if (!r.visible) continue;
      const ps = r.uavs.filter((u) => u.role === 'pursuer');
      for (let a = 0; a < ps.length; ++a) {
        for (let b = a + 1; b < ps.length; ++b) {
          const sa = ps[a].cur, sb = ps[b].cur;
          if (!sa || !sb || sa.gone || sb.gone || sa.ended || sb.ended) continue;
          if (!((sa.links >> b) & 1) && !((sb.links >> a) & 1)) continue;
          arr.set([sa.x, sa.y, sa.z, sb.x, sb.y, sb.z], 6 * linksDrawn++);
        }
      }
    }
    linkGeo.attributes.position.needsUpdate = true;
  }
  linkGeo.setDrawRange(0, 2 * linksDrawn);
  linkLines.visible = linksDrawn > 0;
}

function updateLabels() {
  const w = window.innerWidth, h = window.innerHeight;
  for (const u of allUavs) {
    if (u.label.style.display === 'none') continue;
    tmp.copy(u.mesh.position).project(camera);
    if (tmp.z > 1 || tmp.z < -1) { u.label.style.display = 'none'; continue; }
    u.label.style.left = ((tmp.x + 1) / 2) * w + 'px';
    u.label.style.top = ((1 - tmp.y) / 2) * h + 'px';
  }
}

const fmt = (x, d = 0) => (Number.isFinite(x) ? x.toFixed(d) : '–');
function updatePanel() {
  const rows = [];
  runs.forEach((r, ri) => {
    if (runs.length > 1) rows.push(`<tr class="run"><td colspan="8">${esc(r.label)}</td></tr>`);
    for (const u of r.uavs) {
      const s = u.cur;
      const state = !s ? '' : s.gone || s.ended ? u.end : 'active';
      const threat = u.role === 'evader' && s && s.threat !== 255
        ? `<span class="threat" style="background:${threatColor(s.threat)}">${esc(LEVELS[s.threat].name)}</span>` : '';
      rows.push(`<tr class="${s && !s.gone ? '' : 'gone'}" data-id="${esc(u.id)}"><td><span class="swatch" style="background:${u.color}"></span></td>` +
        `<td>${esc(u.name)}</td><td>${state}</td><td>${s ? fmt(s.v, 1) : ''}</td><td>${s ? fmt(s.gamma, 1) : ''}</td>` +
        `<td>${s ? fmt(s.bank, 1) : ''}</td><td>${s ? fmt(s.dist) : ''}</td><td>${threat}</td></tr>`);
    }
  });
  $('uavs').tBodies[0].innerHTML = rows.join('');
  const k = Math.round(t / DT + 1e-9);
  $('clock').textContent = `t ${t.toFixed(2)} s / ${DURATION.toFixed(2)} s · decision ${k} / ${Math.round(DURATION / DT)}`;
  $('scrub').value = String(t);
  for (const e of events) e.li.className = t >= e.t - 1e-9 ? 'past' : 'future';
}

function esc(s) { return String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]); }

// ---------------------------------------------------------------------------------------------------------
// UI

$('title').textContent = DATA.title;
document.title = DATA.title;
$('scrub').max = String(DURATION);
$('trail').value = String(trailS);
if (![...$('trail').options].some((o) => o.value === String(trailS))) {
  $('trail').add(new Option(trailS + ' s', String(trailS)), 0);
  $('trail').value = String(trailS);
}
$('links-label').textContent = PERFECT ? 'links (every message through)' : 'links (messages through)';
$('show-links').checked = !PERFECT;
for (const u of allUavs) $('follow').add(new Option(u.name + (runs.length > 1 ? ' · ' + runs[u.run].label : ''), u.id));
runs.forEach((r, ri) => {
  const caps = r.events.filter((e) => e.type === 'capture');
  const ne = r.uavs.filter((u) => u.role === 'evader').length;
  const end = Math.max(...r.uavs.map((u) => tOf(u, u.n - 1)));
  const outcome = caps.length === ne ? `all ${ne} captured by ${end.toFixed(2)} s` : `${caps.length}/${ne} captured, ends at ${end.toFixed(2)} s`;
  const lab = document.createElement('label');
  lab.innerHTML = `<input type="checkbox" checked> <b>${esc(r.label)}</b> <span class="outcome">(${esc(r.file)}, episode ${r.episode}: ${outcome})</span>`;
  lab.querySelector('input').addEventListener('change', (ev) => { r.visible = ev.target.checked; });
  $('runs').appendChild(lab);
  for (const e of r.events) {
    const li = document.createElement('li');
    const what = e.type === 'capture' ? `${e.uav} captured${e.by ? ' by ' + e.by : ''}`
      : e.type === 'collision' ? `${e.uav}${e.with ? ' × ' + e.with : ''} collided` : `${e.uav} hit the ground`;
    li.textContent = `${e.t.toFixed(2)} s — ${what}` + (runs.length > 1 ? ` (${r.label})` : '');
    li.addEventListener('click', () => { setPlaying(false); setTime(e.t); });
    $('events').appendChild(li);
    events.find((x) => x.run === ri && x.t === e.t && x.uav === e.uav).li = li;
  }
});
$('legend').innerHTML = 'threat: ' + LEVELS.map((l, i) => `<span class="threat" style="background:${threatColor(i)}">${esc(l.name)}</span>`).join('') +
  ` · capture radius ${SC.capture_radius_m} m · decision ${DT} s · ◆ capture ✕ collision ▼ ground impact`;

$('play').addEventListener('click', () => setPlaying(!playing));
$('step-back').addEventListener('click', () => stepDecisions(-1));
$('step-fwd').addEventListener('click', () => stepDecisions(1));
$('scrub').addEventListener('input', (e) => { setPlaying(false); setTime(parseFloat(e.target.value)); });
$('speed').addEventListener('change', (e) => setSpeed(parseFloat(e.target.value)));
$('trail').addEventListener('change', (e) => { trailS = parseFloat(e.target.value); });
$('follow').addEventListener('change', (e) => setFollow(e.target.value));
for (const b of document.querySelectorAll('#views button')) b.addEventListener('click', () => setView(b.dataset.view));
$('help-button').addEventListener('click', () => { $('help').hidden = !$('help').hidden; });
$('uavs').addEventListener('click', (e) => { const tr = e.target.closest('tr[data-id]'); if (tr) setFollow(tr.dataset.id); });

window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'SELECT' || e.ctrlKey || e.metaKey || e.altKey) return;
  const k = e.key;
  const used = true;
  if (k === ' ') setPlaying(!playing);
  else if (k === 'ArrowRight') stepDecisions(e.shiftKey ? 10 : 1);
  else if (k === 'ArrowLeft') stepDecisions(e.shiftKey ? -10 : -1);
  else if (k === 'Home') { setPlaying(false); setTime(0); }
  else if (k === 'End') { setPlaying(false); setTime(DURATION); }
  else if (k === '+' || k === '=') setSpeed(SPEEDS[Math.min(SPEEDS.length - 1, SPEEDS.indexOf(speed) + 1)]);
  else if (k === '-' || k === '_') setSpeed(SPEEDS[Math.max(0, SPEEDS.indexOf(speed) - 1)]);
  else if (k >= '1' && k <= '4') setView(['3d', 'xy', 'xz', 'yz'][k - 1]);
  else if (k === 'f') { const i = allUavs.findIndex((u) => u.id === followId); setFollow(allUavs[(i + 1) % allUavs.length].id); }
  else if (k === 'Escape') { setFollow(''); $('help').hidden = true; }
  else if (k === 't') { const o = $('trail'); o.selectedIndex = (o.selectedIndex + 1) % o.options.length; trailS = parseFloat(o.value); }
  else if (k === 'l') $('show-links').checked = !$('show-links').checked;
  else if (k === 'c') $('show-radius').checked = !$('show-radius').checked;
  else if (k === 'h' || k === '?') $('help').hidden = !$('help').hidden;
  else return;
  if (used) e.preventDefault();
});
window.addEventListener('resize', resize);

// ---------------------------------------------------------------------------------------------------------
// Loop

let last = performance.now(), panelAt = 0, frames = 0;
const frameMs = [];
function render() {
  updateScene();
  if (followId) {
    const p = currentPosition(followId);
    if (p) {
      camera.position.add(tmp.copy(p).sub(controls.target));
      controls.target.copy(p);
    }
  }
  controls.update();
  renderer.render(scene, camera);
  updateLabels();
}
function loop(now) {
  const dt = Math.min(0.25, (now - last) / 1000);
  frameMs.push(now - last);
  if (frameMs.length > 1200) frameMs.shift();
  last = now;
  if (playing) setTime(t + dt * speed);
  render();
  if (now - panelAt > 100) { updatePanel(); panelAt = now; }
  ++frames;
  if (frames === 1) hook.firstFrameMs = performance.now();
  requestAnimationFrame(loop);
}

resize();
setView('3d');
setSpeed(1);
requestAnimationFrame(loop);

// The test hook: drive the clock and the cameras, read what is shown.
Object.assign(hook, {
  ready: true,
  duration: DURATION,
  decisionInterval: DT,
  perfectChannel: PERFECT,
  softwareGl,
  setTime: (x) => { setPlaying(false); setTime(x); render(); updatePanel(); },
  play: () => setPlaying(true),
  pause: () => setPlaying(false),
  setSpeed,
  setView: (v) => { setView(v); render(); },
  follow: (id) => { setFollow(id || ''); render(); },
  uavIds: () => allUavs.map((u) => u.id),
  project: (p) => { tmp.set(...p).project(camera); return [((tmp.x + 1) / 2) * window.innerWidth, ((1 - tmp.y) / 2) * window.innerHeight]; },
  frameIntervals: (n) => frameMs.slice(-n),
  state: () => ({
    t, playing, speed, view, follow: followId, linksDrawn,
    camera: camera.isOrthographicCamera ? 'orthographic' : 'perspective',
    cameraPosition: camera.position.toArray(), target: controls.target.toArray(), cameraUp: camera.up.toArray(),
    visibleEvents: events.filter((e) => e.obj.visible).map((e) => ({ type: e.type, uav: e.uav, t: e.t, run: e.run, p: [e.x, e.y, e.z] })),
    events: events.map((e) => ({ type: e.type, uav: e.uav, t: e.t, by: e.by, run: e.run, p: [e.x, e.y, e.z] })),
    visibleUavs: allUavs.filter((u) => u.mesh.visible).map((u) => u.id),
    panelRows: $('uavs').tBodies[0].rows.length,
  }),
});
