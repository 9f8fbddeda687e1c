// The studio page: panels A/B (3D reference and reconstruction), C (joints), D (one DOF's plot and word).
// The server keeps the state (shared by every tab); this page renders it and sends edits.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { buildCharacter, skeletonGeometry } from './character.js';
import { createPlot } from './plot.js';

const $ = id => document.getElementById(id);
const S = { motion: null, state: null, dof: null, detail: null, t: 0, playing: true, revision: -1, wordTimer: null,
            busy: 0 };
window.studio = S;   // for the end-to-end test and for poking around in the console

// The launch token comes in the address's fragment (#token=…), which the browser never sends to a server. It
// is kept in sessionStorage (this origin and this tab only: no cookie, which every other server on 127.0.0.1
// would receive), dropped from the address bar at once, and sent in a header on every API call.
const TOKEN_KEY = 'snnctl-studio-token';
const TOKEN = (() => {
  const m = /(?:^#|&)token=([^&]*)/.exec(location.hash);
  let token = m ? decodeURIComponent(m[1]) : null;
  if (m) history.replaceState(null, '', location.pathname + location.search);
  try {
    if (token) sessionStorage.setItem(TOKEN_KEY, token); else token = sessionStorage.getItem(TOKEN_KEY);
  } catch (e) { /* storage switched off: the token lives as long as this page */ }
  return token;
})();
const authHeaders = () => (TOKEN ? { 'X-Snnctl-Token': TOKEN } : {});

async function failure(r) {
  const data = r.headers.get('content-type')?.includes('json') ? await r.json() : await r.text();
  const e = new Error(data.detail || String(data)); e.status = r.status; e.data = data;
  if (r.status === 403 && /needs its token/.test(e.message)) {
    e.message = 'this page has no valid token: open the address snnctl studio printed (http://…/#token=…)';
  }
  return e;
}

async function api(method, url, body) {
  const opts = { method, headers: authHeaders() };
  if (body !== undefined) { opts.headers['Content-Type'] = 'application/json'; opts.body = JSON.stringify(body); }
  const r = await fetch(url, opts);
  if (!r.ok) throw await failure(r);
  return r.headers.get('content-type')?.includes('json') ? r.json() : r.text();
}

// A download through fetch (so it carries the token header) handed to the browser as a Blob: no token in a URL.
function filenameOf(disposition, fallback) {
  const star = /filename\*=UTF-8''([^;]+)/i.exec(disposition || '');
  if (star) { try { return decodeURIComponent(star[1]); } catch (e) { /* fall through */ } }
  const plain = /filename="([^"]*)"/i.exec(disposition || '');
  return plain ? plain[1] : fallback;
}
async function download(url, fallback) {
  const r = await fetch(url, { headers: authHeaders() });
  if (!r.ok) throw await failure(r);
  const name = filenameOf(r.headers.get('content-disposition'), fallback);
  const a = document.createElement('a');
  a.href = URL.createObjectURL(await r.blob()); a.download = name;
  document.body.appendChild(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
  return name;
}
function status(msg, bad = false) { const s = $('status'); s.textContent = msg; s.classList.toggle('bad', bad); }

// ---------------------------------------------------------------------------------------------- 3D
const viewport = $('viewport');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.shadowMap.enabled = true;
viewport.prepend(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1a1e25);
scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x2a2520, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(3, 6, 4); sun.castShadow = true; sun.shadow.mapSize.set(1024, 1024);
Object.assign(sun.shadow.camera, { left: -4, right: 4, top: 4, bottom: -4 });
scene.add(sun, sun.target);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
const controls = new OrbitControls(camera, renderer.domElement);
let chars = null, groundY = 0, lateral = 'z', prevCenter = null;

function resize() {
  S.invalidate?.();
  const w = viewport.clientWidth, h = viewport.clientHeight;
  renderer.setSize(w, h, false); camera.aspect = w / Math.max(h, 1); camera.updateProjectionMatrix();
  if (!userMoved) aim();
}
new ResizeObserver(resize).observe(viewport);

function buildScene(motion) {
  const geo = skeletonGeometry(motion);
  lateral = geo.lateral;
  const ref = buildCharacter(motion, { color: 0x7fa8e8 });
  const rec = buildCharacter(motion, { color: 0x6fd49a });
  scene.add(ref.group, rec.group);
  chars = { ref, rec };
  S.chars = chars; S.camera = camera; S.renderer = renderer; S.scene = scene;
  // ground: the lowest point of the reference over the clip (sampled), in display units
  let minY = Infinity;
  const box = new THREE.Box3();
  for (let f = 0; f < motion.angles.length; f += Math.max(1, Math.floor(motion.angles.length / 20))) {
    ref.setPose(motion.angles[f], motion.root_positions[f]); ref.group.updateMatrixWorld(true);
    box.setFromObject(ref.figure); minY = Math.min(minY, box.min.y);
  }
  groundY = minY;
  ref.setPose(motion.angles[0], motion.root_positions[0]); rec.setPose(motion.angles[0], motion.root_positions[0]);
  const grid = new THREE.GridHelper(40, 80, 0x3a4250, 0x2a303a); grid.position.y = groundY; scene.add(grid);
  const floor = new THREE.Mesh(new THREE.PlaneGeometry(40, 40), new THREE.ShadowMaterial({ opacity: 0.35 }));
  floor.rotation.x = -Math.PI / 2; floor.position.y = groundY + 0.001; floor.receiveShadow = true; scene.add(floor);
  layout();
  frameView();
}

// Frame the figures: the box both characters fill over the clip (around the followed centre), fitted into
// the camera's view from the side, so any skeleton is whole in view (head and feet included).
let viewSide = null, userMoved = false;
function frameView() {
  const M = S.motion, n = M.angles.length, box = new THREE.Box3(), b = new THREE.Box3();
  for (let f = 0; f < n; f += Math.max(1, Math.floor(n / 30))) {
    for (const ch of [chars.ref, chars.rec]) ch.setPose(M.angles[f], M.root_positions[f]);
    const c = center();
    for (const ch of [chars.ref, chars.rec]) { b.setFromObject(ch.figure); box.union(b.translate(c.clone().negate())); }
  }
  S.viewBox = box;
  viewSide = (lateral === 'z' ? new THREE.Vector3(1.2, 0.35, 3.4) : new THREE.Vector3(3.4, 0.35, 1.2)).normalize();
  pose();
  aim();
}
function aim() {
  if (!S.viewBox || !chars) return;
  const c = center(), mid = S.viewBox.getCenter(new THREE.Vector3()), target = c.clone().add(mid);
  const fwd = viewSide.clone().negate(), right = new THREE.Vector3().crossVectors(fwd, camera.up).normalize();
  const up = new THREE.Vector3().crossVectors(right, fwd);
  const tanV = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * 0.95, tanH = tanV * camera.aspect;
  let d = 0.5;
  const { min, max } = S.viewBox;
  for (const x of [min.x, max.x]) for (const y of [min.y, max.y]) for (const z of [min.z, max.z]) {
    const p = new THREE.Vector3(x, y, z).sub(mid);
    const depth = p.dot(fwd);
    d = Math.max(d, Math.abs(p.dot(right)) / tanH - depth, Math.abs(p.dot(up)) / tanV - depth);
  }
  camera.position.copy(target).addScaledVector(viewSide, d); controls.target.copy(target); controls.update();
  prevCenter = c.clone();
}
controls.addEventListener('start', () => { userMoved = true; });
// where the figures appear on screen (normalised device coordinates of the view box), for the end-to-end test
S.viewExtent = () => {
  const c = center(), out = { minX: Infinity, maxX: -Infinity, minY: Infinity, maxY: -Infinity };
  const { min, max } = S.viewBox;
  for (const x of [min.x, max.x]) for (const y of [min.y, max.y]) for (const z of [min.z, max.z]) {
    const p = new THREE.Vector3(x, y, z).add(c).project(camera);
    out.minX = Math.min(out.minX, p.x); out.maxX = Math.max(out.maxX, p.x); out.minY = Math.min(out.minY, p.y); out.maxY = Math.max(out.maxY, p.y);
  }
  return out;
};

function layout() {
  S.invalidate?.();
  const overlay = $('overlay').checked;
  const d = overlay ? 0 : 0.55;
  chars.ref.group.position.set(0, 0, 0); chars.rec.group.position.set(0, 0, 0);
  chars.ref.group.position[lateral] = d; chars.rec.group.position[lateral] = -d;
  for (const m of new Set(chars.rec.pickables.map(p => p.material))) { m.transparent = overlay; m.opacity = overlay ? 0.6 : 1; }
}

const tmpA = new THREE.Vector3(), tmpB = new THREE.Vector3();
function center() {
  chars.ref.group.updateMatrixWorld(true); chars.rec.group.updateMatrixWorld(true);
  return chars.ref.rootWorld(tmpA).add(chars.rec.rootWorld(tmpB)).multiplyScalar(0.5).setY(groundY + 0.9);
}

function frameAt(t) {   // linear interpolation between frames
  const ts = S.motion.times, n = ts.length;
  if (t <= ts[0]) return [0, 0, 0]; if (t >= ts[n - 1]) return [n - 1, n - 1, 0];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; (ts[m] <= t ? (lo = m) : (hi = m)); }
  return [lo, hi, (t - ts[lo]) / (ts[hi] - ts[lo])];
}
const mix = (a, b, u) => a.map((x, i) => x + u * (b[i] - x));

