// studio.js — Kire Studio's page. Everything is computed by the kire
// program serving it (the same library as the CLI): this page uploads,
// polls progress, asks for the motion with the current settings, and
// shows it beside the video with three.js (BVHLoader, served locally).
import * as THREE from 'three';
import { BVHLoader } from 'three/addons/BVHLoader.js';
import { loadCharacter, poseCharacter, drawCharacter } from '/static/character.js';

const $ = (id) => document.getElementById(id);
const T = {
  en: { drop: 'Drop a video here, or choose one', model: 'Pose model', cancel: 'Cancel', original: 'original',
        emphasised: 'with kire', ghost: 'as a ghost', preset: 'Preset', custom: 'custom', strength: 'Strength',
        hold: 'Holds', cartoon: 'Anticipation / follow-through', ceiling: 'Speed ceiling', step: 'Stepping',
        step1: 'every frame', step2: 'on twos', step3: 'on threes', penetration: 'keep limbs out of the body',
        dlbvh: 'Download BVH', dlvmd: 'Download VMD (MikuMikuDance)', dlsettings: 'Download settings',
        dllandmarks: 'Download landmarks (JSON)', dlstats: 'Blocks: numbers (JSON)', dlplot: 'Blocks: picture (PNG)',
        uploading: 'Uploading', queued: 'Waiting for the clip before it', tracking: 'Tracking', frames: 'frames',
        left: 's left', updated: 'updated in', cancelled: 'Cancelled.', lang: '日本語',
        timeline: 'control points before (top) and after (bottom), boundaries tall; speed before (grey) and after (orange)', limb: 'Limb', right_hand: 'right hand',
        left_hand: 'left hand', right_foot: 'right foot', left_foot: 'left foot', spacing: 'Sample spacing', still: 'Still time (s)',
        character: 'Character (glTF, VRM)' },
  ja: { drop: 'ここに動画をドロップ、または選択', model: '姿勢モデル', cancel: '中止', original: '元の動き',
        emphasised: 'キレあり', ghost: '重ねて表示', preset: 'プリセット', custom: 'カスタム', strength: '強さ',
        hold: '止め', cartoon: '予備動作・フォロースルー', ceiling: '速度の上限', step: 'コマ打ち',
        step1: '1コマ', step2: '2コマ', step3: '3コマ', penetration: '手足が体にめり込まない',
        dlbvh: 'BVHをダウンロード', dlvmd: 'VMD（MMD）をダウンロード', dlsettings: '設定をダウンロード',
        dllandmarks: 'ランドマーク（JSON）をダウンロード', dlstats: 'ブロック：数値（JSON）', dlplot: 'ブロック：図（PNG）',
        uploading: 'アップロード中', queued: '前の動画を処理中', tracking: '姿勢を推定中', frames: 'フレーム',
        left: '秒', updated: '更新', cancelled: '中止しました。', lang: 'English',
        timeline: '制御点（上：元、下：キレ）、太線は境界。速さ（灰：元、橙：キレ）', limb: '部位', right_hand: '右手', left_hand: '左手',
        right_foot: '右足', left_foot: '左足', spacing: 'サンプル間隔', still: '静止時間（秒）', character: 'キャラクター（glTF・VRM）' },
};
let lang = (localStorage.getItem('kire-lang') || navigator.language || 'en').startsWith('ja') ? 'ja' : 'en';
const t = (k) => T[lang][k] || T.en[k] || k;
function applyLang() {
  document.documentElement.lang = lang;
  for (const el of document.querySelectorAll('[data-t]')) el.textContent = t(el.dataset.t);
  $('lang').textContent = t('lang');
}
$('lang').onclick = () => { lang = lang === 'ja' ? 'en' : 'ja'; localStorage.setItem('kire-lang', lang); applyLang(); drawTimeline(); };
applyLang();

const studio = window.kireStudio = { state: 'idle', job: null, latencies: [], original: null, emphasised: null };
fetch('/api/info').then((r) => r.json()).then((i) => { $('version').textContent = 'kire ' + i.version; });

function showError(msg) { $('error').textContent = msg; $('error').hidden = !msg; }

