// The replay viewer (docs/design.md "Replay"): plays the recorded runs embedded in #replay-data on one clock,
// overlaid in one view or side by side (one viewport per run, cameras linked or each following its own UAV).
// three.js (the parts used, and OrbitControls) is inlined, compressed, and run from the page: no network.
// World frame as in the simulator: x east, y north, z up (metres); angles in the data are degrees.
// window.__replay is the hook the browser test (tests/web/) drives and reads (once hook.ready: the side panel
// is made after the first frame); hook.marks times the start-up.

const $ = (id) => document.getElementById(id);
const hook = (window.__replay = { ready: false, errors: [], marks: {} });
const mark = (k) => { hook.marks[k] = performance.now(); };
mark('module');

function fail(msg) {
  $('error').textContent = msg;
  $('error').hidden = false;
  hook.errors.push(msg);
  console.error(msg);
}

// three.js: the bundle of the parts this viewer uses (web/bundle.mjs), inlined by `uavpursuit replay` as the
// base64 of its gzip (after a comment line naming the version): inflated by the browser's DecompressionStream
// and run as a classic script, which sets __uavpThree (no eval, no blob: URLs or module imports). The page
// holds a third of the bytes it would in plain text, which the browser reads and parses before anything else.
// The WebGL context is made while the bundle inflates. Antialiased unless WebGL runs in software (SwiftShader,
// llvmpipe: headless browsers, machines without a GPU), where multisampling costs a third of the frame rate
// (docs/design.md "Replay"); the software check needs a context, so the first one is made without
// multisampling and replaced only on a GPU.
let THREE, OrbitControls, canvas, gl, softwareGl = false;
try {
  const inflated = (async () => {
    const text = $('three').textContent, b64 = text.slice(text.indexOf('\n') + 1).trim();
    const gz = Uint8Array.fromBase64 ? Uint8Array.fromBase64(b64) : Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    return new Response(new Blob([gz]).stream().pipeThrough(new DecompressionStream('gzip'))).text();
  })();
  const makeContext = (antialias) => {
    const c = document.createElement('canvas');
    const g = c.getContext('webgl2', { antialias, alpha: false, depth: true, stencil: false, premultipliedAlpha: true,
      preserveDrawingBuffer: false, powerPreference: 'default' });
    return [c, g];
  };
  [canvas, gl] = makeContext(false);
  if (gl) {
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    softwareGl = /swiftshader|llvmpipe|software/i.test(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : '');
    if (!softwareGl) {
      const lose = gl.getExtension('WEBGL_lose_context');
      if (lose) lose.loseContext();
      [canvas, gl] = makeContext(true);
    }
  }
  mark('context');
  const script = document.createElement('script');
  script.textContent = await inflated;
  document.head.appendChild(script);  // runs now
  THREE = globalThis.__uavpThree;
  if (!THREE || !THREE.OrbitControls) throw new Error('the inlined three.js bundle did not run');
  ({ OrbitControls } = THREE);
} catch (e) {
  fail('Could not load three.js from the page: ' + e);
  throw e;
}
mark('three');

const DATA = JSON.parse($('replay-data').textContent);
const SC = DATA.scenario;
const DT = SC.decision_interval_s;
const DEG = Math.PI / 180;

// ---------------------------------------------------------------------------------------------------------
// Data: one entry per UAV and run, columns decoded from base64 little-endian arrays.

function decode(b64) {
  if (Uint8Array.fromBase64) return Uint8Array.fromBase64(b64).buffer;  // native (Chromium 140+, Firefox 133+)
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
const LEVEL_COLORS = LEVELS.map((_, l) => '#' + new THREE.Color().setHSL(0.33 * (LEVELS.length === 1 ? 1 : l / (LEVELS.length - 1)), 0.85, 0.47).getHexString());
const threatColor = (l) => LEVEL_COLORS[l] || '#9aa3ad';  // 255 = no level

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
  return { index: ri, label: r.label, file: r.file, episode: r.episode, uavs, events: r.events, visible: true };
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
// Worked out by `uavpursuit replay` (DATA.perfect_channel) so the page need not scan every decision.
const PERFECT = DATA.perfect_channel;
mark('data');

// ---------------------------------------------------------------------------------------------------------
// Scene: what every run shares (grid, arena, axes) in the scene, each run's UAVs, trails, markers and links in
// its own group, shown in the viewports that show the run.

let renderer;
try {
  if (!gl) throw new Error('no WebGL2 context');
  renderer = new THREE.WebGLRenderer({ canvas, context: gl });
  // Only three's own materials: no shader of ours to report on. Checking would wait for every program's
  // compilation in the GPU process before the first frame's other draw calls are even queued.
  renderer.debug.checkShaderErrors = false;
} catch (e) {
  fail('WebGL is not available in this browser: ' + e.message);
  throw e;
}
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
renderer.setScissorTest(true);
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color('#f3f5f8');
mark('renderer');

// Extent of all tracks: the cameras frame it, markers scale with it.
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const u of allUavs) {
  for (let i = 0; i < u.n; ++i) {
    for (let k = 0; k < 3; ++k) {
      const v = u.f[i * F + 1 + k];
      if (v < lo[k]) lo[k] = v;
      if (v > hi[k]) hi[k] = v;
    }
  }
}
const center = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
const EXTENT = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 200);
const MARK = Math.max(30, EXTENT / 40);  // marker length (m)