function pose() {
  const [a, b, u] = frameAt(S.t);
  const M = S.motion, rec = S.state.angles, root = mix(M.root_positions[a], M.root_positions[b], u);
  chars.ref.setPose(mix(M.angles[a], M.angles[b], u), root);
  chars.rec.setPose(mix(rec[a], rec[b], u), root);
}

// A frame is drawn only while something moves (playback, the camera, an edit, a resize): a still page leaves
// the main thread free, so an edit's answer is handled and shown at once (software WebGL takes 100+ ms a frame).
let last = performance.now(), dirty = true, drawnT = null;
S.invalidate = () => { dirty = true; };
function tick(now) {
  const dt = Math.min(0.1, (now - last) / 1000); last = now;
  if (dirty || S.playing || S.t !== drawnT) {
    dirty = false;
    if (S.motion && chars) {
      const T = S.motion.duration;
      if (S.playing) {
        S.t += dt * Number($('speed').value);
        if (S.t > T) { if ($('loop').checked) S.t = S.t % Math.max(T, 1e-6); else { S.t = T; setPlaying(false); } }
      }
      $('scrubber').value = String(Math.round((S.t / (T || 1)) * 1000));
      $('time-label').textContent = `${S.t.toFixed(2)} s`;
      pose();
      const c = center();
      if (prevCenter) { const dd = c.clone().sub(prevCenter); camera.position.add(dd); controls.target.add(dd); }  // follow the walkers
      prevCenter = c.clone();
      controls.update();
      dirty = false;  // controls.update() reports its own change
      plot.setPlayhead(S.t);
    }
    renderer.render(scene, camera);
    drawnT = S.t; S.frames = (S.frames || 0) + 1;
  }
  requestAnimationFrame(tick);
}
controls.addEventListener('change', S.invalidate);