// ---- upload and progress ----
async function upload(file) {
  showError('');
  $('work').hidden = true;
  $('progress').hidden = false;
  $('progress-text').textContent = t('uploading');
  studio.state = 'uploading';
  const r = await fetch('/api/jobs?model=' + $('model').value,
                        { method: 'POST', body: file, headers: { 'X-Kire-Name': encodeURIComponent(file.name) } });
  const j = await r.json();
  if (!r.ok) { studio.state = 'failed'; $('progress').hidden = true; showError(j.error); return; }
  studio.job = j.id;
  studio.state = 'queued';
  studio.hasVideo = !/\.(bvh|vmd)$/i.test(file.name);
  $('video').hidden = !studio.hasVideo;
  if (studio.hasVideo) $('video').src = `/api/jobs/${j.id}/video`;
  studio.clock0 = performance.now();
  poll();
}
async function poll() {
  const s = await (await fetch(`/api/jobs/${studio.job}`)).json();
  studio.state = s.state;
  if (s.state === 'queued' || s.state === 'tracking') {
    const pct = s.total ? 100 * s.frame / s.total : 0, fps = s.frame / Math.max(0.1, performance.now() / 1000 - (studio.t0 ||= performance.now() / 1000));
    $('bar').value = pct;
    $('progress-text').textContent = s.state === 'queued' ? t('queued')
      : `${t('tracking')}: ${s.frame}${s.total ? ' / ' + s.total : ''} ${t('frames')}` + (s.total && fps > 0 ? `, ${Math.ceil((s.total - s.frame) / fps)} ${t('left')}` : '');
    setTimeout(poll, 250);
    return;
  }
  $('progress').hidden = true;
  if (s.state !== 'ready') { showError(s.state === 'cancelled' ? t('cancelled') : s.error); return; }
  studio.info = s;
  studio.landmarks = s.video ? await (await fetch(`/api/jobs/${studio.job}/landmarks.json`)).json() : null;
  $('work').hidden = false;
  studio.original = await loadMotion({ strength: 0 }, null);
  await update();
}
$('cancel').onclick = () => studio.job && fetch(`/api/jobs/${studio.job}/cancel`, { method: 'POST' });
$('file').onchange = (e) => e.target.files[0] && upload(e.target.files[0]);
const drop = $('drop');
drop.ondragover = (e) => { e.preventDefault(); drop.classList.add('over'); };
drop.ondragleave = () => drop.classList.remove('over');
drop.ondrop = (e) => { e.preventDefault(); drop.classList.remove('over'); if (e.dataTransfer.files[0]) upload(e.dataTransfer.files[0]); };

// ---- settings: the library's own names (kire convert --strength ...) ----
function settings() {
  const s = {};
  if ($('preset').value !== 'custom') s.preset = $('preset').value;
  else s.strength = $('strength').value;
  if (+$('hold').value) s.hold = $('hold').value;
  if (+$('cartoon').value) s.cartoon = $('cartoon').value;
  if ($('ceiling').value !== '2') s.ceiling = $('ceiling').value;
  if ($('spacing').value !== '0.05') s.spacing = $('spacing').value;
  if ($('still').value !== '0.15') s.still = $('still').value;
  if ($('step').value !== '1') s.step = $('step').value;
  if (!$('penetration').checked) s['no-penetration'] = '1';
  return s;
}
const query = (s) => new URLSearchParams(s).toString();
$('limb').onchange = () => drawTimeline();
for (const id of ['preset', 'strength', 'hold', 'cartoon', 'ceiling', 'step', 'penetration', 'spacing', 'still'])
  $(id).addEventListener('input', () => { showOutputs(); schedule(); });
function showOutputs() { for (const o of document.querySelectorAll('output')) o.textContent = $(o.htmlFor).value; }
showOutputs();
let timer = null, pending = 0;
function schedule() { clearTimeout(timer); timer = setTimeout(update, 60); }