// Ground grid (500 m cells over the arena), the arena's bounds and the axes at the origin (x red = east,
// y green = north, z blue = up): one line geometry, one draw call (software WebGL pays per draw). Colours
// as sRGB hex; the bounds' are their former 60 % over the background, so nothing here needs blending.
const A = SC.arena_half_width_m, Z0 = SC.floor_m, Z1 = SC.ceiling_m;
const staticLines = (() => {
  const pos = [], col = [];
  const seg = (a, b, hex) => {
    const c = new THREE.Color(hex);
    pos.push(...a, ...b);
    col.push(c.r, c.g, c.b, c.r, c.g, c.b);
  };
  const n = Math.max(2, Math.round((2 * A) / 500)), step = (2 * A) / n;
  for (let i = 0; i <= n; ++i) {
    const v = -A + i * step, hex = 2 * i === n ? 0x9aa6b4 : 0xd3d9e1;
    seg([v, -A, Z0], [v, A, Z0], hex);
    seg([-A, v, Z0], [A, v, Z0], hex);
  }
  const B = 0xadb6c0;
  for (const z of [Z0, Z1]) {
    seg([-A, -A, z], [A, -A, z], B); seg([A, -A, z], [A, A, z], B); seg([A, A, z], [-A, A, z], B); seg([-A, A, z], [-A, -A, z], B);
  }
  for (const x of [-A, A]) for (const y of [-A, A]) seg([x, y, Z0], [x, y, Z1], B);
  const L = Math.max(500, EXTENT / 8);
  seg([0, 0, Z0], [L, 0, Z0], '#c0392b'); seg([0, 0, Z0], [0, L, Z0], '#27ae60'); seg([0, 0, Z0], [0, 0, Z0 + L], '#2c6fbb');
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
  return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true }));
})();
scene.add(staticLines);

// A UAV marker: a dart pointing along +x with its wings in the x-y plane and a fin up (oriented by heading,
// flight-path angle and bank).
function dartGeometry(L) {
  const W = 0.55 * L, H = 0.3 * L;
  const v = [L, 0, 0, -0.6 * L, W, 0, -0.3 * L, 0, 0,  L, 0, 0, -0.3 * L, 0, 0, -0.6 * L, -W, 0,
    0, 0, 0, -0.6 * L, 0, 0, -0.6 * L, 0, H];
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(v, 3));
  return g;
}
const dartGeo = dartGeometry(MARK);
// The capture radius: three great circles (the sphere's outline from any side) in #d62728 at 35 % over the
// background, opaque: 144 segments, where a wireframe sphere drew ~1400 blended ones per evader.
const radiusGeo = (() => {
  const R = SC.capture_radius_m, K = 48, pos = [];
  for (let k = 0; k < K; ++k) {
    const a = (2 * Math.PI * k) / K, b = (2 * Math.PI * (k + 1)) / K;
    const [ca, sa, cb, sb] = [Math.cos(a) * R, Math.sin(a) * R, Math.cos(b) * R, Math.sin(b) * R];
    pos.push(ca, sa, 0, cb, sb, 0, ca, 0, sa, cb, 0, sb, 0, ca, sa, 0, cb, sb);
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  return g;
})();
const radiusMat = new THREE.LineBasicMaterial({ color: 0xe9adaf });

// Trails: one line per UAV over all its rows, built once (typed arrays: position and colour per row, a
// pursuer's own colour, an evader's threat level). A frame only moves the draw range and writes the
// interpolated current position into the vertex after the last row passed (restored when the clock moves on),
// so a frame uploads two vertices per UAV instead of the whole trail.
for (const r of runs) {
  r.group = new THREE.Group();
  scene.add(r.group);
  for (const u of r.uavs) {
    u.mesh = new THREE.Mesh(dartGeo, new THREE.MeshBasicMaterial({ color: u.color, side: THREE.DoubleSide }));
    u.mesh.rotation.order = 'ZYX';
    r.group.add(u.mesh);
    const pos = new Float32Array((u.n + 1) * 3), col = new Float32Array((u.n + 1) * 3);
    const own = new THREE.Color(u.color), levelRgb = LEVELS.map((_, l) => new THREE.Color(threatColor(l))), none = new THREE.Color(threatColor(255));
    for (let i = 0; i < u.n; ++i) {
      pos[3 * i] = u.f[i * F + 1]; pos[3 * i + 1] = u.f[i * F + 2]; pos[3 * i + 2] = u.f[i * F + 3];
      const c = u.role === 'evader' ? levelRgb[u.threat[i]] || none : own;
      col[3 * i] = c.r; col[3 * i + 1] = c.g; col[3 * i + 2] = c.b;
    }
    u.rowPos = pos.slice(); u.rowCol = col.slice();  // the rows as recorded, to restore a head vertex from
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3).setUsage(THREE.DynamicDrawUsage));
    g.setAttribute('color', new THREE.BufferAttribute(col, 3).setUsage(THREE.DynamicDrawUsage));
    g.setDrawRange(0, 0);
    u.trail = new THREE.Line(g, new THREE.LineBasicMaterial({ vertexColors: true }));
    u.trail.frustumCulled = false;
    u.head = -1;  // vertex holding the interpolated position (-1: none)
    r.group.add(u.trail);
    if (u.role === 'evader') {
      u.radius = new THREE.LineSegments(radiusGeo, radiusMat);
      r.group.add(u.radius);
    }
    u.label = document.createElement('div');
    u.label.textContent = u.name + (runs.length > 1 ? ' · ' + r.label : '');
    u.label.style.color = u.color;
    u.labelAt = '';
    $('labels').appendChild(u.label);
  }
}