function setPlaying(on) { S.playing = on; S.invalidate(); $('play').textContent = on ? 'Pause' : 'Play'; }
$('play').onclick = () => setPlaying(!S.playing);
$('scrubber').oninput = ev => { setPlaying(false); S.t = (Number(ev.target.value) / 1000) * S.motion.duration; };
$('overlay').onchange = layout;
window.addEventListener('keydown', ev => {
  if (ev.target.tagName === 'TEXTAREA' || ev.target.tagName === 'INPUT') return;
  if (ev.code === 'Space') { ev.preventDefault(); setPlaying(!S.playing); }
  if ((ev.ctrlKey || ev.metaKey) && ev.key === 'z') { ev.preventDefault(); undo(); }
});

// click a bone to select its joint (a click, not an orbit drag)
let downAt = null;
renderer.domElement.addEventListener('pointerdown', ev => { downAt = [ev.clientX, ev.clientY]; });
renderer.domElement.addEventListener('pointerup', ev => {
  if (!downAt || Math.hypot(ev.clientX - downAt[0], ev.clientY - downAt[1]) > 4) return;
  const r = renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
  const ray = new THREE.Raycaster(); ray.setFromCamera(ndc, camera);
  const hits = ray.intersectObjects([...chars.ref.pickables, ...chars.rec.pickables], false);
  if (hits.length) selectJoint(hits[0].object.userData.joint);
});

