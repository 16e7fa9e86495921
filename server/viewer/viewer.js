// The sparseview viewer's script (inlined into the page at build time; no external scripts).
// Navigates a scene through the view specifications of POST /v1/scenes/{name}/render
// (proto/view.schema.json): between two views (t in [-0.5, 1.5], direct or rectified view
// morphing), a blend of three views, and an orbiting self-calibrated camera. One render request
// at most is in flight (the newest wanted view wins; answers for a scene or link left since are
// dropped); while the user drags, interactive frames, then one still frame when input stops. The
// view lives in the URL fragment (replaceState), keyframe paths become MP4 through
// POST /v1/scenes/{name}/movie.
'use strict';

// ---- Interactive frames ------------------------------------------------------------------------
// The one place an interactive request is made from a still one: the server's fast request mode
// ("interactive": true: no MSAA, bilinear lookups, JPEG quality 75) at a smaller size (the focal
// length scales with it): half the still's, or less while frames come slower than
// INTERACTIVE.targetMs (dynamic resolution, see adaptInteractive).
const interactiveRequest = body => ({...scaledRequest(body, INTERACTIVE.levels[INTERACTIVE.level]), interactive: true});
const INTERACTIVE = {
  levels: [0.5, 0.42, 0.35, 0.3, 0.25],  // fractions of the still's size, largest first
  level: 0,
  targetMs: 45,                           // 22 frames per second
  emaMs: 0,                               // smoothed request time of interactive frames
  since: 0,                               // frames since the level last changed
};
// Dynamic resolution: one level smaller when interactive requests take 15% longer than the
// target, one larger when they take under 60% of it, at most every 3 frames (the smoothed time
// follows the new size first).
function adaptInteractive(ms) {
  const a = INTERACTIVE;
  a.emaMs = a.emaMs ? 0.7 * a.emaMs + 0.3 * ms : ms;
  if (++a.since < 3) return;
  if (a.emaMs > 1.15 * a.targetMs && a.level < a.levels.length - 1) a.level++;
  else if (a.emaMs < 0.6 * a.targetMs && a.level > 0) a.level--;
  else return;
  a.since = 0;
  a.emaMs = 0;
}
// After this long without input (wheel, keys) the still frame is requested.
const SETTLE_MS = 250;

const $ = id => document.getElementById(id);
const el = (tag, props = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'class') e.className = v;
    else if (k.startsWith('aria-') || k === 'role' || k === 'for') e.setAttribute(k, v);
    else e[k] = v;
  }
  for (const c of children) e.append(c);
  return e;
};
const round = (x, d = 4) => Math.round(x * 10 ** d) / 10 ** d;
const even = x => Math.max(16, 2 * Math.round(x / 2));

// ---- State ---------------------------------------------------------------------------------------
const S = {
  scenes: [],                  // GET /v1/scenes
  scene: null,                 // GET /v1/scenes/{name}
  mode: 'between',
  between: {i: 0, j: 1, t: 0.5, method: 'direct'},
  blend: {verts: [0, 1, 2], wa: 1 / 3, wb: 1 / 3, full: null},  // full: a link's weights
  camera: {from: 0, az: 0, el: 0, dolly: 0, pan: [0, 0], focal: null, fixed: null},
  overlays: [],
  keyframes: [],               // [{view, hold}] hold: seconds to the next keyframe
  lastStillMs: 0,
  linkError: null,             // a bad link's message, shown until the user moves
};

// ---- Errors --------------------------------------------------------------------------------------
function showError(box, msg) {
  const b = $(box);
  b.textContent = msg;
  b.hidden = !msg;
}
async function apiError(r) {
  let text = `${r.status} ${r.statusText}`;
  try {
    const j = await r.json();
    if (j && j.error) text = `${j.error.message}` + (j.error.field ? ` (field: ${j.error.field})` : '') +
                             ` [${r.status} ${j.error.code}]`;
  } catch (e) { /* not JSON: keep the status line */ }
  return text;
}

// The view's error box holds a link's error (kept until the user moves) or a render's (cleared
// by the next frame shown).
function showRenderError(msg) {
  if (!S.linkError) showError('error', msg);
}
function showLinkError(msg) {
  S.linkError = msg;
  showError('error', `Bad link: ${msg}`);
}
function clearLinkError() {
  if (!S.linkError) return;
  S.linkError = null;
  showError('error', '');
}

// ---- View specifications -------------------------------------------------------------------------
function blendWeights() {
  const n = S.scene.views.length;
  if (S.blend.full) return S.blend.full.slice();
  const w = new Array(n).fill(0);
  const [a, b, c] = S.blend.verts;
  // Rounded for the link, with C's weight making the sum 1 (the server checks it).
  const wa = round(S.blend.wa);
  const wb = round(S.blend.wb);
  w[a] += wa;
  w[b] += wb;
  w[c] += round(1 - wa - wb, 10);
  return w;
}
function cameraView() {
  const c = S.camera;
  if (c.fixed) return c.fixed;
  const orbit = {from: c.from};
  if (c.az) orbit.azimuth_deg = round(c.az, 3);
  if (c.el) orbit.elevation_deg = round(c.el, 3);
  if (c.dolly) orbit.dolly = round(c.dolly);
  if (c.pan[0] || c.pan[1]) orbit.pan = [round(c.pan[0]), round(c.pan[1])];
  if (c.focal) orbit.focal_px = c.focal;
  return {orbit};
}
function currentView() {
  if (!S.scene) return null;
  if (S.mode === 'between') {
    const b = S.between;
    const v = {between: [b.i, b.j], t: round(b.t, 3)};
    if (b.method !== 'direct') v.method = b.method;
    return v;
  }
  if (S.mode === 'blend') return {blend: blendWeights()};
  return cameraView();
}
// The view whose size a render of `view` gets (the first keyframe's for a movie).
function referenceView(view) {
  if (view.between) return view.between[0];
  if (view.orbit) return view.orbit.from;
  if (view.camera) return view.camera.relative_to;
  let best = 0;
  view.blend.forEach((w, i) => { if (w > view.blend[best]) best = i; });
  return best;
}
function viewSize(view, scale = 1) {
  const v = S.scene.views[Math.min(referenceView(view), S.scene.views.length - 1)] || S.scene.views[0];
  return {width: even(v.width * scale), height: even(v.height * scale)};
}
function describe(view) {
  if (view.between) {
    return `between views ${view.between[0]} and ${view.between[1]} at t = ${Number(view.t).toFixed(2)}` +
           ` (${view.method || 'direct'})`;
  }
  if (view.blend) return `blend of views with weights ${view.blend.map(w => round(w, 3)).join(', ')}`;
  if (view.orbit) {
    const o = view.orbit;
    return `camera orbiting from view ${o.from}: azimuth ${(o.azimuth_deg || 0).toFixed(1)}°, elevation ` +
           `${(o.elevation_deg || 0).toFixed(1)}°, dolly ${(o.dolly || 0).toFixed(2)}, pan ` +
           `${(o.pan || [0, 0]).map(p => p.toFixed(2)).join(', ')}` +
           (o.focal_px ? `, focal ${o.focal_px} px` : '');
  }
  return `camera relative to view ${view.camera.relative_to}`;
}
function stillRequest(view) {
  const body = {view, ...viewSize(view), format: 'jpeg', quality: 90, background: [32, 32, 32]};
  if (S.overlays.length) body.overlay = S.overlays.slice();
  return body;
}
// A request at `scale` times the size with the server's JPEG quality for it; a focal length given
// in pixels scales with the image.
function scaledRequest(body, scale) {
  const out = JSON.parse(JSON.stringify(body));
  out.width = even(body.width * scale);
  out.height = even(body.height * scale);
  delete out.quality;
  const cam = out.view.orbit || out.view.camera;
  if (cam && cam.focal_px) cam.focal_px = round(cam.focal_px * out.width / body.width, 3);
  return out;
}

