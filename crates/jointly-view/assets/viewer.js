// jointly viewer. One module, inlined into the page by jointly-view.
// Data: <script id="jointly-data"> (JSON). three.js: <script id="jointly-three">
// (zlib + base64), inflated with DecompressionStream and imported from a blob:
// URL, so the page needs no server and no network.
//
// Forward kinematics is done here, in double precision, from the URDF joints
// (origin, axis, type; mimic and eliminated joints through
// value = multiplier * q[variable] + offset). Tests compare it with jointly's.
//
// Test hook: window.jointlyViewer = {ready, error, links, samples, joints,
// sample, solver, solvers, seek(k), selectSolver(name), linkFrames(), tip(),
// errors(), playing(), canvasPNG(), loadMs}.

const api = {
  ready: false,
  error: null,
  links: 0,
  samples: 0,
  joints: {},
  sample: 0,
  solver: null,
  solvers: [],
  loadMs: null,
  seek() {},
  selectSolver() {},
  linkFrames() { return []; },
  tip() { return null; },
};
window.jointlyViewer = api;

const D = JSON.parse(document.getElementById('jointly-data').textContent);
const message = document.getElementById('message');

function fail(e) {
  api.error = String(e && e.message ? e.message : e);
  message.textContent = 'The viewer could not start: ' + api.error;
  message.className = 'error';
  console.error(e);
}
window.addEventListener('error', (ev) => fail(ev.error || ev.message));
window.addEventListener('unhandledrejection', (ev) => fail(ev.reason));

// ---------------------------------------------------------------- data
function bytes(b64) {
  const bin = atob(b64);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}
const f64 = (b64) => new Float64Array(bytes(b64).buffer);
const f32 = (b64) => new Float32Array(bytes(b64).buffer);

async function loadThree() {
  if (typeof DecompressionStream === 'undefined') {
    throw new Error('this browser has no DecompressionStream (Chrome 80+, Firefox 113+, Safari 16.4+ have it)');
  }
  const z = bytes(document.getElementById('jointly-three').textContent.trim());
  const stream = new Blob([z]).stream().pipeThrough(new DecompressionStream('deflate'));
  const text = await new Response(stream).text();
  const url = URL.createObjectURL(new Blob([text], { type: 'text/javascript' }));
  try {
    return await import(url);
  } finally {
    URL.revokeObjectURL(url);
  }
}

// ---------------------------------------------------------- kinematics
// A pose is 12 numbers: rotation row-major, then translation.
const IDENTITY = [1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0];

function compose(a, b) {
  const o = new Array(12);
  for (let i = 0; i < 3; i++) {
    const a0 = a[3 * i], a1 = a[3 * i + 1], a2 = a[3 * i + 2];
    o[3 * i] = a0 * b[0] + a1 * b[3] + a2 * b[6];
    o[3 * i + 1] = a0 * b[1] + a1 * b[4] + a2 * b[7];
    o[3 * i + 2] = a0 * b[2] + a1 * b[5] + a2 * b[8];
    o[9 + i] = a0 * b[9] + a1 * b[10] + a2 * b[11] + a[9 + i];
  }
  return o;
}

function motion(joint, v) {
  const [x, y, z] = joint.axis;
  if (joint.motion === 'prismatic') return [1, 0, 0, 0, 1, 0, 0, 0, 1, x * v, y * v, z * v];
  const c = Math.cos(v), s = Math.sin(v), C = 1 - c;
  return [
    c + x * x * C, x * y * C - z * s, x * z * C + y * s,
    y * x * C + z * s, c + y * y * C, y * z * C - x * s,
    z * x * C - y * s, z * y * C + x * s, c + z * z * C,
    0, 0, 0,
  ];
}

function jointValues(q) {
  return D.joints.map((j) => j.multiplier * q[j.variable] + j.offset);
}

/** World (base) frame of every link at q. */
function fk(q) {
  const values = jointValues(q);
  const W = new Array(D.links.length);
  D.links.forEach((l, i) => {
    if (l.parent === null) {
      W[i] = IDENTITY.slice();
      return;
    }
    let m = compose(W[l.parent], l.joint.origin);
    if (l.joint.drive !== null) m = compose(m, motion(l.joint, values[l.joint.drive]));
    W[i] = m;
  });
  return W;
}