// where a joint's bone (its last mesh) appears on screen, for the end-to-end test
S.screenPointOf = (joint, which = 'ref') => {
  const mesh = chars[which].pickables.filter(m => m.userData.joint === joint).at(-1);
  const p = mesh.getWorldPosition(new THREE.Vector3()).project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height };
};

// ---------------------------------------------------------------------------------------------- C: joints
function buildTree(motion) {
  const kids = new Map(motion.joints.map(j => [j.name, []]));
  const roots = [];
  for (const j of motion.joints) (j.parent === null ? roots : kids.get(j.parent)).push(j);
  const item = j => {
    const li = document.createElement('li');
    const span = document.createElement('span');
    span.className = 'joint' + (j.dofs.length ? '' : ' nodof');
    span.textContent = j.name; span.dataset.joint = j.name; span.title = j.dofs.length ? `${j.name}: ${j.dofs.join(', ')}` : j.name;
    if (j.dofs.length) span.onclick = () => selectJoint(j.name);
    li.appendChild(span);
    const ch = kids.get(j.name).filter(c => !c.end_site);
    if (ch.length) { const ul = document.createElement('ul'); ch.forEach(c => ul.appendChild(item(c))); li.appendChild(ul); }
    return li;
  };
  const tree = $('joint-tree'); tree.innerHTML = '';
  roots.forEach(r => tree.appendChild(item(r)));
  $('joint-filter').oninput = ev => {
    const q = ev.target.value.toLowerCase();
    tree.querySelectorAll('.joint').forEach(s => { s.style.opacity = !q || s.dataset.joint.toLowerCase().includes(q) ? 1 : 0.3; });
  };
}

function markTree() {
  const fitted = new Set(S.state.fitted.map(d => d.split('.')[0]));
  const sel = S.dof && S.dof.split('.')[0];
  document.querySelectorAll('#joint-tree .joint').forEach(s => {
    s.classList.toggle('fitted', fitted.has(s.dataset.joint));
    s.classList.toggle('selected', s.dataset.joint === sel);
  });
}

function selectJoint(name) {
  const j = S.motion.joints.find(x => x.name === name);
  if (!j || !j.dofs.length) return;
  selectDof(j.dofs[0]);
}

async function selectDof(dof) {
  S.dof = dof;
  const joint = dof.split('.')[0];
  chars.ref.highlight(joint); chars.rec.highlight(joint); S.invalidate();
  const j = S.motion.joints.find(x => x.name === joint);
  $('dof-name').textContent = dof;
  const box = $('dof-buttons'); box.innerHTML = '';
  for (const d of j.dofs) {
    const b = document.createElement('button'); b.textContent = d.split('.')[1]; b.dataset.dof = d;
    b.className = d === dof ? 'selected' : ''; b.onclick = () => selectDof(d); box.appendChild(b);
  }
  markTree();
  showDetail(await api('GET', `/api/dofs/${encodeURIComponent(dof)}`));
  $('retrain').disabled = false;
}

// ---------------------------------------------------------------------------------------------- D: plot and word
const plot = createPlot($('plot'), { onTriggers: putTriggers });
S.plot = plot;

function showDetail(d, { keepWord = false } = {}) {
  if (d.dof !== S.dof) return;
  S.detail = d;
  plot.setData(d);
  const err = d.error === null ? '—' : d.error.toFixed(3);
  $('dof-info').textContent = `${d.trigger_times.length} triggers · ERR ${err}` +
    (d.genome ? ` · genome [${d.genome.join(',')}]` : '') + (d.stale ? ' · keys edited since the fit: Retrain refits' : '') +
    (d.seconds != null ? ` · ${(d.seconds * 1000).toFixed(0)} ms` : '');
  showMeasures(d.measures);
  if (!keepWord) { $('word').value = d.word || ''; setWordError(null); }
  $('undo').disabled = !d.can_undo;
}

