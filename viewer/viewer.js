// PSP's browser viewer (docs/viewer.md): results served by `psp view` as animated glb bodies with
// per-frame extras (contacts, ground reaction forces, error against a ground truth), played on a
// common timeline; or a live stream from `psp live --ws PORT`. window.pspViewer is what the
// browser test drives.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import uPlot from './vendor/uplot/uPlot.esm.js';

const palette = [0xd9825b, 0x5b9bd9, 0x7cc46a, 0xc46ab8, 0xd9c35b, 0x6ac4c0];
const gtColor = 0x9aa3ad;
// one colour per method whatever the order of the files (README: PSP green, PNP blue)
const methodColors = [[/pnp[_+]r/i, 0xc46ab8], [/psp/i, 0x7cc46a], [/pnp/i, 0x5b9bd9], [/pip/i, 0xd9825b]];
function colorOf(meta, index) {
  if (meta.is_gt) return gtColor;
  for (const [re, c] of methodColors) if (re.test(meta.name)) return c;
  return palette[(index + 4) % palette.length];  // other results: colours no method uses
}
const $ = (id) => document.getElementById(id);
const follow = { prev: null };  // the results' mean pelvis position the camera last followed

const state = { results: [], time: 0, duration: 0, fps: 60, playing: false, speed: 1, layout: 'side', ready: false,
                live: null, liveFrames: 0, error: null };
window.pspViewer = {
  get ready() { return state.ready; }, get time() { return state.time; }, get playing() { return state.playing; },
  get results() { return state.results.map((r) => ({ name: r.meta.name, x: r.root.position.x, frames: r.meta.frames, color: r.color })); },
  get liveFrames() { return state.liveFrames; }, get error() { return state.error; },
  frame: () => Math.round(state.time * state.fps), play: () => setPlaying(true), pause: () => setPlaying(false),
  setTime: (t) => setTime(t),
  debug: () => ({ cam: camera.position.toArray(), target: controls.target.toArray(), pelvis: state.results.map((r) => r.pelvis && r.pelvis.getWorldPosition(new THREE.Vector3()).toArray()) }), setLayout: (l) => { $('layout').value = l; setLayout(l); },
};

// scene
const stage = $('stage');
let renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
} catch (e) {  // no WebGL: say so instead of a blank page
  state.error = 'WebGL is not available';
  stage.innerHTML = '<p class="fatal">This browser cannot draw 3D (WebGL is off or unsupported). ' +
    'Enable hardware acceleration or WebGL, or try another browser; <code>psp export</code> writes glb files other tools show.</p>';
  $('status').textContent = 'no WebGL';
  throw e;
}
renderer.setPixelRatio(window.devicePixelRatio);
stage.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x2a2e34);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
camera.position.set(0, 1.3, 4.5);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0.8, 0);
scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(2, 5, 4);
scene.add(sun);
const grid = new THREE.GridHelper(20, 40, 0x88909a, 0x4a5058);
scene.add(grid);

function resize() {
  const w = stage.clientWidth, h = stage.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  if (state.results.length) frameCamera();
}
new ResizeObserver(resize).observe(stage);  // the chart's arrival changes the stage's size too

// one result: its glb body, a mixer, contact markers and force arrows at the feet
function addResult(meta, gltf, index) {
  const root = new THREE.Group();
  root.add(gltf.scene);
  scene.add(root);
  const color = colorOf(meta, index);
  gltf.scene.traverse((o) => {
    if (o.isMesh) {
      o.material = new THREE.MeshStandardMaterial({ color, roughness: 0.75, metalness: 0, transparent: true, opacity: 1 });
      o.frustumCulled = false;
    }
  });
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clip = gltf.animations[0];
  if (clip) mixer.clipAction(clip).play();
  const feet = ['L_Ankle', 'R_Ankle'].map((n) => gltf.scene.getObjectByName(n));
  const markers = feet.map(() => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(0.035, 12, 8), new THREE.MeshBasicMaterial({ color: 0x33ff66 }));
    m.visible = false;
    scene.add(m);
    return m;
  });
  const arrows = feet.map(() => {
    const a = new THREE.ArrowHelper(new THREE.Vector3(0, 1, 0), new THREE.Vector3(), 0.1, 0xffd23f, 0.06, 0.04);
    a.visible = false;
    scene.add(a);
    return a;
  });
  const pelvis = gltf.scene.getObjectByName('Pelvis');
  const start = pelvis ? pelvis.position.clone() : new THREE.Vector3();  // frame 0's root
  gltf.scene.position.set(-start.x, 0, -start.z);  // every result starts at the origin
  // arrows in body weights: the median total vertical force of the frames with support ~ m g
  const totals = (meta.grf || []).map((f) => f[0][1] + f[1][1]).filter((y) => y > 1).sort((x, y) => x - y);
  const weight = totals.length ? totals[Math.floor(totals.length / 2)] : 400;
  const r = { meta, gltf, root, mixer, clip, feet, markers, arrows, color, pelvis, metresPerNewton: 0.5 / weight };
  state.results.push(r);
  return r;
}

