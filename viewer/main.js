// The page: three modes (Live, File, Viewer) over one 3D view. URL parameters (for kiosks and
// tests): ?live=1 starts Live at once (&lookahead=K&token=T&format=json|f32); ?bvh=URL[&bvh2=URL][&wav=URL]
// opens the Viewer (&play=1 plays at once); ?mode=file|viewer|live picks a tab. Files named by
// URL come only from this page's own server. window.tgStatus tells tests what the page did.
import { parseBvh } from './bvh.js';
import { View, rendererName } from './scene.js';
import { LiveSession } from './live.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const token = params.get('token') || '';

const status = (window.tgStatus = {
  mode: '', state: 'idle', framesReceived: 0, framesShown: 0, framesDone: null, samplesSent: 0, sampleRate: 0,
  latencyMs: null, latencyP95Ms: null, algorithmicMs: null, fps: 0, figures: 0, bvh: [], frames: [], time: 0, duration: 0,
  errors: [],
});

function say(text) {
  $('message').textContent = text;
  $('message').classList.remove('error');
}

function fault(e) {
  const text = e instanceof Error ? e.message : String(e);
  status.errors.push(text);
  status.state = 'error';
  $('message').textContent = text;
  $('message').classList.add('error');
  console.error(`transgesture viewer: ${text}`);
}
window.addEventListener('error', (e) => fault(e.message));
window.addEventListener('unhandledrejection', (e) => fault(e.reason));

function api(path) {
  if (!token) return path;
  return `${path}${path.includes('?') ? '&' : '?'}token=${encodeURIComponent(token)}`;
}

async function fetchText(url, init) {
  const r = await fetch(url, init);
  const body = await r.text();
  if (!r.ok) throw new Error(`${init?.method || 'GET'} ${url.split('?')[0]}: HTTP ${r.status} ${body.trim().slice(0, 200)}`);
  return body;
}

// Only this server's own files (no other origin, no other scheme).
function ownUrl(u) {
  const url = new URL(u, location.href);
  if (url.origin !== location.origin) throw new Error(`${u}: only files from this server can be opened by URL`);
  return url.href;
}

const view = new View($('stage'), $('tooltip'));
status.antialias = view.renderer.getContextAttributes().antialias;
status.renderer = rendererName();

// ---- playback of BVHs (File and Viewer), optionally in sync with audio ----
const player = { figures: [], audio: null, playing: false, startedAt: 0, at: 0, duration: 0 };

function playerTime() {
  if (player.audio) return player.audio.currentTime;
  if (!player.playing) return player.at;
  const t = (performance.now() - player.startedAt) / 1000;
  if (t >= player.duration) {
    player.playing = false;
    player.at = player.duration;
    $('play').textContent = 'Play';
  }
  return Math.min(t, player.duration);
}

function setMedia(bvhs, audioUrl, names) {
  stopLive();
  if (player.audio) player.audio.pause();
  player.figures = view.setFigures(bvhs);
  player.audio = null;
  player.playing = false;
  player.at = 0;
  player.duration = Math.max(...bvhs.map((b) => b.numFrames * b.frameTime));
  if (audioUrl) {
    const a = new Audio(audioUrl);
    a.preload = 'auto';
    a.onloadedmetadata = () => (player.duration = Math.max(player.duration, a.duration));
    a.onended = () => setPlaying(false);
    a.onerror = () => fault(`${names.audio || 'audio'}: the browser cannot play it`);
    player.audio = a;
  }
  status.figures = bvhs.length;
  status.bvh = bvhs.map((b, i) => ({ name: names.bvh[i], frames: b.numFrames, frameTime: b.frameTime, joints: b.joints.length }));
  $('transport').hidden = false;
  $('legend').innerHTML = '';
  bvhs.forEach((b, i) => {
    const d = document.createElement('div');
    d.innerHTML = `<span style="background:${i ? '#f59e0b' : '#3b82f6'}"></span>`;
    d.append(`${names.bvh[i]}: ${b.joints.filter((j) => !j.endSite).length} joints, ${b.numFrames} frames at ${(1 / b.frameTime).toFixed(1)} fps`);
    $('legend').append(d);
  });
  status.state = 'ready';
}

async function setPlaying(on) {
  if (on && playerTime() >= player.duration - 1e-3) seek(0);
  player.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
  status.state = on ? 'playing' : 'ready';
  if (player.audio) {
    if (!on) return player.audio.pause();
    try {
      await player.audio.play();
    } catch (e) {
      if (e.name !== 'NotAllowedError') throw e;
      setPlaying(false);
      say('The browser wants a click before playing sound: press Play.');
    }
  } else if (on) player.startedAt = performance.now() - 1000 * player.at;
  else player.at = playerTime();
}

function seek(t) {
  if (player.audio) player.audio.currentTime = t;
  player.at = t;
  player.startedAt = performance.now() - 1000 * t;
}

$('in-place').onchange = (e) => view.setInPlace(e.target.checked);
$('play').onclick = () => setPlaying(!player.playing);
$('scrub').oninput = (e) => seek(Number(e.target.value) * player.duration);