// ERR and realism of the SNN next to every interpolation through the same triggers (lower is better)
function showMeasures(m) {
  const box = $('dof-measures');
  if (!box) return;
  if (!m) { box.textContent = ''; return; }
  const rows = [['err', 'ERR'], ['velocity_error', 'velocity error'], ['peak_timing_error', 'peak-speed timing'],
                ['sparc_error', 'SPARC distance']];
  const methods = ['snn', 'pchip', 'linear', 'cubic'];
  const fmt = (x) => (x === null || x === undefined ? '—' : x.toFixed(3));
  box.textContent = rows.map(([k, label]) => `${label}: ` +
    methods.map((n) => `${n === 'snn' ? 'SNN' : n} ${fmt(m[n] && m[n][k])}`).join(' · ')).join('\n');
}

async function refreshState() {
  S.state = await api('GET', '/api/state'); S.invalidate();
  S.revision = S.state.revision;
  $('undo').disabled = !S.state.can_undo;
  $('fitted-note').textContent = `${S.state.fitted.length}/${S.motion.dof_names.length} DOFs reconstructed by controllers; ` +
    'the others follow the reference';
  markTree();
}

// The keys of every DOF that has one at time `move.from` (not its first or last), moved to `move.to` where that
// keeps them in order: a pose key retimed for the whole character. The edited DOF takes its keys as dragged.
function poseMove(dof, times, values, move) {
  const edits = { [dof]: { times, values } };
  for (const s of S.state.dofs) {
    if (s.dof === dof) continue;
    const ts = s.trigger_times, k = ts.findIndex(t => Math.abs(t - move.from) < 1e-6);
    if (k <= 0 || k >= ts.length - 1 || !(ts[k - 1] < move.to && move.to < ts[k + 1])) continue;
    edits[s.dof] = { times: ts.map((t, i) => (i === k ? move.to : t)), values: s.trigger_values };
  }
  return edits;
}

const nextPaint = () => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));

// A key edit: the server re-simulates each fitted DOF's controller through its new keys (no refit) and the
// new curve and the character's new in-betweens are drawn as soon as the answer arrives. S.lastKeyMove keeps
// how long that took from the edit (performance.now()): to the answer, to the frame that shows the new curve,
// to the frame that shows character B's new pose too (ms), and the engine's own time (server_ms).
async function putTriggers(times, values, move) {
  const dof = S.dof, t0 = performance.now();
  const edits = move && move.from !== move.to && $('keys-all').checked ? poseMove(dof, times, values, move) : null;
  try {
    let d, n = 1;
    if (edits && Object.keys(edits).length > 1) {
      const r = await api('PUT', '/api/keys', { dofs: edits, show: dof });
      n = Object.keys(edits).length;
      S.state = r.state; S.revision = r.state.revision; d = r.dof;
    } else {
      d = await api('PUT', `/api/dofs/${encodeURIComponent(dof)}/triggers`, { times, values });
      if (d.theta) {  // character B follows the new reconstruction of this DOF at once
        const col = S.motion.dof_names.indexOf(dof);
        S.state.angles.forEach((row, f) => { row[col] = d.theta[f]; });
      }
      S.revision = d.revision;
    }
    const answered = performance.now();
    showDetail(d, { keepWord: true });  // the plot's canvas is drawn here and shown with the next frame...
    await nextPaint();
    const curve = performance.now();
    S.invalidate();  // ...and character B's new pose with the one after (a 3D frame can take long without a GPU)
    await nextPaint();
    S.lastKeyMove = { dof, n_dofs: n, revision: d.revision, ms: performance.now() - t0, answer_ms: answered - t0,
                      curve_ms: curve - t0, server_ms: d.seconds === null ? null : d.seconds * 1000,
                      regenerated: d.theta !== null };
    status(`${dof}: ${times.length} keys` + (n > 1 ? `, moved in ${n} DOFs` : '') +
      (d.theta ? ` · in-betweens regenerated in ${S.lastKeyMove.ms.toFixed(0)} ms` : ''));
    await refreshState();
  } catch (e) {
    status(e.message, e.status !== 409);
    if (S.dof === dof) showDetail(await api('GET', `/api/dofs/${encodeURIComponent(dof)}`));
  }
}