// Event markers, shown from their time on: capture = gold octahedron, collision = red cross, ground impact =
// dark cone pointing down onto the ground.
const EVENT_STYLE = { capture: 0xf2b705, collision: 0xd62728, ground: 0x333333 };
const eventMat = Object.fromEntries(Object.entries(EVENT_STYLE).map(([k, c]) => [k, new THREE.MeshBasicMaterial({ color: c })]));
const captureGeo = new THREE.OctahedronGeometry(0.8 * MARK), barGeo = new THREE.BoxGeometry(1.6 * MARK, 0.25 * MARK, 0.25 * MARK),
  coneGeo = new THREE.ConeGeometry(0.5 * MARK, 1.2 * MARK, 12);
const events = [];
for (const r of runs) {
  for (const e of r.events) {
    let obj;
    if (e.type === 'capture') {
      obj = new THREE.Mesh(captureGeo, eventMat.capture);
    } else if (e.type === 'collision') {
      obj = new THREE.Group();
      for (const s of [1, -1]) {
        const bar = new THREE.Mesh(barGeo, eventMat.collision);
        bar.rotation.z = s * Math.PI / 4;
        obj.add(bar);
      }
    } else {
      obj = new THREE.Group();
      const cone = new THREE.Mesh(coneGeo, eventMat.ground);
      cone.rotation.x = -Math.PI / 2;
      obj.add(cone);
    }
    obj.position.set(e.x, e.y, e.z);
    obj.visible = false;
    r.group.add(obj);
    events.push({ ...e, run: r.index, obj });
  }
}

// Links between pursuers whose message got through in the current decision (either direction), per run.
const linkMat = new THREE.LineBasicMaterial({ color: 0x00a0c0, transparent: true, opacity: 0.7 });
for (const r of runs) {
  r.pursuers = r.uavs.filter((u) => u.role === 'pursuer');
  const n = r.pursuers.length, max = Math.max(1, (n * (n - 1)) / 2);
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(max * 6), 3).setUsage(THREE.DynamicDrawUsage));
  r.links = new THREE.LineSegments(g, linkMat);
  r.links.frustumCulled = false;
  r.linkPairs = [];
  r.group.add(r.links);
}
mark('scene');

// ---------------------------------------------------------------------------------------------------------
// Viewports ("panes"): overlay = one pane showing every run over the whole window; side by side = one pane per
// run, left of the side panel. Each pane has its own cameras (a perspective orbit camera for 3D, an
// orthographic one for the paper's XY/XZ/YZ projections), controls and followed UAV; with linked cameras the
// pane last touched sets the view direction and zoom of the others (and their position when not following).

const VIEWS = {
  '3d': { name: '3D orbit view (x east, y north, z up)' },
  xy: { name: 'XY: top view (x east →, y north ↑)', dir: [0, 0, 1], up: [0, 1, 0] },
  xz: { name: 'XZ: side view from the south (x east →, z up ↑)', dir: [0, -1, 0], up: [0, 0, 1] },
  yz: { name: 'YZ: side view from the east (y north →, z up ↑)', dir: [1, 0, 0], up: [0, 0, 1] },
};
const LAYOUTS = ['overlay', 'side-by-side'];
const query = new URLSearchParams(window.location.search);
let layout = runs.length > 1 && LAYOUTS.includes(query.get('layout') || DATA.layout) ? query.get('layout') || DATA.layout : 'overlay';
let linked = query.has('link') ? !/^(0|false|no|off)$/i.test(query.get('link')) : true;
let view = VIEWS[query.get('view')] ? query.get('view') : '3d';
let panes = [], activePane = 0;
const tmp = new THREE.Vector3(), tmp2 = new THREE.Vector3();