// frame the results: all of them across, their full height (called on load, layout, resize)
function frameCamera() {
  const h = Math.max(1.0, ...state.results.map((r) => r.meta.height || 1.7));
  const n = state.layout === 'side' ? state.results.length : 1;
  const width = (n - 1) * 1.1 + 0.9;
  const visible = Math.max(1.6 * h, width / camera.aspect);
  const dist = visible / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)));
  const c = follow.prev || new THREE.Vector3();
  controls.target.set(c.x, 0.5 * h, c.z);
  camera.position.set(c.x, 0.75 * h, c.z + dist);
}

function setLayout(layout) {
  state.layout = layout;
  const n = state.results.length, spacing = 1.1;
  state.results.forEach((r, i) => {
    r.root.position.x = layout === 'side' ? (i - (n - 1) / 2) * spacing : 0;
    r.gltf.scene.traverse((o) => {
      if (o.isMesh) o.material.opacity = layout === 'overlay' && !r.meta.is_gt ? 0.55 : 1;
    });
  });
  frameCamera();
}

const tmp = new THREE.Vector3();
function updateExtras(r, frame) {
  for (let k = 0; k < 2; ++k) {
    if (!r.feet[k]) continue;
    r.feet[k].getWorldPosition(tmp);
    const c = r.meta.contact && r.meta.contact[frame];
    r.markers[k].visible = !!c && c[k] > 0.5;
    r.markers[k].position.copy(tmp);
    const f = r.meta.grf && r.meta.grf[frame] && r.meta.grf[frame][k];
    const mag = f ? Math.hypot(f[0], f[1], f[2]) : 0;
    r.arrows[k].visible = mag > 1;
    if (mag > 1) {
      r.arrows[k].position.copy(tmp);
      r.arrows[k].setDirection(new THREE.Vector3(f[0], f[1], f[2]).normalize());
      r.arrows[k].setLength(Math.min(1.5, mag * r.metresPerNewton), 0.06, 0.04);  // body weight = 0.5 m
    }
  }
}

function setTime(t) {
  state.time = Math.max(0, Math.min(t, state.duration));
  const frame = Math.round(state.time * state.fps);
  for (const r of state.results) {
    r.mixer.setTime(Math.min(state.time, r.clip ? r.clip.duration : 0));
    r.gltf.scene.updateMatrixWorld(true);
    updateExtras(r, Math.min(frame, (r.meta.frames || 1) - 1));
  }
  $('timeline').value = frame;
  $('frame').textContent = `${frame} / ${Math.round(state.duration * state.fps)}`;
  if (state.chart) state.chart.redraw(false, false);
}

function setPlaying(p) {
  state.playing = p;
  $('play').innerHTML = p ? '&#10074;&#10074;' : '&#9654;';
}

function errorChart() {
  const withErr = state.results.filter((r) => r.meta.error_cm);
  if (!withErr.length) return;
  const n = Math.max(...withErr.map((r) => r.meta.error_cm.length));
  const xs = Array.from({ length: n }, (_, i) => i / state.fps);
  const data = [xs, ...withErr.map((r) => xs.map((_, i) => r.meta.error_cm[i] ?? null))];
  const series = [{ label: 's' }, ...withErr.map((r) => ({ label: `${r.meta.name} joint error (cm)`,
    stroke: '#' + r.color.toString(16).padStart(6, '0'), width: 1.5 }))];
  const cursorLine = (u) => {
    const x = u.valToPos(state.time, 'x', true);
    u.ctx.save();
    u.ctx.strokeStyle = '#d33';
    u.ctx.beginPath();
    u.ctx.moveTo(x, u.bbox.top);
    u.ctx.lineTo(x, u.bbox.top + u.bbox.height);
    u.ctx.stroke();
    u.ctx.restore();
  };
  state.chart = new uPlot({ width: stage.clientWidth, height: 160, series, scales: { x: { time: false } },
                            hooks: { draw: [cursorLine] } }, data, $('chart'));
}