// ---------------------------------------------------------------- run
const nvar = D.variables.length;
const run = D.run;
const N = run ? run.samples : 1;
const T = run ? f64(run.t) : new Float64Array([0]);
const target = run ? f64(run.target) : null;
// No red (not-converged ticks) and no orange (the target) among the solvers.
const PALETTE = ['#1f77b4', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f', '#393b79'];
const TARGET_COLOR = '#ff7f0e';
const solvers = run
  ? run.solvers.map((s, i) => ({
      name: s.name,
      color: PALETTE[i % PALETTE.length],
      q: f64(s.q),
      status: s.status ? { names: s.status.names, codes: bytes(s.status.codes) } : null,
      errors: s.constraintErrors.map(f32),
      task: f32(s.taskErrorMm),
      orientation: s.orientationErrorDeg ? f32(s.orientationErrorDeg) : null,
    }))
  : [];
let current = 0; // selected solver

function qAt(k) {
  if (!solvers.length) return D.home;
  const s = solvers[current];
  return s.q.subarray(k * nvar, (k + 1) * nvar);
}
function statusAt(s, k) {
  return s.status ? s.status.names[s.status.codes[k]] : null;
}

// ------------------------------------------------------------ helpers
function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'style') e.style.cssText = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}
function fmt(v) {
  if (!Number.isFinite(v)) return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a < 1e-3 || a >= 1e5) return v.toExponential(2);
  return v.toPrecision(4);
}
function jointText(j, v) {
  return j.angular ? (v * 180 / Math.PI).toFixed(3) + '°' : v.toFixed(5) + ' m';
}