function makePane(runIdx) {
  const persp = new THREE.PerspectiveCamera(45, 1, 1, 1e6);
  persp.up.set(0, 0, 1);
  const ortho = new THREE.OrthographicCamera(-1, 1, 1, -1, -1e6, 1e6);
  const el = document.createElement('div');
  el.className = 'pane';
  $('panes').appendChild(el);
  const pane = { runs: runIdx, el, persp, ortho, camera: persp, controls: null, followId: '', rect: { x: 0, y: 0, w: 1, h: 1 } };
  const touch = () => { activePane = panes.indexOf(pane); };
  el.addEventListener('pointerdown', touch, true);
  el.addEventListener('wheel', touch, { capture: true, passive: true });
  if (layout === 'side-by-side') {
    const r = runs[runIdx[0]];
    const hdr = document.createElement('div');
    hdr.className = 'pane-header';
    hdr.innerHTML = `<b>${esc(r.label)}</b> <select title="This view follows (f: every view, Esc: free)"><option value="">free</option></select>`;
    const sel = hdr.querySelector('select');
    for (const u of r.uavs) sel.add(new Option(u.name, u.id));
    sel.addEventListener('change', () => setFollow(sel.value, panes.indexOf(pane)));
    $('pane-headers').appendChild(hdr);
    pane.header = hdr;
    pane.select = sel;
  }
  return pane;
}

function setLayout(l, opts = {}) {
  if (!LAYOUTS.includes(l) || (runs.length < 2 && l !== 'overlay')) return;
  const follows = panes.map((p) => p.followId);
  for (const p of panes) {
    if (p.controls) p.controls.dispose();
    p.el.remove();
    if (p.header) p.header.remove();
  }
  layout = l;
  panes = l === 'overlay' ? [makePane(runs.map((r) => r.index))] : runs.map((r) => makePane([r.index]));
  activePane = 0;
  document.body.classList.toggle('side-by-side', l === 'side-by-side');
  $('layout').value = l;
  $('link-group').hidden = l !== 'side-by-side';
  resize();
  // Keep what was followed: the same UAV (by name) in each run's pane, or the first pane's in the overlay.
  const first = follows.find((f) => f) || '';
  for (let i = 0; i < panes.length; ++i) panes[i].followId = first ? sameUavIn(first, panes[i]) : '';
  if (!opts.keepView) setView(view);
}

// The UAV of pane p with the name of UAV `id` (its run's when the pane shows that run).
function sameUavIn(id, p) {
  const u = uavById(id);
  if (!u) return '';
  if (p.runs.includes(u.run)) return id;
  const v = runs[p.runs[0]].uavs.find((x) => x.name === u.name);
  return v ? v.id : '';
}

// Pane rectangles (CSS pixels, from the top left). The canvas covers the window left of the side panel (what
// is under the panel is not drawn: a third fewer pixels for software WebGL); the overlay's one pane fills it,
// side-by-side panes tile it, as many columns as keep them closest to square.
function resize() {
  const w = window.innerWidth, h = window.innerHeight;
  $('side').style.top = $('bar').offsetHeight + 6 + 'px';
  const fw = w > 900 ? w - $('side').offsetWidth - 16 : w;
  renderer.setSize(fw, h);
  if (layout === 'overlay') {
    panes[0].rect = { x: 0, y: 0, w: fw, h };
  } else {
    const n = panes.length;
    let cols = 1;
    for (let c = 1, best = Infinity; c <= n; ++c) {
      const a = Math.abs(Math.log(fw / c / (h / Math.ceil(n / c))));
      if (a < best) { best = a; cols = c; }
    }
    // The last row may hold fewer panes: they share its width, so the panes cover the whole canvas.
    const rows = Math.ceil(n / cols), ph = Math.floor(h / rows);
    panes.forEach((pane, i) => {
      const row = Math.floor(i / cols), inRow = row === rows - 1 ? n - row * cols : cols, col = i - row * cols;
      const x0 = Math.round((col * fw) / inRow), x1 = Math.round(((col + 1) * fw) / inRow);
      pane.rect = { x: x0, y: row * ph, w: x1 - x0, h: row === rows - 1 ? h - row * ph : ph };
    });
  }
  const top = $('bar').offsetHeight;
  for (const pane of panes) {
    const { x, y, w: pw, h: ph } = pane.rect;
    Object.assign(pane.el.style, { left: x + 'px', top: y + 'px', width: pw + 'px', height: ph + 'px' });
    if (pane.header) Object.assign(pane.header.style, { left: x + 6 + 'px', top: Math.max(y, top) + 6 + 'px' });
    pane.persp.aspect = pw / ph;
    pane.persp.updateProjectionMatrix();
    const half = 0.65 * EXTENT;
    Object.assign(pane.ortho, { left: -half * (pw / ph), right: half * (pw / ph), top: half, bottom: -half });
    pane.ortho.updateProjectionMatrix();
  }
}