// ---- The frame loop: at most one render request in flight ----------------------------------------
const loop = {
  inFlight: null,     // the job whose answer is awaited
  pending: null,      // the newest wanted job, sent when the one in flight has answered
  seq: 0,
  shownSeq: 0,        // the newest job shown
  epoch: 0,           // bumped when the scene or the link changes: older answers are stale
  lastKey: '',
  shownUrl: null,
  stats: {requests: 0, inFlight: 0, maxInFlight: 0, shown: 0, dropped: 0, errors: 0, frames: []},
  lastShown: null,
  want(body, interactive) {
    const key = JSON.stringify(body);
    if (key === this.lastKey) return;  // Already wanted (in flight, pending or shown).
    this.lastKey = key;
    this.pending = {body, interactive, seq: ++this.seq, epoch: this.epoch, scene: S.scene.name};
    this.pump();
  },
  reset() {
    this.epoch++;
    this.pending = null;
    this.lastKey = '';
  },
  async pump() {
    if (this.inFlight || !this.pending) return;
    const job = this.inFlight = this.pending;
    this.pending = null;
    const st = this.stats;
    st.requests++;
    st.inFlight++;
    st.maxInFlight = Math.max(st.maxInFlight, st.inFlight);
    job.t0 = performance.now();
    try {
      const r = await fetch(`/v1/scenes/${encodeURIComponent(job.scene)}/render`, {
        method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(job.body)});
      if (!r.ok) {
        const msg = await apiError(r);
        this.finished(job, null, r, msg);
      } else {
        job.headers = performance.now();
        const blob = await r.blob();
        job.body_ms = performance.now();
        if (job.interactive && job.epoch === this.epoch) adaptInteractive(job.body_ms - job.t0);
        this.finished(job, blob, r, null);
      }
    } catch (e) {
      this.finished(job, null, null, `the server did not answer (${e.message})`);
    }
  },
  // The answer has arrived: the next wanted view is sent at once (the request slot is free), while
  // this one is decoded and shown unless a newer frame got there first.
  async finished(job, blob, r, msg) {
    const st = this.stats;
    const stale = job.epoch !== this.epoch;
    const newest = job.seq === this.seq;  // no other view wanted since
    st.inFlight--;
    this.inFlight = null;
    this.pump();
    try {
      if (stale) {
        st.dropped++;
      } else if (msg) {
        st.errors++;
        // A failure of a view that a newer one has replaced says nothing about the newer one.
        if (newest) {
          showRenderError(`Could not render ${describe(job.body.view)}: ${msg}`);
          this.lastKey = '';  // Asking for the same view again retries it.
        } else {
          st.dropped++;
        }
      } else {
        const url = URL.createObjectURL(blob);
        const img = new Image();
        img.src = url;
        try {
          await img.decode();
        } catch (e) {
          URL.revokeObjectURL(url);
          throw new Error('the browser could not decode the rendered image');
        }
        if (job.epoch !== this.epoch || job.seq < this.shownSeq) {
          URL.revokeObjectURL(url);
          st.dropped++;
        } else {
          this.shownSeq = job.seq;
          const frame = $('frame');
          frame.src = url;
          if (this.shownUrl) URL.revokeObjectURL(this.shownUrl);
          this.shownUrl = url;
          const now = performance.now();
          const ms = now - job.t0;
          st.shown++;
          const server = Number(((r.headers.get('Server-Timing') || '').match(/total;dur=([0-9.]+)/) || [0, 0])[1]);
          st.frames.push({seq: job.seq, interactive: job.interactive, at: now, ms, server,
                          headers: job.headers - job.t0, body: job.body_ms - job.t0,
                          width: img.naturalWidth, height: img.naturalHeight});
          if (st.frames.length > 5000) st.frames.splice(0, 1000);
          this.lastShown = {seq: job.seq, interactive: job.interactive, view: job.body.view,
                            width: img.naturalWidth, height: img.naturalHeight, ms};
          if (!job.interactive) S.lastStillMs = ms;
          showFrameInfo(job, r, img, ms);
          if (job.seq === this.seq) showRenderError('');
        }
      }
    } catch (e) {
      st.errors++;
      showRenderError(`Could not show ${describe(job.body.view)}: ${e.message}`);
    }
  },
};

function fpsNow() {
  const now = performance.now();
  const recent = loop.stats.frames.filter(f => now - f.at <= 1000);
  return recent.length;
}
function showFrameInfo(job, r, img, ms) {
  const view = job.body.view;
  const kind = job.interactive ? 'interactive' : 'still';
  $('frame').alt = `Rendered ${describe(view)}`;
  $('stage').setAttribute('aria-label', `Rendered ${describe(view)}`);
  $('caption').textContent = `${describe(view)[0].toUpperCase()}${describe(view).slice(1)}; ` +
    `${kind} frame ${img.naturalWidth}x${img.naturalHeight}`;
  $('hud-size').textContent = `${img.naturalWidth}x${img.naturalHeight} ${kind}`;
  $('hud-latency').textContent = `${Math.round(ms)} ms`;
  $('stat-latency').textContent = `latency ${Math.round(ms)} ms (${kind})`;
  updateFps();
  const timing = (r.headers.get('Server-Timing') || '').split(',').map(s => s.trim()).filter(Boolean)
    .map(s => { const m = s.match(/^([\w-]+);dur=([0-9.]+)/); return m ? `${m[1]} ${Number(m[2]).toFixed(1)}` : s; });
  $('server-timing').textContent = timing.join(' · ') || '-';
  $('triangles').textContent = r.headers.get('X-Sparseview-Triangles') || '-';
  $('sources').textContent = r.headers.get('X-Sparseview-Sources') || '-';
}
function updateFps() {
  const fps = fpsNow();
  $('hud-fps').textContent = `${fps.toFixed(1)} fps`;
  $('stat-fps').textContent = `${fps.toFixed(1)} frames/s`;
  $('stat-dropped').textContent = `${loop.stats.dropped} stale dropped`;
}
setInterval(updateFps, 500);