async function loadMotion(s, prev) {
  const text = await (await fetch(`/api/jobs/${studio.job}/motion.bvh?${query(s)}`)).text();
  const { skeleton, clip } = new BVHLoader().parse(text);
  const root = skeleton.bones[0];
  // The hips' height above the lowest joint at rest (the BVH's T-pose), to scale a character's travel.
  root.updateMatrixWorld(true);
  const ys = skeleton.bones.map((b) => b.getWorldPosition(new THREE.Vector3()).y);
  const byName = new Map(skeleton.bones.map((b) => [b.name, b]));
  const hipsRest = Math.max(1e-6, ys[0] - Math.min(...ys));
  const mixer = new THREE.AnimationMixer(root);
  mixer.clipAction(clip).play();
  if (prev) prev.mixer.stopAllAction();
  return { skeleton, root, mixer, clip, byName, hipsRest, frameTime: parseFloat(text.match(/Frame Time:\s*([0-9.eE+-]+)/)[1]) };
}
async function update() {
  const started = performance.now(), id = ++pending, s = settings();
  const [m, blocks] = await Promise.all([loadMotion(s, studio.emphasised),
                                         fetch(`/api/jobs/${studio.job}/blocks.json?${query(s)}`).then((r) => r.json())]);
  if (id !== pending) return; // a newer change is on its way
  studio.emphasised = m;
  studio.blocks = blocks;
  const q = query(s);
  $('dl-bvh').href = `/api/jobs/${studio.job}/download.bvh?${q}`;
  $('dl-vmd').href = `/api/jobs/${studio.job}/download.vmd?${q}`;
  $('dl-settings').href = `/api/jobs/${studio.job}/settings.json?${q}`;
  $('dl-landmarks').href = `/api/jobs/${studio.job}/download.landmarks.json`;
  $('dl-stats').href = `/api/jobs/${studio.job}/download.stats.json?${q}`;
  $('dl-plot').href = `/api/jobs/${studio.job}/download.blocks.png?${q}`;
  $('dl-landmarks').hidden = !studio.info.video;
  $('cli').textContent = 'kire convert ' + (studio.info.name || 'VIDEO') + ' -o OUT.bvh --settings kire-settings.json';
  render();
  const ms = performance.now() - started;
  studio.latencies.push(ms);
  $('latency').textContent = `${t('updated')} ${ms.toFixed(0)} ms`;
}

// ---- time: BVH frame k is at source time start_time + k * frame time ----
const motionTime = () => {
  if (studio.hasVideo !== false) return Math.max(0, $('video').currentTime - (studio.info ? studio.info.start_time : 0));
  const d = studio.emphasised ? studio.emphasised.clip.duration : 1; // a BVH: loop it
  return ((performance.now() - studio.clock0) / 1000) % Math.max(d, 0.1);
};
function pose(m, time) {
  m.mixer.setTime(Math.min(time, m.clip.duration));
  m.root.updateMatrixWorld(true);
}
// World position (m) of a bone of the emphasised (or original) motion at a time (s): for tests and the overlay.
studio.bonePosition = (name, time, which = 'emphasised') => {
  const m = studio[which];
  pose(m, time);
  const b = m.skeleton.bones.find((x) => x.name === name), v = new THREE.Vector3();
  b.getWorldPosition(v);
  return [v.x / 100, v.y / 100, v.z / 100];
};

// ---- the user's character ----
$('character').onchange = async (e) => {
  const f = e.target.files[0];
  if (!f) return;
  try {
    studio.character = await loadCharacter(await f.arrayBuffer());
    showError('');
  } catch (err) {
    studio.character = null;
    showError(f.name + ': ' + err.message);
  }
};
function poseCharacterAt(time) {
  const m = studio.emphasised, ch = studio.character;
  pose(m, time);
  poseCharacter(ch, m.byName, m.hipsRest); /* travel scaled by the two hip heights */
}
// Angle (degrees) between a Kire bone's direction and the character's at a time: for tests.
studio.characterAngle = (from, to, time) => {
  const ch = studio.character, m = studio.emphasised;
  poseCharacterAt(time);
  const a = m.byName.get(from).getWorldPosition(new THREE.Vector3()), b = m.byName.get(to).getWorldPosition(new THREE.Vector3());
  const c = ch.map.get(from).getWorldPosition(new THREE.Vector3()), d = ch.map.get(to).getWorldPosition(new THREE.Vector3());
  return THREE.MathUtils.radToDeg(b.sub(a).angleTo(d.sub(c)));
};

// ---- drawing: video overlay, 3D view, timeline ----
const scene = $('scene'), overlay = $('overlay');
let yaw = 0.5, pitch = 0.15, dragging = null;
scene.onpointerdown = (e) => { dragging = [e.clientX, e.clientY, yaw, pitch]; };
window.onpointerup = () => { dragging = null; };
window.onpointermove = (e) => {
  if (!dragging) return;
  yaw = dragging[2] + (e.clientX - dragging[0]) * 0.01;
  pitch = Math.max(-0.5, Math.min(1.2, dragging[3] + (e.clientY - dragging[1]) * 0.01));
};
const BONES = [[0, 1], [1, 2], [2, 3], [3, 4], [2, 5], [5, 6], [6, 7], [7, 8], [2, 9], [9, 10], [10, 11], [11, 12],
               [0, 13], [13, 14], [14, 15], [15, 16], [0, 17], [17, 18], [18, 19], [19, 20]];