// -------------------------------------------------------------- charts
class Chart {
  constructor(parent, title, unit) {
    this.unit = unit;
    this.value = el('span');
    this.canvas = el('canvas');
    this.base = document.createElement('canvas');
    parent.append(el('div', { class: 'chart' }, el('div', { class: 'ttl' }, el('span', { title }, title), this.value), this.canvas));
  }
  /** values: |error| per sample; bad: per-sample flags (not converged). */
  set(values, bad) {
    this.values = values;
    this.bad = bad;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(100, this.canvas.clientWidth || 340), h = this.canvas.clientHeight || 96;
    for (const c of [this.canvas, this.base]) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
    this.w = w; this.h = h; this.dpr = dpr;
    const g = this.base.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    let max = 0, minPos = Infinity;
    for (const v of values) {
      const a = Math.abs(v);
      if (a > max) max = a;
      if (a > 0 && a < minPos) minPos = a;
    }
    let hi = max > 0 ? Math.ceil(Math.log10(max)) : 0;
    let lo = max > 0 ? Math.floor(Math.log10(minPos)) : -1;
    lo = Math.max(lo, hi - 16);
    if (lo >= hi) lo = hi - 1;
    this.lo = lo; this.hi = hi;
    const L = 38, R = 6, Tp = 7, B = 14;
    this.plot = { L, R, Tp, B, pw: w - L - R, ph: h - Tp - B };
    const { pw, ph } = this.plot;
    g.font = '10px system-ui, sans-serif';
    g.fillStyle = '#f7f9fb';
    g.fillRect(L, Tp, pw, ph);
    g.strokeStyle = '#dde3ea';
    g.fillStyle = '#5b6b7c';
    g.lineWidth = 1;
    const step = Math.max(1, Math.ceil((hi - lo) / 4));
    g.textAlign = 'right';
    g.textBaseline = 'middle';
    for (let d = hi; d >= lo; d -= step) {
      const y = this.y(Math.pow(10, d));
      g.beginPath(); g.moveTo(L, y + 0.5); g.lineTo(L + pw, y + 0.5); g.stroke();
      g.fillText('1e' + d, L - 3, y);
    }
    g.textAlign = 'center';
    g.textBaseline = 'top';
    const t0 = T[0], t1 = T[N - 1];
    for (let i = 0; i <= 4; i++) {
      const t = t0 + (t1 - t0) * i / 4;
      g.fillText(String(Number(t.toFixed(2))) + (i === 4 ? ' s' : ''), Math.min(L + pw - 8, Math.max(L + 8, this.xt(t))), Tp + ph + 2);
    }
    if (bad) {
      g.fillStyle = '#d62728';
      for (let k = 0; k < N; k++) if (bad[k]) g.fillRect(this.x(k) - 0.5, Tp + ph - 4, 1.5, 4);
    }
    g.strokeStyle = solvers.length ? solvers[current].color : '#1f77b4';
    g.lineWidth = 1.25;
    g.beginPath();
    for (let k = 0; k < values.length; k++) {
      const x = this.x(k), y = this.y(Math.abs(values[k]));
      if (k === 0) g.moveTo(x, y); else g.lineTo(x, y);
    }
    g.stroke();
    if (max === 0) {
      g.fillStyle = '#5b6b7c';
      g.textAlign = 'left';
      g.fillText('exactly 0 at every sample', L + 6, Tp + 4);
    }
  }
  /** x pixel of sample k (by its time; by its index when time does not advance). */
  x(k) {
    const t0 = T[0], t1 = T[N - 1];
    const f = t1 > t0 ? (T[k] - t0) / (t1 - t0) : (N > 1 ? k / (N - 1) : 0);
    return this.plot.L + f * this.plot.pw;
  }
  xt(t) {
    const t0 = T[0], t1 = T[N - 1];
    return this.plot.L + (t1 > t0 ? (t - t0) / (t1 - t0) : 0) * this.plot.pw;
  }
  y(a) {
    const l = a > 0 ? Math.log10(a) : this.lo;
    const f = (Math.min(this.hi, Math.max(this.lo, l)) - this.lo) / (this.hi - this.lo);
    return this.plot.Tp + (1 - f) * this.plot.ph;
  }
  draw(k) {
    const g = this.canvas.getContext('2d');
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, this.canvas.width, this.canvas.height);
    g.drawImage(this.base, 0, 0);
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    const x = this.x(k), v = Math.abs(this.values[k]);
    g.strokeStyle = '#1d2733';
    g.lineWidth = 1;
    g.beginPath(); g.moveTo(x, this.plot.Tp); g.lineTo(x, this.plot.Tp + this.plot.ph); g.stroke();
    g.fillStyle = '#1d2733';
    g.beginPath(); g.arc(x, this.y(v), 2.5, 0, 2 * Math.PI); g.fill();
    this.value.textContent = fmt(v) + ' ' + this.unit;
  }
}

// ---------------------------------------------------------------- orbit
class Orbit {
  constructor(THREE, camera, dom, onChange) {
    this.THREE = THREE;
    this.camera = camera;
    this.dom = dom;
    this.onChange = onChange;
    this.target = new THREE.Vector3();
    this.r = 1; this.az = 0; this.el = 0.3;
    let mode = null, px = 0, py = 0;
    dom.addEventListener('contextmenu', (e) => e.preventDefault());
    dom.addEventListener('pointerdown', (e) => {
      mode = e.button === 2 || e.shiftKey ? 'pan' : 'rotate';
      px = e.clientX; py = e.clientY;
      dom.setPointerCapture(e.pointerId);
    });
    dom.addEventListener('pointerup', (e) => { mode = null; dom.releasePointerCapture(e.pointerId); });
    dom.addEventListener('pointermove', (e) => {
      if (!mode) return;
      const dx = e.clientX - px, dy = e.clientY - py;
      px = e.clientX; py = e.clientY;
      if (mode === 'rotate') {
        this.az -= dx * 0.008;
        this.el = Math.max(-1.55, Math.min(1.55, this.el + dy * 0.008));
      } else {
        const s = this.r * 0.0018;
        const right = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 0);
        const up = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 1);
        this.target.addScaledVector(right, -dx * s).addScaledVector(up, dy * s);
      }
      this.update();
    });
    dom.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.r *= Math.exp(e.deltaY * 0.001);
      this.update();
    }, { passive: false });
    dom.addEventListener('dblclick', () => this.reset());
  }
  home(center, r, az, el) {
    this.saved = [center.clone(), r, az, el];
    this.reset();
  }
  reset() {
    const [c, r, az, el] = this.saved;
    this.target.copy(c); this.r = r; this.az = az; this.el = el;
    this.update();
  }
  update() {
    const { camera, target, r, az, el } = this;
    camera.position.set(
      target.x + r * Math.cos(el) * Math.cos(az),
      target.y + r * Math.cos(el) * Math.sin(az),
      target.z + r * Math.sin(el));
    camera.up.set(0, 0, 1);
    camera.lookAt(target);
    camera.near = r / 200; camera.far = r * 50;
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld();
    this.onChange();
  }
}