// ---- Wanting a view ------------------------------------------------------------------------------
let settleTimer = 0;
let dragging = false;
// Pointer and wheel input arrive faster than frames: the state changes at once, the view is
// wanted once per animation frame.
let inputFrame = 0;
function inputChanged() {
  if (!inputFrame) inputFrame = requestAnimationFrame(() => { inputFrame = 0; viewChanged(true); });
}
// fromUser: the user moved (a link's error goes, the fragment follows the view); otherwise the
// page itself shows a view (a scene opened) and a bad link stays in the address bar.
function viewChanged(interactive, fromUser = true) {
  if (!interactive && inputFrame) {
    cancelAnimationFrame(inputFrame);
    inputFrame = 0;
  }
  const view = currentView();
  if (!view) return;
  if (fromUser) clearLinkError();
  if (!S.linkError) writeFragment(view, !interactive);
  if (interactive) updateLive();
  else updateControls();
  clearTimeout(settleTimer);
  const still = stillRequest(view);
  if (interactive) {
    loop.want(interactiveRequest(still), true);
    settleTimer = setTimeout(function settle() {
      if (dragging) settleTimer = setTimeout(settle, SETTLE_MS);
      else viewChanged(false);
    }, SETTLE_MS);
  } else {
    loop.want(still, false);
  }
}

// ---- Links: the view in the URL fragment ---------------------------------------------------------
function b64urlEncode(text) {
  const bytes = new TextEncoder().encode(text);
  let bin = '';
  bytes.forEach(b => { bin += String.fromCharCode(b); });
  return btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}