async function retrain() {
  const dof = S.dof;
  S.busy++; $('retrain').disabled = true; status(`retraining ${dof}…`);
  const t0 = performance.now();
  try {
    const d = await api('POST', `/api/dofs/${encodeURIComponent(dof)}/retrain`, {});
    const answered = (performance.now() - t0) / 1000;
    showDetail(d); await refreshState();
    status(`${dof} retrained: answer in ${answered.toFixed(2)} s (search ${d.seconds.toFixed(2)} s), ` +
      `ERR ${d.error?.toFixed(3)}, ${d.n_evaluated} controllers evaluated` + (d.stopped ? `, stopped: ${d.stopped}` : ''));
  } catch (e) { status(e.message, e.status !== 409); }
  finally { S.busy--; $('retrain').disabled = false; }
}
$('retrain').onclick = retrain;

function setWordError(data) {
  const box = $('word-error');
  $('word').classList.toggle('invalid', !!data);
  if (!data) { box.hidden = true; box.textContent = ''; return; }
  box.hidden = false;
  box.textContent = data.line ? `line ${data.line}, column ${data.column}: ${data.label || data.detail.split('\n')[0]}\n${data.context}`
    : data.detail;
}

$('word').addEventListener('input', () => {
  clearTimeout(S.wordTimer);
  S.wordTimer = setTimeout(async () => {
    const dof = S.dof, text = $('word').value;
    if (!dof || !text.trim()) return;
    try {
      const d = await api('PUT', `/api/dofs/${encodeURIComponent(dof)}/word`, { text });
      setWordError(null); showDetail(d, { keepWord: true }); await refreshState(); status(`${dof}: word re-simulated`);
    } catch (e) {
      if (e.status === 409) return;
      setWordError(e.data && typeof e.data === 'object' ? e.data : { detail: e.message });
    }
  }, 350);
});

async function undo() {
  try {
    const r = await api('POST', '/api/undo');
    await refreshState();
    if (r.dof !== S.dof) await selectDof(r.dof); else showDetail(await api('GET', `/api/dofs/${encodeURIComponent(r.dof)}`));
    status(`undid the last edit of ${r.dof}`);
  } catch (e) { status(e.message, e.status !== 409); }
}
$('undo').onclick = undo;

// ---------------------------------------------------------------------------------------------- sessions
async function saveAs(reason) {
  const name = window.prompt((reason ? reason + '\n\n' : '') + 'Save as (a file name next to the current controller file):',
                             `${S.motion.name}.edited.controllers.json`);
  if (!name) { status('not saved', true); return; }
  try { const r = await api('POST', '/api/session/save-as', { name }); status(`saved ${r.n_controllers} controllers to ${r.path}`); await refreshState(); }
  catch (e) {
    if (e.status === 409 && /exists/.test(e.message) && window.confirm(`${e.message}\n\nOverwrite ${name}?`)) {
      const r = await api('POST', '/api/session/save-as', { name, overwrite: true });
      status(`saved ${r.n_controllers} controllers to ${r.path}`); await refreshState();
    } else status(e.message, true);
  }
}
$('save').onclick = async () => {
  try { const r = await api('POST', '/api/session/save'); status(`saved ${r.n_controllers} controllers to ${r.path}`); }
  catch (e) { if (e.status === 409) await saveAs(e.message); else status(e.message, true); }
};
$('save-as').onclick = () => saveAs('');
for (const [id, url, fallback] of [['download', '/api/session/controllers.json', 'controllers.json'],
                                   ['export', '/api/export.bvh', 'reconstruction.bvh']]) {
  $(id).onclick = async () => {
    try { status(`downloaded ${await download(url, fallback)}`); } catch (e) { status(e.message, true); }
  };
}
$('load').onchange = async ev => {
  const file = ev.target.files[0]; if (!file) return;
  try {
    let doc;
    try { doc = JSON.parse(await file.text()); } catch (e) { throw new Error(`not JSON (${e.message})`); }
    const r = await api('POST', `/api/session/load?name=${encodeURIComponent(file.name.slice(0, 150))}`, doc);
    await refreshState(); if (S.dof) await selectDof(S.dof);
    status(`loaded ${r.n_controllers} controllers from ${file.name}`);
  } catch (e) { status(`cannot load ${file.name}: ${e.message}`, true); }
  ev.target.value = '';
};