// ----------------------------------------------------------------- main
async function main() {
  const THREE = await loadThree();
  const view = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.prepend(renderer.domElement);
  renderer.domElement.tabIndex = 0;
  const scene = new THREE.Scene();
  scene.background = new THREE.Color('#eef1f5');
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8c9aa8, 2.0));
  const sun = new THREE.DirectionalLight(0xffffff, 2.2);
  sun.position.set(2, -1.5, 4);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);

  const render = () => renderer.render(scene, camera);
  const orbit = new Orbit(THREE, camera, renderer.domElement, render);

  const poseMatrix = (p, m = new THREE.Matrix4()) =>
    m.set(p[0], p[1], p[2], p[9], p[3], p[4], p[5], p[10], p[6], p[7], p[8], p[11], 0, 0, 0, 1);
  const material = (color, fallback) => {
    const c = color || fallback;
    return new THREE.MeshStandardMaterial({
      color: new THREE.Color(c[0], c[1], c[2]),
      opacity: c[3], transparent: c[3] < 1, metalness: 0.05, roughness: 0.65,
    });
  };
  const R = D.capsuleRadius, S = D.size;

  // Links: one group per chain link, placed at its world frame.
  const groups = [];
  // Links fixed to the base are drawn darker than the moving ones, which
  // alternate between two shades so that neighbours stay apart.
  const moving = D.links.map(() => false);
  D.links.forEach((l, i) => { if (l.parent !== null) moving[i] = moving[l.parent] || l.joint.drive !== null; });
  const BASE_COLOR = [0.42, 0.46, 0.52, 1];
  const linkColors = [[0.62, 0.72, 0.84, 1], [0.50, 0.61, 0.75, 1]];
  const jointBall = new THREE.SphereGeometry(R * 1.22, 24, 12);
  const jointMaterial = material(null, [0.30, 0.36, 0.45, 1]);
  let shade = 0;
  D.links.forEach((l, i) => {
    const g = new THREE.Group();
    g.name = l.name;
    g.matrixAutoUpdate = false;
    for (const b of l.bodies) {
      let geo;
      if (b.shape === 'box') geo = new THREE.BoxGeometry(...b.size);
      else if (b.shape === 'cylinder') geo = new THREE.CylinderGeometry(b.radius, b.radius, b.length, 32).rotateX(Math.PI / 2);
      else if (b.shape === 'sphere') geo = new THREE.SphereGeometry(b.radius, 32, 16);
      else {
        geo = new THREE.BufferGeometry();
        geo.setAttribute('position', new THREE.BufferAttribute(f32(b.vertices), 3));
        geo.computeVertexNormals();
      }
      const mat = material(b.color, [0.7, 0.74, 0.79, 1]);
      // STL winding is not reliable: draw both faces of meshes.
      if (b.shape === 'mesh') mat.side = THREE.DoubleSide;
      const mesh = new THREE.Mesh(geo, mat);
      mesh.matrixAutoUpdate = false;
      poseMatrix(b.origin, mesh.matrix);
      if (b.shape === 'mesh') mesh.matrix.multiply(new THREE.Matrix4().makeScale(...b.scale));
      if (b.source) mesh.name = b.source;
      g.add(mesh);
    }
    if (l.joint && l.joint.drive !== null) g.add(new THREE.Mesh(jointBall, jointMaterial));
    if (l.capsules.length) {
      const mat = material(null, moving[i] ? linkColors[shade++ % 2] : BASE_COLOR);
      for (const c of l.capsules) {
        const to = new THREE.Vector3(...c);
        const len = to.length();
        if (len > 1e-6) {
          const cap = new THREE.Mesh(new THREE.CapsuleGeometry(R, len, 6, 20), mat);
          cap.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), to.clone().normalize());
          cap.position.copy(to).multiplyScalar(0.5);
          g.add(cap);
        } else {
          g.add(new THREE.Mesh(new THREE.SphereGeometry(R * 1.35, 24, 12), mat));
        }
      }
    }
    scene.add(g);
    groups.push(g);
  });

  // Joint axes (an arrow along each moving joint's axis, at the joint).
  const axes = new THREE.Group();
  const axisObjects = [];
  D.links.forEach((l, i) => {
    if (!l.joint || l.joint.drive === null) return;
    const color = l.joint.motion === 'prismatic' ? 0x0b8f8f : 0xc2185b;
    const len = Math.max(3.5 * R, 0.1 * S);
    const a = new THREE.ArrowHelper(new THREE.Vector3(...l.joint.axis), new THREE.Vector3(), len, color, len * 0.3, len * 0.16);
    a.userData.link = i;
    axisObjects.push(a);
    axes.add(a);
  });
  scene.add(axes);

  // Base and tip frames: x red, y green, z blue.
  const triad = (len) => {
    const t = new THREE.Group();
    const r = Math.max(R * 0.28, len * 0.025);
    [[1, 0, 0, 0xd62728], [0, 1, 0, 0x2ca02c], [0, 0, 1, 0x1f77b4]].forEach(([x, y, z, c]) => {
      const m = new THREE.Mesh(new THREE.CylinderGeometry(r, r, len, 12), new THREE.MeshBasicMaterial({ color: c }));
      const d = new THREE.Vector3(x, y, z);
      m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d);
      m.position.copy(d).multiplyScalar(len / 2);
      t.add(m);
    });
    return t;
  };
  const frames = new THREE.Group();
  const baseTriad = triad(0.15 * S);
  const tipTriad = triad(0.1 * S);
  tipTriad.matrixAutoUpdate = false;
  frames.add(baseTriad, tipTriad);
  scene.add(frames);

  // Target path, current target, tip traces.
  const lineOf = (pts, color, opacity = 1) => {
    const geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(pts, 3));
    return new THREE.Line(geo, new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
  };
  const targetGroup = new THREE.Group();
  let targetMarker = null, targetTriad = null;
  if (run) {
    // The path as a line and a dot per sample (the dots show the sampling,
    // and stay visible where a solver's trace covers the line).
    const tp = new Float32Array(target);
    targetGroup.add(lineOf(tp, TARGET_COLOR));
    const dots = new THREE.BufferGeometry();
    dots.setAttribute('position', new THREE.BufferAttribute(tp, 3));
    targetGroup.add(new THREE.Points(dots, new THREE.PointsMaterial({ color: TARGET_COLOR, size: N > 2000 ? 2 : 4, sizeAttenuation: false })));
    // The current target: an orange wire ball around where the tip should be.
    targetMarker = new THREE.Mesh(new THREE.SphereGeometry(R * 1.6, 16, 8), new THREE.MeshBasicMaterial({ color: TARGET_COLOR, wireframe: true }));
    targetGroup.add(targetMarker);
    if (run.targetQuat) {
      targetTriad = triad(0.08 * S);
      targetGroup.add(targetTriad);
    }
    scene.add(targetGroup);
  }
  const traces = new THREE.Group();
  const tipIndex = D.tipIndex;
  const saved = current;
  solvers.forEach((s, i) => {
    current = i;
    const pts = new Float32Array(3 * N);
    for (let k = 0; k < N; k++) {
      const W = fk(qAt(k));
      pts.set([W[tipIndex][9], W[tipIndex][10], W[tipIndex][11]], 3 * k);
    }
    s.trace = lineOf(pts, s.color, 0.9);
    s.tracePoints = pts;
    traces.add(s.trace);
  });
  current = saved;
  scene.add(traces);

  // Ground grid and camera framing from the home posture, target and traces.
  const box = new THREE.Box3();
  for (const W of [fk(D.home), fk(qAt(0))]) for (const w of W) box.expandByPoint(new THREE.Vector3(w[9], w[10], w[11]));
  if (run) for (let k = 0; k < N; k++) box.expandByPoint(new THREE.Vector3(target[3 * k], target[3 * k + 1], target[3 * k + 2]));
  for (const s of solvers) box.expandByObject(s.trace);
  box.expandByScalar(2.5 * R); // the bodies around the link origins
  const center = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, S / 2, 0.05);
  const span = Math.pow(10, Math.ceil(Math.log10(radius * 3)));
  const cell = span / 20;
  const gridSize = Math.ceil((radius * 3) / cell) * cell;
  const grid = new THREE.GridHelper(gridSize, Math.round(gridSize / cell), 0xaab4bf, 0xd0d7de);
  grid.rotateX(Math.PI / 2);
  grid.position.set(Math.round(center.x / cell) * cell, Math.round(center.y / cell) * cell, Math.min(0, box.min.z));
  scene.add(grid);
  // A three-quarter view from the front right, a little from above, at the
  // distance where every corner of the bounding box is inside the view.
  // The three-quarter view already sees vertical paths (frontal, sagittal)
  // at about 45°; a path in a horizontal plane would be edge-on, so the view
  // rises with the vertical part of the path's normal (Newell's normal of the
  // closed polygon).
  const AZ = -0.85;
  let EL = 0.32;
  if (run && N > 2) {
    const n = [0, 0, 0];
    for (let k = 0; k < N; k++) {
      const a = 3 * k, b = 3 * ((k + 1) % N);
      n[0] += (target[a + 1] - target[b + 1]) * (target[a + 2] + target[b + 2]);
      n[1] += (target[a + 2] - target[b + 2]) * (target[a] + target[b]);
      n[2] += (target[a] - target[b]) * (target[a + 1] + target[b + 1]);
    }
    const len = Math.hypot(...n);
    const ext = box.getSize(new THREE.Vector3()).length();
    if (len > 1e-9 * ext * ext) EL += 0.6 * Math.abs(n[2]) / len;
  }
  const fit = () => {
    const fwd = new THREE.Vector3(Math.cos(EL) * Math.cos(AZ), Math.cos(EL) * Math.sin(AZ), Math.sin(EL));
    const right = new THREE.Vector3(-Math.sin(AZ), Math.cos(AZ), 0);
    const up = new THREE.Vector3().crossVectors(fwd, right);
    const tv = Math.tan((camera.fov * Math.PI) / 360), th = tv * camera.aspect;
    let d = 0;
    for (let i = 0; i < 8; i++) {
      const c = new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z).sub(center);
      const f = c.dot(fwd);
      d = Math.max(d, f + Math.abs(c.dot(up)) / tv, f + Math.abs(c.dot(right)) / th);
    }
    return Math.max(d * 1.08, 4 * R);
  };
  let framed = false;
  const resize = () => {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    if (!framed) { orbit.home(center, fit(), AZ, EL); framed = true; }
    render();
  };

  // ------------------------------------------------------------- panel
  const panel = document.getElementById('panel');
  const movable = D.joints.length;
  panel.append(
    el('h1', {}, D.name),
    el('div', { class: 'sub' }, `${D.base} → ${D.tip} · ${D.links.length} links · ${movable} moving joints` +
      (D.constraints.length ? ` · ${D.constraints.length} constraints` : '')),
  );
  if (run) panel.append(el('div', { class: 'sub' }, `run ${run.label} · ${N} samples`));

  let slider = null, nowText = null, playButton = null;
  const solverRows = [];
  const charts = [];
  if (run) {
    panel.append(el('h2', {}, 'Solver'));
    const list = el('div', { class: 'solvers' });
    solvers.forEach((s, i) => {
      const st = el('span', { class: 'st' });
      const input = el('input', { type: 'radio', name: 'solver', value: s.name });
      input.addEventListener('change', () => select(i));
      const row = el('label', {}, input, el('i', { style: `background:${s.color}` }), s.name, st);
      solverRows.push({ row, input, st });
      list.append(row);
    });
    panel.append(list);

    panel.append(el('h2', {}, 'Time'));
    playButton = el('button', { type: 'button' }, '▶ Play');
    const speed = el('select', { title: 'playback speed' });
    for (const v of [0.1, 0.25, 0.5, 1, 2, 4, 10]) speed.append(el('option', { value: String(v) }, `${v}×`));
    speed.value = '1';
    speed.addEventListener('change', () => { playSpeed = Number(speed.value); });
    slider = el('input', { type: 'range', min: '0', max: String(N - 1), step: '1', value: '0', 'aria-label': 'time' });
    slider.addEventListener('input', () => { stop(); seek(Number(slider.value)); });
    playButton.addEventListener('click', () => (playing ? stop() : play()));
    nowText = el('div', { class: 'now' });
    panel.append(el('div', { class: 'row' }, playButton, el('span', {}, 'speed'), speed), el('div', { class: 'row' }, slider), nowText);

    panel.append(el('h2', {}, 'Errors of the selected solver'));
    const chartBox = el('div');
    panel.append(chartBox);
    D.constraints.forEach((c, i) => charts.push({ chart: new Chart(chartBox, `|${c.name}|`, c.unit === 'deg' ? '°' : 'm'), series: (s) => s.errors[i] }));
    charts.push({ chart: new Chart(chartBox, 'task error |tip − target|', 'mm'), series: (s) => s.task });
    if (run.targetQuat) charts.push({ chart: new Chart(chartBox, 'orientation error', '°'), series: (s) => s.orientation });
    panel.append(el('div', { class: 'sub' }, solvers.some((x) => x.status)
      ? 'log scale; red ticks: samples whose solve did not converge' : 'log scale'));
  }

  panel.append(el('h2', {}, 'Show'));
  const toggles = el('div', { class: 'toggles' });
  const toggle = (label, obj, on) => {
    const input = el('input', { type: 'checkbox' });
    input.checked = on;
    obj.visible = on;
    input.addEventListener('change', () => { obj.visible = input.checked; render(); });
    toggles.append(el('label', {}, input, label));
  };
  const robot = { set visible(v) { for (const g of groups) g.visible = v; }, get visible() { return groups[0].visible; } };
  toggle('robot', robot, true);
  toggle('joint axes', axes, true);
  toggle('base & tip frames', frames, true);
  if (run) {
    toggle('tip traces', traces, true);
    toggle('target path', targetGroup, true);
  }
  toggle('ground grid', grid, true);
  panel.append(toggles);

  panel.append(el('h2', {}, run ? 'Joints at this sample' : 'Joints at home'));
  const jointCells = D.joints.map((j) => {
    const td = el('td');
    return { j, td, tr: el('tr', {}, el('td', {}, j.name), td) };
  });
  panel.append(el('table', { class: 'joints' }, ...jointCells.map((c) => c.tr)));

  // Legend over the 3-D view.
  const legend = document.getElementById('legend');
  if (run) {
    const items = el('div', { class: 'items' }, el('span', {}, el('i', { style: `background:${TARGET_COLOR}` }), 'target'), el('span', { class: 'hint' }, 'tip traces:'));
    for (const s of solvers) items.append(el('span', {}, el('i', { style: `background:${s.color}` }), s.name));
    legend.append(items);
  }
  legend.append(el('div', { class: 'hint' }, 'drag: rotate · right-drag or shift: pan · wheel: zoom · double-click: reset'));

  // ---------------------------------------------------------- state
  let W = fk(qAt(0));
  const m4 = new THREE.Matrix4();
  function place(k) {
    W = fk(qAt(k));
    groups.forEach((g, i) => {
      poseMatrix(W[i], g.matrix);
      g.matrixWorldNeedsUpdate = true;
    });
    for (const a of axisObjects) {
      const w = W[a.userData.link];
      a.position.set(w[9], w[10], w[11]);
      a.quaternion.setFromRotationMatrix(poseMatrix(w, m4));
    }
    poseMatrix(W[tipIndex], tipTriad.matrix);
    tipTriad.matrixWorldNeedsUpdate = true;
    if (run) {
      targetMarker.position.set(target[3 * k], target[3 * k + 1], target[3 * k + 2]);
      if (targetTriad) {
        const tq = f64cache || (f64cache = f64(run.targetQuat));
        targetTriad.position.copy(targetMarker.position);
        targetTriad.quaternion.set(tq[4 * k + 1], tq[4 * k + 2], tq[4 * k + 3], tq[4 * k]).normalize();
      }
    }
  }
  let f64cache = null;

  function seek(k) {
    k = Math.max(0, Math.min(N - 1, Math.round(Number(k)) || 0));
    api.sample = k;
    place(k);
    const values = jointValues(qAt(k));
    const joints = {};
    D.joints.forEach((j, i) => { joints[j.name] = values[i]; });
    api.joints = joints;
    jointCells.forEach((c, i) => { c.td.textContent = jointText(c.j, values[i]); });
    if (run) {
      slider.value = String(k);
      nowText.textContent = `t = ${T[k].toFixed(3)} s · sample ${k + 1} / ${N}`;
      solverRows.forEach((r, i) => {
        const x = statusAt(solvers[i], k);
        r.st.textContent = x || '';
        r.st.className = 'st' + (x && x !== 'converged' ? ' status-bad' : '');
      });
      for (const c of charts) c.chart.draw(k);
    }
    render();
  }

  function select(i) {
    current = i;
    api.solver = solvers[i].name;
    solverRows.forEach((r, j) => { r.row.classList.toggle('sel', j === i); r.input.checked = j === i; });
    for (const s of solvers) {
      s.trace.material.opacity = s === solvers[i] ? 1 : 0.35;
      s.trace.material.transparent = true;
    }
    const s = solvers[i];
    const bad = s.status ? Array.from(s.status.codes, (c) => s.status.names[c] !== 'converged') : null;
    for (const c of charts) c.chart.set(c.series(s), bad);
    seek(api.sample);
  }

  // Playback in the run's own time (speed x).
  let playing = false, playSpeed = 1, simT = 0, last = 0;
  function frame(now) {
    if (!playing) return;
    simT += ((now - last) / 1000) * playSpeed;
    last = now;
    let k = api.sample;
    while (k + 1 < N && T[k + 1] <= simT) k++;
    if (k !== api.sample) seek(k);
    if (k >= N - 1) stop();
    else requestAnimationFrame(frame);
  }
  function play() {
    if (N < 2) return;
    if (api.sample >= N - 1) seek(0);
    playing = true;
    playButton.textContent = '⏸ Pause';
    simT = T[api.sample];
    last = performance.now();
    requestAnimationFrame(frame);
  }
  function stop() {
    playing = false;
    if (playButton) playButton.textContent = '▶ Play';
  }

  api.links = groups.length;
  api.linkNames = D.links.map((l) => l.name);
  api.samples = N;
  api.solvers = solvers.map((s) => s.name);
  api.seek = seek;
  api.selectSolver = (name) => {
    const i = solvers.findIndex((s) => s.name === name);
    if (i < 0) throw new Error(`no solver '${name}'`);
    select(i);
  };
  api.linkFrames = () => W.map((w) => w.slice());
  api.tip = () => W[tipIndex].slice();
  // The errors the charts show at the current sample (selected solver).
  api.errors = () => {
    if (!solvers.length) return null;
    const s = solvers[current], k = api.sample, out = { task: s.task[k] };
    D.constraints.forEach((c, i) => { out[c.name] = s.errors[i][k]; });
    if (s.orientation) out.orientation = s.orientation[k];
    out.charts = charts.map((c) => c.chart.value.textContent);
    return out;
  };
  api.playing = () => playing;
  // The 3-D canvas alone (no overlays), rendered now: for pixel tests.
  api.canvasPNG = () => { render(); return renderer.domElement.toDataURL('image/png'); };
  api.tipTrace = (name) => Array.from(solvers.find((s) => s.name === name).tracePoints);

  new ResizeObserver(() => {
    resize();
    if (run) { for (const c of charts) c.chart.set(c.series(solvers[current]), c.chart.bad); seek(api.sample); }
  }).observe(view);
  resize();
  if (run) select(0); else seek(0);
  message.textContent = '';
  api.loadMs = performance.now();
  api.ready = true;
}

main().catch(fail);