// A world point (m) on the 2D view, turned by the drag.
function project(x, y, z, W, H) {
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const rx = cy * x + sy * z, rz = -sy * x + cy * z, ry = cp * y - sp * rz, d = 4.5 + (sp * y + cp * rz) * -1;
  return [W / 2 + (rx / d) * H * 2.0, H * 0.88 - (ry / d) * H * 2.0];
}
// Lines from each bone to its parent; unit: metres per bone unit, dx: shift along X (m).
function drawBones(g, bones, colour, unit, dx, W, H) {
  const v = new THREE.Vector3();
  const P = (b) => { b.getWorldPosition(v); return project(v.x * unit + dx, v.y * unit, v.z * unit, W, H); };
  g.strokeStyle = colour; g.lineWidth = 4; g.lineCap = 'round';
  for (const b of bones) {
    if (!b.parent || !b.parent.isBone || !b.name || b.name === 'ENDSITE') continue;
    const a = P(b.parent), c = P(b);
    g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(c[0], c[1]); g.stroke();
  }
}
function drawSkeleton(g, m, time, colour, dx, W, H) {
  pose(m, time);
  drawBones(g, m.skeleton.bones, colour, 0.01, dx, W, H); /* Kire's BVH is in centimetres */
}
function drawFloor(g, W, H) {
  g.strokeStyle = '#333945'; g.lineWidth = 1;
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const P = (x, z) => { const rx = cy * x + sy * z, rz = -sy * x + cy * z, ry = -sp * rz, d = 4.5 - (cp * rz);
                        return [W / 2 + (rx / d) * H * 2.0, H * 0.88 - (ry / d) * H * 2.0]; };
  for (let i = -3; i <= 3; i++) {
    let a = P(i, -3), b = P(i, 3); g.beginPath(); g.moveTo(...a); g.lineTo(...b); g.stroke();
    a = P(-3, i); b = P(3, i); g.beginPath(); g.moveTo(...a); g.lineTo(...b); g.stroke();
  }
}
function drawOverlay() {
  const lm = studio.landmarks, video = $('video');
  const W = overlay.width = overlay.clientWidth, H = overlay.height = overlay.clientHeight;
  const g = overlay.getContext('2d');
  if (!lm || !lm.frames.length || !video.videoWidth) return;
  let f = 0; const now = video.currentTime;
  while (f + 1 < lm.frames.length && Math.abs(lm.frames[f + 1].t - now) <= Math.abs(lm.frames[f].t - now)) f++;
  const p = lm.frames[f].p; if (!p.length) return;
  const s = Math.min(W / lm.width, H / lm.height), ox = (W - lm.width * s) / 2, oy = (H - lm.height * s) / 2;
  const pairs = [[11, 12], [11, 13], [13, 15], [12, 14], [14, 16], [11, 23], [12, 24], [23, 24], [23, 25], [25, 27], [24, 26], [26, 28], [27, 31], [28, 32]];
  g.lineWidth = 3;
  for (const [a, b] of pairs) {
    if (p[a * 3 + 2] < 0.3 || p[b * 3 + 2] < 0.3) continue;
    g.strokeStyle = a % 2 ? '#ff8c00' : '#00aaff';
    g.beginPath(); g.moveTo(ox + p[a * 3] * s, oy + p[a * 3 + 1] * s); g.lineTo(ox + p[b * 3] * s, oy + p[b * 3 + 1] * s); g.stroke();
  }
}
// A limb's speed (m/s) at up to 400 times over the clip: the hand relative to its
// shoulder, the foot in the world (as Kire's blocks measure them).
const LIMB_JOINTS = { right_hand: ['RightHand', 'RightArm'], left_hand: ['LeftHand', 'LeftArm'],
                      right_foot: ['RightFoot', null], left_foot: ['LeftFoot', null] };