function setView(v) {
  if (!VIEWS[v]) return;
  view = v;
  for (const pane of panes) {
    if (pane.controls) pane.controls.dispose();
    const target = pane.followId ? currentPosition(pane.followId) || center.clone() : center.clone();
    if (v === '3d') {
      pane.camera = pane.persp;
      // Following: closer, so the UAV and its neighbours fill the view.
      pane.camera.position.copy(target).add(new THREE.Vector3(-0.55, -1.05, 0.6).multiplyScalar((pane.followId ? 0.3 : 0.95) * EXTENT));
    } else {
      pane.camera = pane.ortho;
      pane.camera.up.set(...VIEWS[v].up);
      pane.camera.position.copy(target).add(new THREE.Vector3(...VIEWS[v].dir).multiplyScalar(4 * EXTENT + 10000));
      pane.camera.zoom = pane.followId ? 3 : 1;
      pane.camera.updateProjectionMatrix();
    }
    pane.camera.lookAt(target);
    pane.controls = new OrbitControls(pane.camera, pane.el);
    pane.controls.target.copy(target);
    pane.controls.enableRotate = v === '3d';
    pane.controls.screenSpacePanning = true;
    pane.controls.update();
    if (pane.select) pane.select.value = pane.followId;
  }
  for (const b of document.querySelectorAll('#views button')) b.classList.toggle('active', b.dataset.view === v);
  const f = panes.map((p) => p.followId.replace(/^\d+:/, '')).filter((x) => x);
  $('viewname').textContent = VIEWS[v].name + (f.length ? ' — following ' + [...new Set(f)].join(', ') : '') +
    (layout === 'side-by-side' ? (linked ? ' · cameras linked' : ' · cameras free') : '');
}

function uavById(id) { return allUavs.find((u) => u.id === id); }
function currentPosition(id) {
  const u = uavById(id);
  const s = u && sample(u, Math.max(t, tOf(u, 0)));
  return s ? new THREE.Vector3(s.x, s.y, s.z) : null;
}

// Follow `id` in pane `pi`; pi = -1 (the header's menu, `f`): every pane follows the UAV of that name in its
// own run. With linked cameras a pane's choice is every pane's too.
function setFollow(id, pi = -1) {
  id = id && uavById(id) ? id : '';
  for (let i = 0; i < panes.length; ++i) {
    if (pi < 0 || i === pi) panes[i].followId = id ? sameUavIn(id, panes[i]) : '';
    else if (linked) panes[i].followId = id ? sameUavIn(id, panes[i]) : '';
  }
  if (pi >= 0) activePane = pi;
  $('follow').value = panes[0].followId;
  setView(view);
}

function setLinked(on) {
  linked = on;
  $('link').checked = on;
  setView(view);
}

// ---------------------------------------------------------------------------------------------------------
// Clock and drawing

let t = 0, playing = false, speed = 1, trailS = DATA.trail_s;
const SPEEDS = [0.25, 0.5, 1, 2, 4, 8, 16];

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

// Writes vertex k of a trail (3 floats of position and colour) and marks it for upload.
function putVertex(u, k, x, y, z, from) {
  const pos = u.trail.geometry.attributes.position, col = u.trail.geometry.attributes.color;
  pos.array[3 * k] = x; pos.array[3 * k + 1] = y; pos.array[3 * k + 2] = z;
  col.array[3 * k] = u.rowCol[3 * from]; col.array[3 * k + 1] = u.rowCol[3 * from + 1]; col.array[3 * k + 2] = u.rowCol[3 * from + 2];
  pos.addUpdateRange(3 * k, 3); col.addUpdateRange(3 * k, 3);
  pos.needsUpdate = true; col.needsUpdate = true;
}

let linksDrawn = 0;
function updateScene() {
  const showRadius = $('show-radius').checked, showLinks = $('show-links').checked;
  for (const u of allUavs) {
    const s = sample(u, t);
    const alive = s && !s.gone;
    u.mesh.visible = !!alive;
    if (u.radius) u.radius.visible = !!alive && showRadius && s.status === 'active';
    u.cur = s;
    if (!s) { u.trail.visible = false; continue; }
    u.trail.visible = true;
    u.mesh.position.set(s.x, s.y, s.z);
    u.mesh.rotation.set(-s.bank * DEG, -s.gamma * DEG, s.psi * DEG);
    u.mesh.material.opacity = s.ended ? 0.5 : 1;
    if (u.radius) u.radius.position.copy(u.mesh.position);
    // Trail: the rows within trail_s before t, then the interpolated current position in vertex s.i + 1.
    const from = trailS > 0 ? Math.max(0, rowAt(u, t - trailS)) : 0;
    const head = s.ended ? -1 : s.i + 1;
    if (u.head >= 0 && u.head !== head) {
      const k = u.head;
      putVertex(u, k, u.rowPos[3 * k], u.rowPos[3 * k + 1], u.rowPos[3 * k + 2], k);
    }
    if (head >= 0) putVertex(u, head, s.x, s.y, s.z, s.i);
    u.head = head;
    u.trail.geometry.setDrawRange(from, (head >= 0 ? head : s.i) + 1 - from);
  }
  for (const e of events) e.obj.visible = t >= e.t - 1e-9;
  // Links of the current decision: pursuers a < b, drawn when a message got through either way.
  linksDrawn = 0;
  for (const r of runs) {
    r.linkPairs.length = 0;
    const arr = r.links.geometry.attributes.position.array, ps = r.pursuers;
    if (showLinks) {
      for (let a = 0; a < ps.length; ++a) {
        for (let b = a + 1; b < ps.length; ++b) {
          const sa = ps[a].cur, sb = ps[b].cur;
          if (!sa || !sb || sa.gone || sb.gone || sa.ended || sb.ended) continue;
          if (!((sa.links >> b) & 1) && !((sb.links >> a) & 1)) continue;
          const k = 6 * r.linkPairs.length;
          arr[k] = sa.x; arr[k + 1] = sa.y; arr[k + 2] = sa.z; arr[k + 3] = sb.x; arr[k + 4] = sb.y; arr[k + 5] = sb.z;
          r.linkPairs.push([ps[a].name, ps[b].name]);
        }
      }
      r.links.geometry.attributes.position.needsUpdate = r.linkPairs.length > 0;
    }
    r.links.geometry.setDrawRange(0, 2 * r.linkPairs.length);
    r.links.visible = r.linkPairs.length > 0;
    if (r.visible) linksDrawn += r.linkPairs.length;
  }
}