function showPlayback() {
  const t = playerTime();
  status.frames = player.figures.map((f) => {
    const k = Math.min(f.bvh.numFrames - 1, Math.floor(t / f.bvh.frameTime + 1e-6));
    f.setFrame(k);
    return k;
  });
  status.time = t;
  status.duration = player.duration;
  $('scrub').value = player.duration ? String(t / player.duration) : '0';
  $('clock').textContent = `${t.toFixed(2)} / ${player.duration.toFixed(2)} s`;
}

// ---- File mode ----
async function generateFrom(file) {
  try {
    status.state = 'loading';
    say(`generating gestures for ${file.name} ...`);
    const bvh = parseBvh(await fetchText(api('/v1/generate'), { method: 'POST', body: file, headers: { 'Content-Type': 'audio/wav' } }), `${file.name} → BVH`);
    setMedia([bvh], URL.createObjectURL(file), { bvh: [`gestures for ${file.name}`], audio: file.name });
    say(`${bvh.numFrames} frames for ${file.name}`);
    await setPlaying(true);
  } catch (e) {
    fault(e);
  }
}
$('file-wav').onchange = (e) => e.target.files[0] && generateFrom(e.target.files[0]);

// ---- Viewer mode ----
const chosen = { bvh: null, bvh2: null, wav: null };

async function openChosen() {
  try {
    if (!chosen.bvh) return;
    const list = [chosen.bvh, chosen.bvh2].filter(Boolean);
    const bvhs = await Promise.all(list.map(async (f) => parseBvh(await f.text(), f.name)));
    setMedia(bvhs, chosen.wav && URL.createObjectURL(chosen.wav), { bvh: list.map((f) => f.name), audio: chosen.wav?.name });
    say('');
  } catch (e) {
    fault(e);
  }
}
for (const k of ['bvh', 'bvh2', 'wav'])
  $(`view-${k}`).onchange = (e) => {
    chosen[k] = e.target.files[0] || null;
    openChosen();
  };

async function openUrls(bvhUrls, wavUrl) {
  const urls = bvhUrls.map(ownUrl);
  const texts = await Promise.all(urls.map((u) => fetchText(u)));
  const names = bvhUrls.map((u) => decodeURIComponent(u.split('/').pop()));
  setMedia(texts.map((t, i) => parseBvh(t, names[i])), wavUrl && ownUrl(wavUrl), { bvh: names, audio: wavUrl });
  if (params.get('play') === '1') await setPlaying(true);
}

// Drop: a WAV in File mode generates; in Viewer mode BVHs fill the two slots and a WAV plays along.
const stage = $('stage');
stage.addEventListener('dragover', (e) => (e.preventDefault(), stage.classList.add('drop')));
stage.addEventListener('dragleave', () => stage.classList.remove('drop'));
stage.addEventListener('drop', (e) => {
  e.preventDefault();
  stage.classList.remove('drop');
  const files = [...e.dataTransfer.files];
  const wav = files.find((f) => /\.wav$/i.test(f.name));
  const bvhs = files.filter((f) => /\.bvh$/i.test(f.name));
  if (status.mode === 'file' && wav) return generateFrom(wav);
  if (!bvhs.length && !wav) return fault('drop .bvh or .wav files');
  setMode('viewer');
  if (bvhs.length) [chosen.bvh, chosen.bvh2] = bvhs.length > 1 ? bvhs : chosen.bvh && !chosen.bvh2 ? [chosen.bvh, bvhs[0]] : [bvhs[0], null];
  if (wav) chosen.wav = wav;
  openChosen();
});

// ---- Live mode ----
let live = null;
let liveFigure = null;
let liveSkeleton = null; // {bvh, values (template frame), rotCols: Map joint -> columns}
let info = null;

async function loadLiveSkeleton() {
  if (liveSkeleton) return;
  info = JSON.parse(await fetchText(api('/v1/info')));
  const bvh = parseBvh(await fetchText(api('/v1/skeleton.bvh')), 'skeleton.bvh');
  const rotCols = new Map();
  for (const j of bvh.joints) {
    const cols = j.channels.map((c, i) => (c.endsWith('rotation') ? j.col + i : -1)).filter((c) => c >= 0);
    if (cols.length) rotCols.set(j.name, cols);
  }
  liveSkeleton = { bvh, values: bvh.frames.slice(0, bvh.numChannels), rotCols };
}

// The server's algorithmic latency for look-ahead K (ms), from /v1/info: its MFCC half window
// plus K frames (the server's default K when none is asked for).
function algorithmicMs(k) {
  const lat = info.latency || {};
  const fps = info.fps || 30;
  const kk = k === '' || k === null || k === undefined ? lat.lookahead_frames ?? 6 : Number(k);
  return 1000 * (lat.feature_lookahead_seconds ?? 0.0125) + (1000 * kk) / fps;
}

let pose = null; // newest live frame not yet shown