async function loadResults() {
  const list = await (await fetch('/api/results')).json();
  const loader = new GLTFLoader();
  for (const [i, meta] of list.entries()) {
    $('status').textContent = `loading ${i + 1} of ${list.length}: ${meta.name}…`;
    const buf = await (await fetch(meta.url)).arrayBuffer();
    const gltf = await new Promise((ok, fail) => loader.parse(buf, '', ok, fail));
    addResult(meta, gltf, i);
  }
  $('status').textContent = '';  // loaded
  state.duration = Math.max(0, ...state.results.map((r) => (r.clip ? r.clip.duration : 0)));
  state.fps = list.length && list[0].fps ? list[0].fps : 60;
  $('timeline').max = Math.round(state.duration * state.fps);
  $('legend').innerHTML = state.results.map((r) => `<span><i style="background:#${r.color.toString(16).padStart(6, '0')}"></i>` +
    `${r.meta.name}${r.meta.is_gt ? ' (ground truth)' : ''}</span>`).join('');
  setLayout(state.layout);
  errorChart();
  resize();
  setTime(0);
}

// live: psp live --ws PORT sends a skeleton, then frames of 24 local rotations and the root
function connectLive(url) {
  const ws = new WebSocket(url);
  const joints = [];
  const figure = new THREE.Group();
  scene.add(figure);
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.type === 'skeleton') {  // again when psp live switches to the estimated body
      figure.clear();
      joints.length = 0;
      const mat = new THREE.MeshStandardMaterial({ color: palette[0] });
      msg.offsets.forEach((o, j) => {
        const node = new THREE.Group();
        node.position.set(o[0], o[1], o[2]);
        joints.push(node);
        (j === 0 ? figure : joints[msg.parents[j]]).add(node);
        if (j > 0) {  // a box from the parent to this joint
          const len = Math.hypot(o[0], o[1], o[2]);
          const box = new THREE.Mesh(new THREE.BoxGeometry(0.05, 0.05, len), mat);
          box.position.set(o[0] / 2, o[1] / 2, o[2] / 2);
          box.lookAt(new THREE.Vector3(o[0], o[1], o[2]));
          joints[msg.parents[j]].add(box);
        }
      });
      state.liveRoot = joints[0];
    } else if (msg.type === 'frame' && joints.length) {
      for (let j = 0; j < joints.length; ++j) joints[j].quaternion.set(msg.q[4 * j + 1], msg.q[4 * j + 2], msg.q[4 * j + 3], msg.q[4 * j]);
      joints[0].position.set(msg.root[0], msg.root[1], msg.root[2]);
      ++state.liveFrames;
      $('status').textContent = `live: frame ${msg.i}` + (msg.flags.some((f) => f === 2) ? ' (a sensor is lost)' : '');
    }
  };
  ws.onclose = () => { $('status').textContent = 'live: disconnected'; };
  state.live = ws;
}

// controls
$('play').onclick = () => setPlaying(!state.playing);
$('back').onclick = () => { setPlaying(false); setTime(state.time - 1 / state.fps); };
$('fwd').onclick = () => { setPlaying(false); setTime(state.time + 1 / state.fps); };
$('timeline').oninput = (e) => { setPlaying(false); setTime(Number(e.target.value) / state.fps); };
$('speed').onchange = (e) => { state.speed = Number(e.target.value); };
$('layout').onchange = (e) => setLayout(e.target.value);
window.addEventListener('keydown', (e) => { if (e.code === 'Space') { setPlaying(!state.playing); e.preventDefault(); } });

// the camera follows the results' mean pelvis (walks leave the view otherwise)
function followCamera() {
  const ps = state.results.filter((r) => r.pelvis).map((r) => r.pelvis.getWorldPosition(new THREE.Vector3()));
  if (state.liveRoot) ps.push(state.liveRoot.getWorldPosition(new THREE.Vector3()));
  if (!ps.length) return;
  const c = ps.reduce((a, p) => a.add(p), new THREE.Vector3()).multiplyScalar(1 / ps.length);
  c.y = 0;
  if (follow.prev) {
    const d = c.clone().sub(follow.prev);
    camera.position.add(d);
    controls.target.add(d);
  }
  follow.prev = c;
}

let last = performance.now();
function tick(now) {
  const dt = (now - last) / 1000;
  last = now;
  if (state.playing && state.duration > 0) setTime(state.time + dt * state.speed > state.duration ? 0 : state.time + dt * state.speed);
  followCamera();
  controls.update();
  renderer.render(scene, camera);
  requestAnimationFrame(tick);
}

(async () => {
  resize();
  try {
    const config = await (await fetch('/api/config')).json();
    const liveParam = new URLSearchParams(location.search).get('live');
    await loadResults();
    if (liveParam || config.live) connectLive(liveParam || config.live);
    $('status').textContent ||= `${state.results.length} result(s), ${state.duration.toFixed(1)} s`;
  } catch (e) {
    state.error = String(e);
    $('status').textContent = 'error: ' + e;
  }
  state.ready = true;
  requestAnimationFrame(tick);
})();