// Labels next to the UAVs, in the pane that shows their run (a transform: no layout; written when it changes).
function updateLabels() {
  for (const pane of panes) {
    const { x, y, w, h } = pane.rect;
    for (const ri of pane.runs) {
      for (const u of runs[ri].uavs) {
        let at = 'none';
        if (runs[ri].visible && u.mesh.visible) {
          tmp.copy(u.mesh.position).project(pane.camera);
          const px = x + ((tmp.x + 1) / 2) * w, py = y + ((1 - tmp.y) / 2) * h;
          if (tmp.z <= 1 && tmp.z >= -1 && px >= x && px <= x + w && py >= y && py <= y + h)
            at = `translate(${Math.round(px) + 8}px, ${Math.round(py)}px) translateY(-50%)`;
        }
        if (at === u.labelAt) continue;
        u.labelAt = at;
        if (at === 'none') u.label.style.display = 'none';
        else { u.label.style.display = ''; u.label.style.transform = at; }
      }
    }
  }
}

const fmt = (x, d = 0) => (Number.isFinite(x) ? x.toFixed(d) : '–');
function esc(s) { return String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]); }

// The per-UAV table: rows made once, cells rewritten only when their text changes.
const panelRows = [];
function buildPanel() {
  const body = $('uavs').tBodies[0];
  for (const r of runs) {
    if (runs.length > 1) {
      const tr = body.insertRow();
      tr.className = 'run';
      tr.innerHTML = `<td colspan="8">${esc(r.label)}</td>`;
    }
    for (const u of r.uavs) {
      const tr = body.insertRow();
      tr.dataset.id = u.id;
      tr.innerHTML = `<td><span class="swatch" style="background:${u.color}"></span></td><td>${esc(u.name)}</td><td></td><td></td><td></td><td></td><td></td><td></td>`;
      panelRows.push({ u, tr, cells: [...tr.cells].slice(2), text: ['', '', '', '', '', ''], cls: null });
    }
  }
}
function setText(row, k, s, html = false) {
  if (row.text[k] === s) return;
  row.text[k] = s;
  if (html) row.cells[k].innerHTML = s; else row.cells[k].textContent = s;
}
let clockText = '';
function updatePanel() {
  for (const row of panelRows) {
    const { u } = row, s = u.cur;
    const cls = s && !s.gone ? '' : 'gone';
    if (cls !== row.cls) { row.tr.className = cls; row.cls = cls; }
    setText(row, 0, !s ? '' : s.gone || s.ended ? u.end : 'active');
    setText(row, 1, s ? fmt(s.v, 1) : '');
    setText(row, 2, s ? fmt(s.gamma, 1) : '');
    setText(row, 3, s ? fmt(s.bank, 1) : '');
    setText(row, 4, s ? fmt(s.dist) : '');
    setText(row, 5, u.role === 'evader' && s && s.threat !== 255
      ? `<span class="threat" style="background:${threatColor(s.threat)}">${esc(LEVELS[s.threat].name)}</span>` : '', true);
  }
  const k = Math.round(t / DT + 1e-9);
  const c = `t ${t.toFixed(2)} s / ${DURATION.toFixed(2)} s · decision ${k} / ${Math.round(DURATION / DT)}`;
  if (c !== clockText) { $('clock').textContent = c; clockText = c; }
  $('scrub').value = String(t);
  for (const e of events) {
    const cls = t >= e.t - 1e-9 ? 'past' : 'future';
    if (e.li.className !== cls) e.li.className = cls;
  }
}

// ---------------------------------------------------------------------------------------------------------
// UI