function speedCurve(m, limb) {
  const key = 'speed_' + limb;
  if (m[key]) return m[key];
  const [end, base] = LIMB_JOINTS[limb], n = Math.min(400, Math.round(m.clip.duration / m.frameTime) + 1);
  const e = m.byName.get(end), r = base ? m.byName.get(base) : null, out = [], a = new THREE.Vector3(), b = new THREE.Vector3();
  let prev = null;
  for (let i = 0; i < n && e; i++) {
    const time = m.clip.duration * i / Math.max(1, n - 1);
    pose(m, time);
    e.getWorldPosition(a);
    if (r) a.sub(r.getWorldPosition(b));
    const p = a.clone().multiplyScalar(0.01);
    out.push(prev ? p.distanceTo(prev) / Math.max(1e-6, m.clip.duration / Math.max(1, n - 1)) : 0);
    prev = p;
  }
  return (m[key] = out);
}
function drawTimeline() {
  const c = $('timeline'), W = c.width = c.clientWidth, H = c.height, g = c.getContext('2d');
  g.clearRect(0, 0, W, H);
  const b = studio.blocks; if (!b) return;
  const hand = b.limbs.find((l) => l.name === $('limb').value && l.found) || b.limbs.find((l) => l.found);
  const x = (f) => 10 + (W - 20) * f / Math.max(1, b.frames - 1);
  g.fillStyle = '#9aa3b5'; g.font = '12px sans-serif'; g.fillText(t('timeline'), 10, 14);
  if (hand) for (const [f0, f1, boundary] of hand.cp) {
    g.strokeStyle = boundary ? '#fff' : '#6a7080'; g.lineWidth = boundary ? 2 : 1;
    g.beginPath(); g.moveTo(x(f0), boundary ? 24 : 34); g.lineTo(x(f0), 60); g.stroke();
    g.strokeStyle = boundary ? '#fff' : '#ffb347';
    g.beginPath(); g.moveTo(x(f1), 90); g.lineTo(x(f1), boundary ? 130 : 120); g.stroke();
    g.strokeStyle = '#ffb34755'; g.beginPath(); g.moveTo(x(f0), 60); g.lineTo(x(f1), 90); g.stroke();
  }
  // Speed before (grey) and after (orange), in the band between the rows.
  const limb = $('limb').value, curves = [[studio.original, '#9aa3b5'], [studio.emphasised, '#ffb347']];
  const peak = Math.max(0.5, ...curves.flatMap(([m]) => (m ? speedCurve(m, limb) : [])));
  for (const [m, colour] of curves) {
    if (!m) continue;
    const sp = speedCurve(m, limb);
    g.strokeStyle = colour; g.lineWidth = 1.5; g.beginPath();
    sp.forEach((v, i) => { const px = 10 + (W - 20) * i / Math.max(1, sp.length - 1), py = 88 - 26 * v / peak; i ? g.lineTo(px, py) : g.moveTo(px, py); });
    g.stroke();
  }
  const now = motionTime() / (studio.emphasised ? studio.emphasised.frameTime : 1 / 30);
  g.strokeStyle = '#e33'; g.lineWidth = 2; g.beginPath(); g.moveTo(x(now), 18); g.lineTo(x(now), H); g.stroke();
}
$('timeline').onclick = (e) => {
  const b = studio.blocks; if (!b) return;
  const r = e.target.getBoundingClientRect(), f = (e.clientX - r.left - 10) / (r.width - 20) * (b.frames - 1);
  const time = (studio.info.start_time || 0) + Math.max(0, f) * studio.emphasised.frameTime;
  if (studio.hasVideo) $('video').currentTime = time;
  else studio.clock0 = performance.now() - time * 1000;
};
function render() {
  if (!studio.emphasised) return;
  const W = scene.width = scene.clientWidth, H = scene.height = scene.clientHeight, g = scene.getContext('2d');
  g.fillStyle = '#111'; g.fillRect(0, 0, W, H);
  drawFloor(g, W, H);
  const time = motionTime(), ghost = $('ghost').checked;
  if (studio.original) drawSkeleton(g, studio.original, time, ghost ? '#9aa3b588' : '#9aa3b5', ghost ? 0 : -0.6, W, H);
  drawSkeleton(g, studio.emphasised, time, '#ffb347', ghost ? 0 : 0.6, W, H);
  if (studio.character) {
    poseCharacterAt(time);
    studio.characterDrawn = drawCharacter($('gl'), studio.character, yaw, pitch) ? 'webgl' : 'bones';
    if (studio.characterDrawn === 'bones') { /* no WebGL here: the character's own bones, in blue */
      const bones = [];
      studio.character.root.traverse((o) => { if (o.isBone) bones.push(o); });
      drawBones(g, bones, '#6cf', 1, 0, W, H);
    }
  }
  drawOverlay();
  drawTimeline();
}
(function loop() { render(); requestAnimationFrame(loop); })();