function b64urlDecode(text) {
  if (!/^[A-Za-z0-9_-]*$/.test(text)) throw new Error('not base64url (A-Z a-z 0-9 - _)');
  const b64 = text.replace(/-/g, '+').replace(/_/g, '/') + '==='.slice((text.length + 3) % 4);
  const bin = atob(b64);
  return new TextDecoder('utf-8', {fatal: true}).decode(Uint8Array.from(bin, c => c.charCodeAt(0)));
}
function fragmentOf(view) {
  const parts = [`scene=${encodeURIComponent(S.scene.name)}`];
  if (view.between) {
    parts.push(`between=${view.between.join(',')}`, `t=${view.t}`);
    if (view.method && view.method !== 'direct') parts.push(`method=${view.method}`);
  } else if (view.blend) {
    parts.push(`blend=${view.blend.join(',')}`);
  } else {
    parts.push(`camera=${b64urlEncode(JSON.stringify(view))}`);
  }
  return '#' + parts.join('&');
}
// At most every FRAGMENT_MS while the user moves (browsers throttle frequent replaceState calls),
// and at once for a still.
const FRAGMENT_MS = 200;
let fragmentAt = 0;
let fragmentTimer = 0;
function writeFragment(view, now) {
  clearTimeout(fragmentTimer);
  const frag = fragmentOf(view);
  const wait = fragmentAt + FRAGMENT_MS - performance.now();
  if (!now && wait > 0) {
    fragmentTimer = setTimeout(() => writeFragment(view, true), wait);
    return;
  }
  fragmentAt = performance.now();
  if (location.hash !== frag) history.replaceState(null, '', frag);
}
const LINK_KEYS = ['scene', 'between', 't', 'method', 'blend', 'camera'];
function numberList(text, what) {
  const parts = text.split(',');
  return parts.map(p => {
    const x = p.trim() === '' ? NaN : Number(p);
    if (!Number.isFinite(x)) throw new Error(`${what}: "${p}" is not a number`);
    return x;
  });
}
// The link's scene and view, or an Error saying what is wrong and what is accepted.
function parseLink(hash) {
  const text = hash.replace(/^#/, '');
  if (!text) return {};
  const p = new URLSearchParams(text);
  for (const k of p.keys()) {
    if (!LINK_KEYS.includes(k)) {
      throw new Error(`unknown link field "${k}" (accepted: ${LINK_KEYS.join(', ')})`);
    }
  }
  const out = {scene: p.get('scene') || undefined};
  const kinds = ['between', 'blend', 'camera'].filter(k => p.has(k));
  if (kinds.length > 1) throw new Error(`the link names ${kinds.join(' and ')}: give one view`);
  if (p.has('between')) {
    const ij = numberList(p.get('between'), 'between');
    if (ij.length !== 2 || !ij.every(x => Number.isInteger(x) && x >= 0)) {
      throw new Error(`between=${p.get('between')}: expected two view indices I,J`);
    }
    if (!p.has('t')) throw new Error('between needs t (a number, e.g. t=0.5)');
    const tText = p.get('t');
    const t = tText.trim() === '' ? NaN : Number(tText);
    if (!Number.isFinite(t)) throw new Error(`t=${tText}: t must be a number (e.g. t=0.5; -0.5 to 1.5 on the slider)`);
    const method = p.get('method') || 'direct';
    if (!['direct', 'rectified'].includes(method)) {
      throw new Error(`method=${method}: accepted methods are direct and rectified`);
    }
    out.view = {between: ij, t};
    if (method !== 'direct') out.view.method = method;
  } else if (p.has('t') || p.has('method')) {
    throw new Error('t and method go with between=I,J');
  } else if (p.has('blend')) {
    out.view = {blend: numberList(p.get('blend'), 'blend')};
  } else if (p.has('camera')) {
    let spec;
    try {
      spec = JSON.parse(b64urlDecode(p.get('camera')));
    } catch (e) {
      throw new Error(`camera=: not the base64url of a JSON camera specification (${e.message})`);
    }
    if (!spec || typeof spec !== 'object' || Array.isArray(spec)) {
      throw new Error('camera=: the JSON must be an object ({"orbit": {...}} or {"camera": {...}})');
    }
    if ('relative_to' in spec) spec = {camera: spec};  // A bare camera object.
    else if ('from' in spec) spec = {orbit: spec};     // A bare orbit object.
    const keys = Object.keys(spec);
    if (keys.length !== 1 || !['orbit', 'camera'].includes(keys[0])) {
      throw new Error(`camera=: expected {"orbit": {...}} or {"camera": {...}}, got keys ${keys.join(', ')}`);
    }
    out.view = spec;
  }
  return out;
}

// Shows `view` (from a link, a keyframe or a loaded path): sets the controls from it.
function applyView(view) {
  const n = S.scene.views.length;
  const check = (i, what) => {
    if (!Number.isInteger(i) || i < 0 || i >= n) {
      throw new Error(`${what}: view ${i} does not exist (scene "${S.scene.name}" has views 0..${n - 1})`);
    }
  };
  if (view.between) {
    view.between.forEach(i => check(i, 'between'));
    if (view.between[0] === view.between[1]) throw new Error('between: the two views must differ');
    S.mode = 'between';
    S.between = {i: view.between[0], j: view.between[1], t: view.t, method: view.method || 'direct'};
  } else if (view.blend) {
    if (view.blend.length !== n) {
      throw new Error(`blend: ${view.blend.length} weights given, scene "${S.scene.name}" has ${n} views`);
    }
    const sum = view.blend.reduce((a, b) => a + b, 0);
    if (Math.abs(sum - 1) > 1e-3) throw new Error(`blend: the weights sum to ${round(sum, 4)}, not 1`);
    S.mode = 'blend';
    const used = view.blend.map((w, i) => [w, i]).filter(([w]) => w !== 0).map(([, i]) => i);
    if (used.length <= 3 && n >= 3) {
      const verts = used.slice();
      for (let i = 0; verts.length < 3; ++i) if (!verts.includes(i)) verts.push(i);
      S.blend = {verts, wa: view.blend[verts[0]], wb: view.blend[verts[1]], full: null};
    } else {
      S.blend.full = view.blend.slice();
    }
  } else if (view.orbit) {
    const o = view.orbit;
    check(o.from, 'orbit.from');
    S.mode = 'camera';
    S.camera = {from: o.from, az: o.azimuth_deg || 0, el: o.elevation_deg || 0, dolly: o.dolly || 0,
                pan: (o.pan || [0, 0]).slice(), focal: o.focal_px || null, fixed: null};
  } else if (view.camera) {
    check(view.camera.relative_to, 'camera.relative_to');
    S.mode = 'camera';
    S.camera = {from: view.camera.relative_to, az: 0, el: 0, dolly: 0, pan: [0, 0],
                focal: view.camera.focal_px || null, fixed: view};
  } else {
    throw new Error('not a view specification (between, blend, orbit or camera)');
  }
}

// Opens the fragment's view. A bad link is said inline (what is wrong, what is accepted) and the
// page shows a scene it can: the link's scene when that exists, else the first stored one.
async function openLink() {
  S.linkError = null;
  showError('error', '');
  let link;
  try {
    link = parseLink(location.hash);
  } catch (e) {
    showLinkError(e.message);
    const named = new URLSearchParams(location.hash.replace(/^#/, '')).get('scene');
    const fallback = S.scenes.find(s => s.name === named) || S.scenes[0];
    if (fallback) await openScene(fallback.name, null);
    return;
  }
  const name = link.scene || (S.scene && S.scene.name) || (S.scenes[0] && S.scenes[0].name);
  if (!name) return;
  if (!S.scenes.some(s => s.name === name)) {
    showLinkError(`scene "${name}" not found (stored scenes: ${S.scenes.map(s => s.name).join(', ') || 'none'})`);
    if (S.scenes.length) await openScene(S.scenes[0].name, null);
    return;
  }
  await openScene(name, link.view || null);
}

// ---- Scenes --------------------------------------------------------------------------------------
function authHeaders() {
  const token = $('token').value.trim();
  return token ? {Authorization: `Bearer ${token}`} : {};
}
async function loadScenes() {
  const r = await fetch('/v1/scenes');
  if (!r.ok) throw new Error(await apiError(r));
  S.scenes = (await r.json()).scenes;
  renderSceneList();
}
function renderSceneList() {
  const box = $('scenes');
  box.textContent = '';
  if (!S.scenes.length) {
    box.append(el('li', {class: 'muted'}, 'No scenes stored: add one below.'));
    return;
  }
  for (const s of S.scenes) {
    const open = el('button', {type: 'button', class: 'open',
                               'aria-current': String(!!(S.scene && S.scene.name === s.name))},
                    `${s.name} (${s.views} views, ${s.points} points)`);
    open.onclick = () => { clearLinkError(); openScene(s.name, null); };
    const del = el('button', {type: 'button', class: 'delete', 'aria-label': `Delete scene ${s.name}`}, 'Delete');
    del.onclick = () => deleteScene(s.name);
    const thumb = el('img', {src: `/v1/scenes/${encodeURIComponent(s.name)}/views/0/image`, alt: '',
                             loading: 'lazy', width: 64, height: 48});
    box.append(el('li', {}, thumb, open, del));
  }
}
function fillSelect(id, n, value) {
  const s = $(id);
  s.textContent = '';
  for (let i = 0; i < n; ++i) s.append(el('option', {value: String(i)}, `view ${i}`));
  s.value = String(value);
}
// Opens scene `name` at `view` (a link's or a keyframe's; null: the scene's current or default
// view).
async function openScene(name, view) {
  loop.reset();
  const r = await fetch(`/v1/scenes/${encodeURIComponent(name)}`);
  if (!r.ok) {
    showRenderError(`Could not open scene "${name}": ${await apiError(r)}`);
    return;
  }
  const scene = await r.json();
  const changed = !S.scene || S.scene.name !== scene.name || S.scene.version !== scene.version;
  S.scene = scene;
  const n = scene.views.length;
  $('stage').style.aspectRatio = `${scene.views[0].width} / ${scene.views[0].height}`;
  $('scene-name').textContent = `- ${scene.name}`;
  if (changed) {
    fillSelect('between-i', n, 0);
    fillSelect('between-j', n, Math.min(1, n - 1));
    fillSelect('blend-a', n, 0);
    fillSelect('blend-b', n, Math.min(1, n - 1));
    fillSelect('blend-c', n, Math.min(2, n - 1));
    fillSelect('camera-from', n, 0);
    S.between = {i: 0, j: Math.min(1, n - 1), t: 0.5, method: 'direct'};
    S.blend = {verts: [0, Math.min(1, n - 1), Math.min(2, n - 1)], wa: 1 / 3, wb: 1 / 3, full: null};
    S.camera = {from: 0, az: 0, el: 0, dolly: 0, pan: [0, 0], focal: null, fixed: null};
    renderViewStrip();
  }
  renderSceneList();
  const calibrated = !!(scene.self_calibration && scene.self_calibration.ok);
  document.querySelector('input[name=mode][value=camera]').disabled = !calibrated;
  document.querySelector('input[name=mode][value=blend]').disabled = n < 3;
  if (view) {
    try {
      applyView(view);
    } catch (e) {
      showLinkError(e.message);
    }
  }
  if ((S.mode === 'camera' && !calibrated) || (S.mode === 'blend' && n < 3)) S.mode = 'between';
  viewChanged(false, false);
}
function renderViewStrip() {
  const box = $('views');
  box.textContent = '';
  S.scene.views.forEach((v, i) => {
    const img = el('img', {src: v.image_url, alt: '', loading: 'lazy', width: 96, height: 72});
    const b = el('button', {type: 'button', 'aria-pressed': 'false',
                            'aria-label': `Go to source view ${i} (${v.width}x${v.height}, key ${i})`},
                 img, el('span', {}, `view ${i}`));
    b.onclick = () => jumpToView(i);
    box.append(el('li', {}, b));
  });
}
function jumpToView(i) {
  if (!S.scene || i >= S.scene.views.length) return;
  const calibrated = S.scene.self_calibration && S.scene.self_calibration.ok;
  if (calibrated) {
    S.mode = 'camera';
    S.camera = {from: i, az: 0, el: 0, dolly: 0, pan: [0, 0], focal: S.camera.focal, fixed: null};
  } else {
    S.mode = 'between';
    const j = S.between.i === i ? S.between.j : S.between.i;
    S.between = {...S.between, i, j: j === i ? (i + 1) % S.scene.views.length : j, t: 0};
  }
  viewChanged(false);
}
async function deleteScene(name) {
  showError('upload-error', '');
  if (!confirm(`Delete scene "${name}"? This cannot be undone.`)) return;
  const r = await fetch(`/v1/scenes/${encodeURIComponent(name)}`, {method: 'DELETE', headers: authHeaders()});
  if (r.status !== 204) {
    showError('upload-error', `Could not delete "${name}": ${await apiError(r)}`);
    return;
  }
  $('upload-status').textContent = `Deleted scene "${name}".`;
  await loadScenes();
  if (S.scene && S.scene.name === name) {
    S.scene = null;
    if (S.scenes.length) await openScene(S.scenes[0].name, null);
  }
}

// ---- Upload: a scene tar, or photos packed into a tar here (an import job) ------------------------
function tarOf(files) {
  // POSIX ustar: a 512-byte header per file, the data padded to 512 bytes, two zero blocks.
  const enc = new TextEncoder();
  const blocks = [];
  const octal = (n, len) => n.toString(8).padStart(len - 1, '0') + '\0';
  for (const f of files) {
    const name = enc.encode(f.name);
    if (name.length > 99) throw new Error(`"${f.name}": file names above 99 bytes cannot go in a tar`);
    if (!/^[A-Za-z0-9._-]+$/.test(f.name)) throw new Error(`"${f.name}": accepted file names use A-Z a-z 0-9 . _ -`);
    const h = new Uint8Array(512);
    const put = (text, at) => h.set(enc.encode(text), at);
    h.set(name, 0);
    put(octal(0o644, 8), 100);
    put(octal(0, 8), 108);
    put(octal(0, 8), 116);
    put(octal(f.bytes.length, 12), 124);
    put(octal(Math.floor(Date.now() / 1000), 12), 136);
    put('        ', 148);
    put('0', 156);
    put('ustar\0', 257);
    put('00', 263);
    let sum = 0;
    h.forEach(b => { sum += b; });
    put(octal(sum, 7) + ' ', 148);
    blocks.push(h, f.bytes, new Uint8Array((512 - f.bytes.length % 512) % 512));
  }
  blocks.push(new Uint8Array(1024));
  return new Blob(blocks, {type: 'application/x-tar'});
}
function putScene(name, body) {
  return new Promise((resolve, reject) => {
    const x = new XMLHttpRequest();
    x.open('PUT', `/v1/scenes/${encodeURIComponent(name)}`);
    x.setRequestHeader('Content-Type', 'application/x-tar');
    for (const [k, v] of Object.entries(authHeaders())) x.setRequestHeader(k, v);
    const bar = $('upload-progress');
    x.upload.onprogress = e => {
      if (e.lengthComputable) {
        bar.value = e.loaded / e.total;
        $('upload-status').textContent = `Uploading: ${Math.round(100 * e.loaded / e.total)}% of ` +
          `${(e.total / 1e6).toFixed(1)} MB`;
      }
    };
    x.onload = () => resolve(x);
    x.onerror = () => reject(new Error('the upload failed (connection lost)'));
    x.send(body);
  });
}
function xhrError(x) {
  try {
    const j = JSON.parse(x.responseText);
    if (j.error) return `${j.error.message} [${x.status} ${j.error.code}]`;
  } catch (e) { /* not JSON */ }
  return `${x.status} ${x.statusText}`;
}
async function upload(ev) {
  ev.preventDefault();
  showError('upload-error', '');
  const name = $('upload-name').value.trim();
  const files = [...$('upload-files').files];
  const bar = $('upload-progress');
  try {
    if (!/^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$/.test(name)) {
      throw new Error('scene name: 1-64 characters of A-Z a-z 0-9 . _ -, starting with a letter or digit');
    }
    let body;
    const tars = files.filter(f => /\.tar$/i.test(f.name));
    if (tars.length === 1 && files.length === 1) {
      body = files[0];
    } else if (tars.length) {
      throw new Error('choose either one scene tar or 2-20 photos, not both');
    } else if (files.length >= 2 && files.length <= 20) {
      const read = await Promise.all(files.map(async f => ({name: f.name, bytes: new Uint8Array(await f.arrayBuffer())})));
      body = tarOf(read);
    } else {
      throw new Error(`choose one scene tar or 2-20 photos (${files.length} chosen)`);
    }
    if (S.scenes.some(s => s.name === name) &&
        !confirm(`Replace scene "${name}" with the upload? Its current version goes.`)) {
      return;
    }
    bar.hidden = false;
    bar.value = 0;
    const x = await putScene(name, body);
    if (x.status === 200 || x.status === 201) {
      bar.value = 1;
      $('upload-status').textContent = `Stored scene "${name}".`;
    } else if (x.status === 202) {
      await followJob(JSON.parse(x.responseText), x.getResponseHeader('Location'));
    } else {
      throw new Error(xhrError(x));
    }
    await loadScenes();
    await openScene(name, null);
  } catch (e) {
    bar.hidden = true;
    showError('upload-error', `Upload failed: ${e.message}`);
    $('upload-status').textContent = '';
  }
}
async function followJob(job, location) {
  const bar = $('upload-progress');
  const url = location || job.url || `/v1/jobs/${job.id}`;
  for (;;) {
    bar.value = job.progress;
    $('upload-status').textContent = `Importing the photos (job ${job.id}): ${job.state}, ` +
      `${job.stage} ${Math.round(100 * job.progress)}%${job.message ? ' - ' + job.message : ''}`;
    if (job.state === 'succeeded') return;
    if (job.state === 'failed') throw new Error(`the import failed: ${job.error ? job.error.message : 'no reason given'}`);
    await new Promise(resolve => setTimeout(resolve, 500));
    const r = await fetch(url);
    if (!r.ok) throw new Error(`job ${job.id}: ${await apiError(r)}`);
    job = await r.json();
  }
}

// ---- Controls ------------------------------------------------------------------------------------
// What moves while the user drags (kept small: it runs once per animation frame).
function updateLive() {
  if (S.mode === 'between') {
    $('between-t-out').textContent = Number(S.between.t).toFixed(2);
  } else if (S.mode === 'blend') {
    $('blend-wc').textContent = String(round(1 - S.blend.wa - S.blend.wb, 3));
    const p = padPoint(S.blend.wa, S.blend.wb);
    $('pad-dot').setAttribute('cx', p[0].toFixed(1));
    $('pad-dot').setAttribute('cy', p[1].toFixed(1));
  } else {
    $('camera-pose').textContent = describe(cameraView());
  }
}
function updateControls() {
  if (!S.scene) return;
  document.querySelectorAll('input[name=mode]').forEach(r => { r.checked = r.value === S.mode; });
  for (const m of ['between', 'blend', 'camera']) $(`panel-${m}`).hidden = m !== S.mode;
  $('stage').classList.toggle('camera', S.mode === 'camera');
  const b = S.between;
  $('between-i').value = String(b.i);
  $('between-j').value = String(b.j);
  $('between-method').value = b.method;
  if (document.activeElement !== $('between-t')) $('between-t').value = String(b.t);
  $('between-t-out').textContent = Number(b.t).toFixed(2);
  const [a, bb, c] = S.blend.verts;
  $('blend-a').value = String(a);
  $('blend-b').value = String(bb);
  $('blend-c').value = String(c);
  $('pad-a').textContent = `A: view ${a}`;
  $('pad-b').textContent = `B: view ${bb}`;
  $('pad-c').textContent = `C: view ${c}`;
  if (document.activeElement !== $('blend-wa')) $('blend-wa').value = String(round(S.blend.wa, 3));
  if (document.activeElement !== $('blend-wb')) $('blend-wb').value = String(round(S.blend.wb, 3));
  $('blend-wc').textContent = String(round(1 - S.blend.wa - S.blend.wb, 3));
  const p = padPoint(S.blend.wa, S.blend.wb);
  $('pad-dot').setAttribute('cx', p[0].toFixed(1));
  $('pad-dot').setAttribute('cy', p[1].toFixed(1));
  const cam = S.camera;
  $('camera-from').value = String(cam.from);
  const sc = S.scene.self_calibration;
  const calib = sc && sc.ok && sc.views.find(v => v.view === cam.from);
  $('camera-focal').placeholder = calib ? `${calib.focal_px.toFixed(1)} (self-calibrated)` : '';
  if (document.activeElement !== $('camera-focal')) $('camera-focal').value = cam.focal ? String(cam.focal) : '';
  $('camera-pose').textContent = cam.fixed ? 'Showing the link\'s camera pose; moving starts an orbit from view ' +
    `${cam.from}.` : describe(cameraView());
  document.querySelectorAll('#views button').forEach((btn, i) => {
    btn.setAttribute('aria-pressed', String(S.mode === 'camera' && cam.from === i && !cam.az && !cam.el &&
                                            !cam.dolly && !cam.pan[0] && !cam.pan[1] && !cam.fixed));
  });
}

document.querySelectorAll('input[name=mode]').forEach(r => r.addEventListener('change', () => {
  if (!r.checked || !S.scene) return;
  S.mode = r.value;
  viewChanged(false);
}));
$('between-i').onchange = e => { S.between.i = Number(e.target.value); viewChanged(false); };
$('between-j').onchange = e => { S.between.j = Number(e.target.value); viewChanged(false); };
$('between-method').onchange = e => { S.between.method = e.target.value; viewChanged(false); };
$('between-t').addEventListener('input', e => { S.between.t = Number(e.target.value); viewChanged(true); });
$('between-t').addEventListener('change', e => { S.between.t = Number(e.target.value); viewChanged(false); });
for (const [k, id] of [[0, 'blend-a'], [1, 'blend-b'], [2, 'blend-c']]) {
  $(id).onchange = e => { S.blend.verts[k] = Number(e.target.value); S.blend.full = null; viewChanged(false); };
}
for (const [k, id] of [['wa', 'blend-wa'], ['wb', 'blend-wb']]) {
  $(id).addEventListener('input', e => {
    const x = Number(e.target.value);
    if (!Number.isFinite(x) || e.target.value === '') return;
    S.blend[k] = x;
    S.blend.full = null;
    viewChanged(false);
  });
}
$('camera-from').onchange = e => {
  S.camera = {...S.camera, from: Number(e.target.value), az: 0, el: 0, dolly: 0, pan: [0, 0], fixed: null};
  viewChanged(false);
};
$('camera-focal').addEventListener('change', e => {
  const x = Number(e.target.value);
  if (e.target.value === '') S.camera.focal = null;
  else if (!Number.isFinite(x) || x <= 0) {
    showError('error', `Focal length: "${e.target.value}" is not a positive number of pixels`);
    return;
  } else S.camera.focal = x;
  if (S.camera.fixed && S.camera.fixed.camera) {
    S.camera.fixed = {camera: {...S.camera.fixed.camera, focal_px: S.camera.focal || undefined}};
  }
  viewChanged(false);
});
$('camera-reset').onclick = () => {
  S.camera = {from: S.camera.from, az: 0, el: 0, dolly: 0, pan: [0, 0], focal: null, fixed: null};
  viewChanged(false);
};
document.querySelectorAll('.ov').forEach(c => c.addEventListener('change', () => {
  S.overlays = [...document.querySelectorAll('.ov:checked')].map(e => e.value);
  viewChanged(false);
}));

// The blend pad: barycentric coordinates of the dot in the triangle A B C.
const PAD = [[100, 14], [14, 166], [186, 166]];
function padPoint(wa, wb) {
  const wc = 1 - wa - wb;
  return [0, 1].map(k => wa * PAD[0][k] + wb * PAD[1][k] + wc * PAD[2][k]);
}
function padWeights(x, y) {
  const [[x1, y1], [x2, y2], [x3, y3]] = PAD;
  const d = (y2 - y3) * (x1 - x3) + (x3 - x2) * (y1 - y3);
  const wa = ((y2 - y3) * (x - x3) + (x3 - x2) * (y - y3)) / d;
  const wb = ((y3 - y1) * (x - x3) + (x1 - x3) * (y - y3)) / d;
  return [wa, wb];
}
{
  const pad = $('blend-pad');
  let down = false;
  const move = e => {
    const r = pad.getBoundingClientRect();
    const x = Math.min(200, Math.max(0, (e.clientX - r.left) * 200 / r.width));
    const y = Math.min(180, Math.max(0, (e.clientY - r.top) * 180 / r.height));
    [S.blend.wa, S.blend.wb] = padWeights(x, y).map(w => round(w, 3));
    S.blend.full = null;
    inputChanged();
  };
  pad.addEventListener('pointerdown', e => { down = true; dragging = true; pad.setPointerCapture(e.pointerId); move(e); });
  pad.addEventListener('pointermove', e => { if (down) move(e); });
  const up = () => { if (!down) return; down = false; dragging = false; viewChanged(false); };
  pad.addEventListener('pointerup', up);
  pad.addEventListener('pointercancel', up);
}

// ---- Camera mode: orbit, dolly, pan --------------------------------------------------------------
const ORBIT_DEG_PER_WIDTH = 60;   // A drag across the whole view turns the camera this far.
const PAN_PER_WIDTH = 0.5;        // ... or moves it this many scene units.
const DOLLY_PER_WHEEL_PX = 0.001;
const KEY_STEP = {move: 0.04, deg: 2};
function liveCamera() {
  // Leaving a link's fixed camera pose: continue as an orbit from its reference view.
  if (S.camera.fixed) S.camera.fixed = null;
  return S.camera;
}
function orbitBy(dx, dy) {
  const c = liveCamera();
  c.az -= dx;
  c.el = Math.max(-85, Math.min(85, c.el + dy));
}
function panBy(dx, dy) {
  const c = liveCamera();
  c.pan = [c.pan[0] - dx, c.pan[1] - dy];
}
function dollyBy(d) {
  const c = liveCamera();
  c.dolly = Math.max(-1000, Math.min(1000, c.dolly + d));
}
{
  const stage = $('stage');
  const pointers = new Map();
  let button = 0;
  let last = null;   // {x, y, dist} of the gesture at the previous event
  const gesture = () => {
    const ps = [...pointers.values()];
    const x = ps.reduce((a, p) => a + p.x, 0) / ps.length;
    const y = ps.reduce((a, p) => a + p.y, 0) / ps.length;
    const dist = ps.length >= 2 ? Math.hypot(ps[0].x - ps[1].x, ps[0].y - ps[1].y) : 0;
    return {x, y, dist, n: ps.length};
  };
  stage.addEventListener('pointerdown', e => {
    if (S.mode !== 'camera' || !S.scene) return;
    e.preventDefault();
    stage.focus({preventScroll: true});
    stage.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, {x: e.clientX, y: e.clientY});
    if (pointers.size === 1) button = e.shiftKey ? 2 : e.button;
    last = gesture();
    dragging = true;
    stage.classList.add('dragging');
  });
  stage.addEventListener('pointermove', e => {
    if (!pointers.has(e.pointerId)) return;
    pointers.set(e.pointerId, {x: e.clientX, y: e.clientY});
    const g = gesture();
    if (!last || g.n !== last.n) { last = g; return; }
    const w = stage.clientWidth || 1;
    const dx = (g.x - last.x) / w;
    const dy = (g.y - last.y) / w;
    if (g.n >= 2) {
      panBy(dx * PAN_PER_WIDTH, dy * PAN_PER_WIDTH);
      if (last.dist > 0) dollyBy(Math.log(g.dist / last.dist) * 0.8);
    } else if (button === 2) {
      panBy(dx * PAN_PER_WIDTH, dy * PAN_PER_WIDTH);
    } else {
      orbitBy(dx * ORBIT_DEG_PER_WIDTH, dy * ORBIT_DEG_PER_WIDTH);
    }
    last = g;
    if (dx || dy || g.n >= 2) inputChanged();
  });
  const end = e => {
    if (!pointers.delete(e.pointerId)) return;
    last = pointers.size ? gesture() : null;
    if (!pointers.size) {
      dragging = false;
      stage.classList.remove('dragging');
      viewChanged(false);
    }
  };
  stage.addEventListener('pointerup', end);
  stage.addEventListener('pointercancel', end);
  stage.addEventListener('contextmenu', e => { if (S.mode === 'camera') e.preventDefault(); });
  stage.addEventListener('wheel', e => {
    if (S.mode !== 'camera' || !S.scene) return;
    e.preventDefault();
    const px = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaMode === 2 ? e.deltaY * 400 : e.deltaY;
    dollyBy(-px * DOLLY_PER_WHEEL_PX);
    inputChanged();
  }, {passive: false});
}
document.addEventListener('keydown', e => {
  if (!S.scene || e.ctrlKey || e.metaKey || e.altKey) return;
  const t = e.target;
  if (t && (t.isContentEditable || ['INPUT', 'SELECT', 'TEXTAREA'].includes(t.tagName))) return;
  if (/^[0-9]$/.test(e.key)) {
    const i = Number(e.key);
    if (i < S.scene.views.length) { e.preventDefault(); jumpToView(i); }
    return;
  }
  if (S.mode !== 'camera') return;
  const k = e.key.length === 1 ? e.key.toLowerCase() : e.key;
  const m = KEY_STEP.move;
  const actions = {
    w: () => dollyBy(m), s: () => dollyBy(-m), a: () => panBy(m, 0), d: () => panBy(-m, 0),
    r: () => panBy(0, m), f: () => panBy(0, -m),
    ArrowLeft: () => orbitBy(-KEY_STEP.deg, 0), ArrowRight: () => orbitBy(KEY_STEP.deg, 0),
    ArrowUp: () => orbitBy(0, -KEY_STEP.deg), ArrowDown: () => orbitBy(0, KEY_STEP.deg),
  };
  if (!actions[k]) return;
  e.preventDefault();
  actions[k]();
  viewChanged(true);
});

// ---- Camera paths: keyframes, preview, MP4, JSON -------------------------------------------------
function renderKeyframes() {
  const box = $('keyframes');
  box.textContent = '';
  $('path-empty').hidden = S.keyframes.length > 0;
  S.keyframes.forEach((k, i) => {
    const last = i === S.keyframes.length - 1;
    const btn = (text, label, fn, disabled = false) => {
      const b = el('button', {type: 'button', class: 'secondary', 'aria-label': label}, text);
      b.disabled = disabled;
      b.onclick = fn;
      return b;
    };
    const hold = el('input', {type: 'number', min: '0.05', step: '0.5', value: String(k.hold),
                              'aria-label': `Seconds from keyframe ${i + 1} to the next`});
    hold.disabled = last;
    hold.onchange = () => {
      const x = Number(hold.value);
      if (Number.isFinite(x) && x > 0) k.hold = x;
      else hold.value = String(k.hold);
    };
    const row = el('div', {class: 'kf'},
      el('span', {class: 'kf-label'}, `${describe(k.view)}`),
      btn('Go', `Show keyframe ${i + 1}`, () => {
        try {
          applyView(k.view);
          viewChanged(false);
        } catch (e) {
          showError('movie-error', `Keyframe ${i + 1}: ${e.message}`);
        }
      }),
      btn('↑', `Move keyframe ${i + 1} up`, () => moveKeyframe(i, -1), i === 0),
      btn('↓', `Move keyframe ${i + 1} down`, () => moveKeyframe(i, 1), last),
      btn('✕', `Delete keyframe ${i + 1}`, () => { S.keyframes.splice(i, 1); renderKeyframes(); }),
      el('label', {}, 's to next ', hold));
    box.append(el('li', {}, row));
  });
}
function moveKeyframe(i, d) {
  const k = S.keyframes;
  [k[i], k[i + d]] = [k[i + d], k[i]];
  renderKeyframes();
}
function movieRequest(scale, fps) {
  if (S.keyframes.length < 2) throw new Error('a path needs at least two keyframes');
  let time = 0;
  const keyframes = S.keyframes.map(k => {
    const kf = {time: round(time, 3), view: k.view};
    time += k.hold;
    return kf;
  });
  const size = viewSize(S.keyframes[0].view, scale);
  return {width: size.width, height: size.height, fps, keyframes, background: [32, 32, 32]};
}
let movieBusy = false;
async function makeMovie(preview) {
  showError('movie-error', '');
  if (movieBusy) return;
  const bar = $('movie-progress');
  const status = $('movie-status');
  let body;
  try {
    const fps = Number($('path-fps').value);
    if (!Number.isFinite(fps) || fps <= 0 || fps > 120) throw new Error('fps: a number in (0, 120]');
    body = preview ? movieRequest(0.25, Math.min(fps, 12)) : movieRequest(Number($('path-size').value), fps);
  } catch (e) {
    showError('movie-error', `Cannot make the movie: ${e.message}`);
    return;
  }
  const last = body.keyframes[body.keyframes.length - 1].time;
  const frames = Math.round(last * body.fps) + 1;
  // The server answers when the whole movie is encoded: the bar follows an estimate from the
  // last still frame's time, scaled by the frame area, until the answer starts.
  const full = viewSize(S.keyframes[0].view);
  const perFrame = Math.max(20, (S.lastStillMs || 100) * body.width * body.height / (full.width * full.height));
  const estimate = frames * perFrame;
  const what = preview ? 'preview' : 'movie';
  movieBusy = true;
  $('path-movie').disabled = $('path-preview').disabled = true;
  bar.hidden = false;
  bar.value = 0;
  const t0 = performance.now();
  const tick = setInterval(() => {
    const s = (performance.now() - t0) / 1000;
    bar.value = Math.min(0.9, s * 1000 / estimate * 0.9);
    status.textContent = `Rendering the ${what}: ${frames} frames of ${body.width}x${body.height} on the ` +
      `server, ${s.toFixed(1)} s (about ${(estimate / 1000).toFixed(0)} s expected)`;
  }, 200);
  try {
    const r = await fetch(`/v1/scenes/${encodeURIComponent(S.scene.name)}/movie`, {
      method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
    clearInterval(tick);
    if (!r.ok) throw new Error(await apiError(r));
    const total = Number(r.headers.get('Content-Length')) || 0;
    const reader = r.body.getReader();
    const chunks = [];
    let got = 0;
    for (;;) {
      const {done, value} = await reader.read();
      if (done) break;
      chunks.push(value);
      got += value.length;
      if (total) bar.value = 0.9 + 0.1 * got / total;
      status.textContent = `Downloading the ${what}: ${(got / 1e6).toFixed(2)} MB`;
    }
    const blob = new Blob(chunks, {type: 'video/mp4'});
    bar.value = 1;
    const secs = ((performance.now() - t0) / 1000).toFixed(1);
    const url = URL.createObjectURL(blob);
    if (preview) {
      const v = $('preview');
      if (v.src) URL.revokeObjectURL(v.src);
      v.src = url;
      v.hidden = false;
      v.play().catch(() => {});
      status.textContent = `Preview: ${frames} frames at ${body.fps} fps, ${body.width}x${body.height}, ${secs} s.`;
    } else {
      const a = el('a', {href: url, download: `${S.scene.name}-path.mp4`});
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(url), 60000);
      status.textContent = `Movie: ${frames} frames at ${body.fps} fps, ${body.width}x${body.height}, ` +
        `${(blob.size / 1e6).toFixed(2)} MB in ${secs} s (${S.scene.name}-path.mp4).`;
    }
  } catch (e) {
    bar.hidden = true;
    status.textContent = '';
    showError('movie-error', `The ${what} failed: ${e.message}`);
  } finally {
    clearInterval(tick);
    movieBusy = false;
    $('path-movie').disabled = $('path-preview').disabled = false;
  }
}
$('key-add').onclick = () => {
  const view = currentView();
  if (!view) return;
  S.keyframes.push({view: JSON.parse(JSON.stringify(view)), hold: 2});
  renderKeyframes();
  $('movie-status').textContent = `Keyframe ${S.keyframes.length} added: ${describe(view)}.`;
};
$('path-preview').onclick = () => makeMovie(true);
$('path-movie').onclick = () => makeMovie(false);
// Saved as the movie request itself (proto/movie_request.schema.json): it can be posted as it is
// or given to `sparseview movie --path`.
$('path-save').onclick = () => {
  showError('movie-error', '');
  let body;
  try {
    body = movieRequest(Number($('path-size').value), Number($('path-fps').value));
  } catch (e) {
    showError('movie-error', `Cannot save the path: ${e.message}`);
    return;
  }
  const url = URL.createObjectURL(new Blob([JSON.stringify(body, null, 2) + '\n'], {type: 'application/json'}));
  const a = el('a', {href: url, download: `${S.scene.name}-path.json`});
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 60000);
};
$('path-load').addEventListener('change', async e => {
  showError('movie-error', '');
  const f = e.target.files[0];
  e.target.value = '';
  if (!f) return;
  try {
    let p;
    try {
      p = JSON.parse(await f.text());
    } catch (err) {
      throw new Error(`not JSON (${err.message})`);
    }
    if (!p || typeof p !== 'object' || !Array.isArray(p.keyframes)) {
      throw new Error('expected a camera path {"keyframes": [{"time", "view"}, ...]}');
    }
    const accepted = ['width', 'height', 'fps', 'keyframes', 'sources', 'method', 'crf', 'background'];
    for (const k of Object.keys(p)) {
      if (!accepted.includes(k)) throw new Error(`unknown field "${k}" (accepted: ${accepted.join(', ')})`);
    }
    const keys = p.keyframes.map((k, i) => {
      if (!k || typeof k.time !== 'number' || !k.view || typeof k.view !== 'object') {
        throw new Error(`keyframes[${i}]: expected {"time": seconds, "view": {...}}`);
      }
      if (i && k.time <= p.keyframes[i - 1].time) throw new Error(`keyframes[${i}]: times must increase`);
      return {view: k.view, time: k.time};
    });
    const saved = {mode: S.mode, between: {...S.between}, camera: {...S.camera}, blend: {...S.blend}};
    keys.forEach((k, i) => {
      try {
        applyView(k.view);
      } catch (err) {
        throw new Error(`keyframes[${i}]: ${err.message}`);
      }
    });
    Object.assign(S, saved);
    S.keyframes = keys.map((k, i) => ({view: k.view, hold: i + 1 < keys.length ? round(keys[i + 1].time - k.time, 3) : 2}));
    if (p.fps) $('path-fps').value = String(p.fps);
    renderKeyframes();
    $('movie-status').textContent = `Loaded ${keys.length} keyframes from ${f.name}.`;
  } catch (err) {
    showError('movie-error', `Could not load ${f.name}: ${err.message}`);
  }
});

// ---- Start ---------------------------------------------------------------------------------------
$('upload').addEventListener('submit', upload);
window.addEventListener('hashchange', () => { openLink(); });
// What the browser tests read (tests/js/viewer_test.mjs): the frame loop's counters and the last
// frame shown.
window.sparseview = {
  get stats() { return loop.stats; },
  get lastShown() { return loop.lastShown; },
  get state() { return S; },
  interactive: INTERACTIVE,
  interactiveRequest,
};
renderKeyframes();
(async () => {
  try {
    await loadScenes();
  } catch (e) {
    showError('error', `Could not list the scenes: ${e.message}`);
    $('scenes').textContent = '';
    return;
  }
  await openLink();
})();