// The title, the runs, the event list, the table and the legend: made after the first frame is drawn.
function buildUi() {
  $('title').textContent = DATA.title;
  document.title = DATA.title;
  $('scrub').max = String(DURATION);
  $('trail').value = String(trailS);
  if (![...$('trail').options].some((o) => o.value === String(trailS))) {
    $('trail').add(new Option(trailS + ' s', String(trailS)), 0);
    $('trail').value = String(trailS);
  }
  $('links-label').textContent = PERFECT ? 'links (every message through)' : 'links (messages through)';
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
  buildPanel();
  $('legend').innerHTML = 'threat: ' + LEVELS.map((l, i) => `<span class="threat" style="background:${threatColor(i)}">${esc(l.name)}</span>`).join('') +
    ` · capture radius ${SC.capture_radius_m} m · decision ${DT} s · ◆ capture ✕ collision ▼ ground impact`;
}

$('play').addEventListener('click', () => setPlaying(!playing));
$('step-back').addEventListener('click', () => stepDecisions(-1));
$('step-fwd').addEventListener('click', () => stepDecisions(1));
$('scrub').addEventListener('input', (e) => { setPlaying(false); setTime(parseFloat(e.target.value)); render(); });
$('speed').addEventListener('change', (e) => setSpeed(parseFloat(e.target.value)));
$('trail').addEventListener('change', (e) => { trailS = parseFloat(e.target.value); });
$('follow').addEventListener('change', (e) => setFollow(e.target.value));
$('layout').addEventListener('change', (e) => setLayout(e.target.value));
$('link').addEventListener('change', (e) => setLinked(e.target.checked));
for (const b of document.querySelectorAll('#views button')) b.addEventListener('click', () => setView(b.dataset.view));
$('help-button').addEventListener('click', () => { $('help').hidden = !$('help').hidden; });
$('uavs').addEventListener('click', (e) => { const tr = e.target.closest('tr[data-id]'); if (tr) setFollow(tr.dataset.id); });

window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'SELECT' || e.ctrlKey || e.metaKey || e.altKey) return;
  const k = e.key;
  if (k === ' ') setPlaying(!playing);
  else if (k === 'ArrowRight') stepDecisions(e.shiftKey ? 10 : 1);
  else if (k === 'ArrowLeft') stepDecisions(e.shiftKey ? -10 : -1);
  else if (k === 'Home') { setPlaying(false); setTime(0); }
  else if (k === 'End') { setPlaying(false); setTime(DURATION); }
  else if (k === '+' || k === '=') setSpeed(SPEEDS[Math.min(SPEEDS.length - 1, SPEEDS.indexOf(speed) + 1)]);
  else if (k === '-' || k === '_') setSpeed(SPEEDS[Math.max(0, SPEEDS.indexOf(speed) - 1)]);
  else if (k >= '1' && k <= '4') setView(['3d', 'xy', 'xz', 'yz'][k - 1]);
  else if (k === 'f') {
    const own = runs[panes[0].runs[0]].uavs, ids = layout === 'overlay' ? allUavs.map((u) => u.id) : own.map((u) => u.id);
    setFollow(ids[(ids.indexOf(panes[0].followId) + 1) % ids.length]);
  }
  else if (k === 'Escape') { setFollow(''); $('help').hidden = true; }
  else if (k === 's') setLayout(layout === 'overlay' ? 'side-by-side' : 'overlay');
  else if (k === 'k') { if (layout === 'side-by-side') setLinked(!linked); }
  else if (k === 't') { const o = $('trail'); o.selectedIndex = (o.selectedIndex + 1) % o.options.length; trailS = parseFloat(o.value); }
  else if (k === 'l') $('show-links').checked = !$('show-links').checked;
  else if (k === 'c') $('show-radius').checked = !$('show-radius').checked;
  else if (k === 'h' || k === '?') $('help').hidden = !$('help').hidden;
  else return;
  e.preventDefault();
});
window.addEventListener('resize', resize);

// ---------------------------------------------------------------------------------------------------------
// Loop

// Following pane cameras move with their UAV at a fixed offset; linked panes take the offset, up vector and
// zoom of the pane last touched (and its target when they follow nothing).
function updateCameras() {
  for (const pane of panes) {
    if (!pane.followId) continue;
    const p = currentPosition(pane.followId);
    if (!p) continue;
    pane.camera.position.add(tmp.copy(p).sub(pane.controls.target));
    pane.controls.target.copy(p);
  }
  const m = panes[Math.min(activePane, panes.length - 1)];
  m.controls.update();
  if (layout !== 'side-by-side' || !linked) {
    for (const pane of panes) if (pane !== m) pane.controls.update();
    return;
  }
  tmp2.copy(m.camera.position).sub(m.controls.target);
  for (const pane of panes) {
    if (pane === m) continue;
    if (!pane.followId) pane.controls.target.copy(m.controls.target);
    pane.camera.position.copy(pane.controls.target).add(tmp2);
    pane.camera.up.copy(m.camera.up);
    if (pane.camera.zoom !== m.camera.zoom) { pane.camera.zoom = m.camera.zoom; pane.camera.updateProjectionMatrix(); }
    pane.camera.lookAt(pane.controls.target);
  }
}