async function startLive() {
  if (live) return;
  try {
    status.state = 'loading';
    await loadLiveSkeleton();
    player.figures = [];
    if (player.audio) player.audio.pause();
    $('transport').hidden = true;
    [liveFigure] = view.setFigures([liveSkeleton.bvh]);
    status.figures = 1;
    $('legend').textContent = `live: ${info.joints?.length ?? '?'} joints predicted on a ${liveSkeleton.rotCols.size}-joint skeleton, ${info.fps || 30} fps`;
    const lookahead = params.get('lookahead') ?? $('lookahead').value;
    $('lookahead').value = lookahead;
    status.algorithmicMs = algorithmicMs(lookahead);
    Object.assign(status, { framesReceived: 0, framesShown: 0, framesDone: null, latencyMs: null, latencyP95Ms: null });
    const session = new LiveSession({
      lookahead, token, format: params.get('format') || 'json', nativeRate: params.get('rate') === 'native',
      onFrame: (m) => {
        pose = m;
        status.framesReceived = session.framesReceived;
      },
      onDone: (m) => {
        status.framesDone = m.frames;
        status.state = 'done';
        say(`stream done: ${m.frames} frames`);
      },
      onError: fault,
      onClose: () => {
        if (live === session) live = null;
        $('live-toggle').textContent = 'Start microphone';
      },
    });
    live = session;
    $('live-toggle').textContent = 'Stop';
    await session.start();
    status.sampleRate = session.rate;
    status.state = 'streaming';
    say(`streaming at ${session.rate} Hz`);
  } catch (e) {
    if (live) live.stop();
    live = null;
    $('live-toggle').textContent = 'Start microphone';
    fault(e);
  }
}

function stopLive() {
  if (live) live.stop();
}
window.tgStopLive = stopLive; // for tests: end the audio, the server flushes and sends done
window.tgJointOnScreen = (f, name) => view.jointOnScreen(f, name); // for tests: where to hover
$('live-toggle').onclick = () => (live ? stopLive() : startLive());

function showLive() {
  const p = pose;
  pose = null;
  if (!p || !liveFigure) return false;
  const v = liveSkeleton.values;
  if (p.values) {
    if (p.values.length !== v.length) return fault(`f32 frame has ${p.values.length} values, the skeleton ${v.length} channels`);
    v.set(p.values);
  }
  for (const [name, deg] of Object.entries(p.rotations || {})) {
    const cols = liveSkeleton.rotCols.get(name);
    if (!cols) return fault(`frame ${p.frame}: joint '${name}' is not in the skeleton`);
    for (let i = 0; i < cols.length; ++i) v[cols[i]] = deg[i];
  }
  liveFigure.setValues(v);
  status.time = p.time;
  return true;
}

function updateReadout(session) {
  const l = session.latency();
  status.latencyMs = l.median;
  status.latencyP95Ms = l.p95;
  status.arrivalMs = session.latency(90, session.arrivalLatencies).median;
  status.latencies = session.latencies; // every frame's, for measurements
  status.fps = session.fps();
  status.samplesSent = session.samplesSent;
  const ms = (x) => (x === null ? '–' : `${x.toFixed(0)} ms`);
  $('r-latency').textContent = ms(l.median);
  $('r-p95').textContent = ms(l.p95);
  $('r-algo').textContent = ms(status.algorithmicMs);
  $('r-fps').textContent = status.fps.toFixed(1);
  $('r-frames').textContent = String(session.framesReceived);
}

// ---- tabs, render loop, start-up ----
function setMode(mode) {
  status.mode = mode;
  for (const b of document.querySelectorAll('#tabs button')) b.classList.toggle('active', b.dataset.mode === mode);
  for (const s of document.querySelectorAll('[data-panel]')) s.hidden = s.dataset.panel !== mode;
  if (mode !== 'live') stopLive();
}
for (const b of document.querySelectorAll('#tabs button')) b.onclick = () => setMode(b.dataset.mode);

let lastLive = null;
let lastFrameAt = 0;
function frame(now) {
  if (lastFrameAt) status.refreshMs = 0.9 * (status.refreshMs || now - lastFrameAt) + 0.1 * (now - lastFrameAt);
  lastFrameAt = now;
  const shownLive = showLive();
  if (player.figures.length) showPlayback();
  view.render();
  const session = live || lastLive;
  if (shownLive && session) status.framesShown += session.shown();
  if (session) updateReadout(session);
  lastLive = live || lastLive;
  requestAnimationFrame(frame);
}

async function init() {
  try {
    const bvhs = ['bvh', 'bvh2'].map((k) => params.get(k)).filter(Boolean);
    if (params.get('live') === '1') {
      setMode('live');
      await startLive();
    } else if (bvhs.length) {
      setMode('viewer');
      await openUrls(bvhs, params.get('wav'));
    } else setMode(['live', 'file', 'viewer'].includes(params.get('mode')) ? params.get('mode') : 'live');
  } catch (e) {
    fault(e);
  }
  requestAnimationFrame(frame);
}
init();