// The engine warms up in the background at start (the simulator compiled or loaded, one search run): the
// header says so until the health check reports it ready.
function showWarm(h) {
  const note = $('engine-note');
  note.dataset.state = h.warm_state;
  note.textContent = h.warm_state === 'warming' ? 'warming up the engine…' :
    h.warm_state === 'failed' ? h.warm_note : `engine ready (${h.warm_note})`;
  note.classList.toggle('bad', h.warm_state === 'failed');
}
async function waitWarm() {
  for (;;) {
    await new Promise(r => setTimeout(r, 300));
    try { const h = await api('GET', '/api/health'); showWarm(h); if (h.warm) return; }
    catch (e) { return; }
  }
}

// ---------------------------------------------------------------------------------------------- fit every DOF
function showFitAll(p) {
  $('fit-all').textContent = p.running ? 'Cancel fit' : 'Fit all DOFs';
  $('fit-all-progress').hidden = !p.running; $('fit-all-progress').max = p.total; $('fit-all-progress').value = p.done;
  if (p.running) status(`fitting every DOF: ${p.done}/${p.total}` + (p.current ? ` · ${p.current}` : ''));
  else if (p.stopped) status(`fitted ${p.fitted.length} DOFs` + (Object.keys(p.skipped).length ? `, skipped ${Object.keys(p.skipped).length}` : '') +
    (p.stopped !== 'done' ? ` (${p.stopped})` : ''), p.stopped.startsWith('error'));
}
async function followFitAll() {
  S.busy++;
  try {
    let last = -1;
    for (;;) {
      const p = await api('GET', '/api/fit-all');
      S.fitAll = p; showFitAll(p);
      if (p.done !== last) { last = p.done; await refreshState(); if (S.dof) showDetail(await api('GET', `/api/dofs/${encodeURIComponent(S.dof)}`)); }
      if (!p.running) break;
      await new Promise(r => setTimeout(r, 400));
    }
  } finally { S.busy--; }
}
$('fit-all').onclick = async () => {
  try {
    if (S.fitAll && S.fitAll.running) { await api('POST', '/api/fit-all/cancel'); return; }
    S.fitAll = await api('POST', '/api/fit-all', {}); showFitAll(S.fitAll); followFitAll();
  }
  catch (e) { status(e.message, e.status !== 409); }
};

// other tabs may edit the same session: follow the shared revision
setInterval(async () => {
  if (S.busy || !S.motion) return;
  try {
    const { revision } = await api('GET', '/api/revision');
    if (revision !== S.revision) {
      await refreshState();
      if (S.dof) showDetail(await api('GET', `/api/dofs/${encodeURIComponent(S.dof)}`), { keepWord: document.activeElement === $('word') });
    }
  } catch (e) { /* server gone: keep the page */ }
}, 2000);

// ---------------------------------------------------------------------------------------------- start
(async function start() {
  try {
    const [health, motion] = await Promise.all([api('GET', '/api/health'), api('GET', '/api/motion')]);
    S.motion = motion;
    $('motion-name').textContent = `${motion.name} · ${motion.times.length} frames · ${motion.duration.toFixed(2)} s`;
    showWarm(health);
    if (!health.warm) waitWarm();
    await refreshState();
    if (S.state.started_from) status(`started from ${S.state.started_from.split(/[\/\\]/).pop()}: ${S.state.fitted.length} DOFs reconstructed`);
    buildTree(motion);
    buildScene(motion);
    resize();
    requestAnimationFrame(tick);
    const first = motion.dof_names.find(d => /knee/i.test(d)) || motion.dof_names[0];
    await selectDof(first);
    const fa = await api('GET', '/api/fit-all');
    if (fa.running) followFitAll();
    document.body.dataset.ready = '1';
  } catch (e) { status(`cannot start: ${e.message}`, true); }
})();