// What a frame shows: the clock, every pane's camera, the toggles. A frame that would draw the same picture as
// the last one is skipped (a paused replay costs nothing; the first frame, drawn before the loop, is the one
// the browser shows first).
let shownKey = '', cpuMs = [];
function frameKey() {
  let k = `${t}|${layout}|${trailS}|${$('show-radius').checked}|${$('show-links').checked}|${runs.map((r) => +r.visible).join('')}|${window.innerWidth}x${window.innerHeight}`;
  for (const p of panes) k += '|' + p.camera.matrixWorld.elements.join(',') + p.camera.projectionMatrix.elements[0] + p.camera.projectionMatrix.elements[5];
  return k;
}
function render(force = true) {
  const c0 = performance.now();
  updateCameras();
  for (const p of panes) p.camera.updateMatrixWorld();
  const key = frameKey();
  if (!force && key === shownKey) return false;
  shownKey = key;
  updateScene();
  const H = window.innerHeight;
  for (const pane of panes) {
    for (const r of runs) r.group.visible = r.visible && pane.runs.includes(r.index);
    const { x, y, w, h } = pane.rect;
    renderer.setViewport(x, H - y - h, w, h);
    renderer.setScissor(x, H - y - h, w, h);
    renderer.render(scene, pane.camera);
  }
  updateLabels();
  cpuMs.push(performance.now() - c0);
  if (cpuMs.length > 1200) cpuMs = cpuMs.slice(-600);
  return true;
}

let last = performance.now(), panelAt = 0, frames = 0, frameMs = [];
function loop(now) {
  const dt = Math.min(0.25, (now - last) / 1000);
  frameMs.push(now - last);
  if (frameMs.length > 1200) frameMs = frameMs.slice(-600);
  last = now;
  if (playing) setTime(t + dt * speed);
  render(false);
  if (now - panelAt > 100) { updatePanel(); panelAt = now; }
  ++frames;
  requestAnimationFrame(loop);
}

// The first frame is drawn now, before the table and the loop start (they come with the next frame).
$('link').checked = linked;
$('show-links').checked = !PERFECT;
if (runs.length < 2) $('layout-group').hidden = true;
setLayout(layout, { keepView: true });
setView(view);
setSpeed(1);
mark('ui');
render();
mark('firstFrame');
hook.firstFrameMs = hook.marks.firstFrame;
// The title, run list, event list and table, then the animation loop, come after the first frame has been
// committed (a task after the next animation frame): the first rendering update lays out and paints the
// bars around the view only, not the side panel.
requestAnimationFrame(() => setTimeout(() => {
  buildUi();
  updatePanel();
  mark('panel');
  hook.ready = true;
  requestAnimationFrame((now) => { last = now; loop(now); });
}, 0));

// The test hook: drive the clock and the cameras, read what is shown. Pane p defaults to the first.
Object.assign(hook, {
  duration: DURATION,
  decisionInterval: DT,
  perfectChannel: PERFECT,
  softwareGl,
  setTime: (x) => { setPlaying(false); setTime(x); render(); updatePanel(); },
  redraw: () => render(),
  play: () => setPlaying(true),
  pause: () => setPlaying(false),
  setSpeed,
  setView: (v) => { setView(v); render(); },
  setLayout: (l) => { setLayout(l); render(); },
  setLinked: (on) => { setLinked(on); render(); },
  follow: (id, p = -1) => { setFollow(id || '', p); render(); },
  uavIds: () => allUavs.map((u) => u.id),
  project: (pt, p = 0) => {
    const pane = panes[p];
    tmp.set(...pt).project(pane.camera);
    return [pane.rect.x + ((tmp.x + 1) / 2) * pane.rect.w, pane.rect.y + ((1 - tmp.y) / 2) * pane.rect.h];
  },
  resetFrames: () => { frameMs = []; cpuMs = []; },
  frameIntervals: (n) => frameMs.slice(-n),
  cpuTimes: (n) => cpuMs.slice(-n),
  state: () => ({
    t, playing, speed, view, layout, linked, follow: panes[0].followId, linksDrawn,
    links: runs.map((r) => r.linkPairs.map((x) => x.join('-'))),
    camera: panes[0].camera.isOrthographicCamera ? 'orthographic' : 'perspective',
    cameraPosition: panes[0].camera.position.toArray(), target: panes[0].controls.target.toArray(), cameraUp: panes[0].camera.up.toArray(),
    panes: panes.map((p) => ({ runs: p.runs, rect: p.rect, follow: p.followId, cameraPosition: p.camera.position.toArray(),
      target: p.controls.target.toArray(), cameraUp: p.camera.up.toArray(), zoom: p.camera.zoom })),
    visibleEvents: events.filter((e) => e.obj.visible && runs[e.run].visible).map((e) => ({ type: e.type, uav: e.uav, t: e.t, run: e.run, p: [e.x, e.y, e.z] })),
    events: events.map((e) => ({ type: e.type, uav: e.uav, t: e.t, by: e.by, run: e.run, p: [e.x, e.y, e.z] })),
    visibleUavs: allUavs.filter((u) => u.mesh.visible && runs[u.run].visible).map((u) => u.id),
    panelRows: $('uavs').tBodies[0].rows.length,
  }),
});
