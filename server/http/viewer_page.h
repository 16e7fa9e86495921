// The page GET / serves: a minimal browser viewer over API v1 (no build step, no external
// scripts). It lists the stored scenes, shows a scene's source views, and renders any view from
// the others through POST /v1/scenes/{name}/render with that view's own points as seeds (GET
// .../views/{i}/seeds), next to the real image, with the Server-Timing stages and optional
// overlays.
#pragma once

namespace sv::server {

inline constexpr const char* kViewerPage = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>sparseview</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{font:14px system-ui,sans-serif;margin:1.5em;color:#222;background:#fafafa}
h1{font-size:1.3em;margin:0 0 .2em} .muted{color:#666}
#scenes button,#views button{margin:.2em .4em .2em 0}
.row{display:flex;gap:1em;flex-wrap:wrap;margin-top:1em}
figure{margin:0} figure img{max-width:46vw;border:1px solid #ccc;background:
repeating-conic-gradient(#ddd 0 25%,#fff 0 50%) 0 0/16px 16px}
figcaption{color:#555;margin-top:.3em} pre{background:#eee;padding:.5em;overflow:auto}
</style></head><body>
<h1>sparseview</h1>
<div class="muted">Novel views from a few uncalibrated photographs. API: <code>/v1/scenes</code>,
<code>/healthz</code>, <code>/readyz</code>, <code>/metrics</code>.</div>
<h2>Scenes</h2><div id="scenes" class="muted">loading...</div>
<div id="scene" hidden>
<h2 id="title"></h2>
<div>Render view <span id="views"></span> from the other views, with overlays:
<label><input type="checkbox" value="triangles" class="ov">triangles</label>
<label><input type="checkbox" value="gaps" class="ov">gaps</label>
<label><input type="checkbox" value="uncertainty" class="ov">uncertainty</label>
<label><input type="checkbox" value="epipolar" class="ov">epipolar</label></div>
<div class="row"><figure><img id="real" alt=""><figcaption id="realcap"></figcaption></figure>
<figure><img id="novel" alt=""><figcaption id="novelcap"></figcaption></figure></div>
<pre id="timing" hidden></pre></div>
<script>
const $ = id => document.getElementById(id);
let current = null;
async function loadScenes() {
  const r = await fetch('/v1/scenes'); const j = await r.json();
  const box = $('scenes'); box.textContent = '';
  if (!j.scenes.length) { box.textContent = 'No scenes stored. PUT a scene tar to /v1/scenes/NAME.'; return; }
  for (const s of j.scenes) {
    const b = document.createElement('button');
    b.textContent = `${s.name} (${s.views} views, ${s.points} points)`;
    b.onclick = () => openScene(s.name); box.appendChild(b);
  }
  openScene(j.scenes[0].name);
}
async function openScene(name) {
  const r = await fetch('/v1/scenes/' + name); const s = await r.json();
  current = s; $('scene').hidden = false;
  $('title').textContent = `${name}: ${s.views.length} views, ${s.points} points`;
  const v = $('views'); v.textContent = '';
  s.views.forEach((view, i) => {
    const b = document.createElement('button'); b.textContent = i;
    b.onclick = () => renderView(i); v.appendChild(b);
  });
  renderView(0);
}
async function renderView(i) {
  const name = current.name;
  $('real').src = `/v1/scenes/${name}/views/${i}/image`;
  $('realcap').textContent = `view ${i} (the real image)`;
  $('novelcap').textContent = 'rendering...';
  const seeds = await (await fetch(`/v1/scenes/${name}/views/${i}/seeds`)).json();
  const overlay = [...document.querySelectorAll('.ov:checked')].map(e => e.value);
  const body = Object.assign(seeds, {format: 'jpeg', overlay, background: [255, 255, 255]});
  const t0 = performance.now();
  const r = await fetch(`/v1/scenes/${name}/render`, {method: 'POST',
    headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
  if (!r.ok) { const e = await r.json(); $('novelcap').textContent = 'error: ' + e.error.message; return; }
  const blob = await r.blob();
  const ms = Math.round(performance.now() - t0);
  const img = $('novel');
  img.onload = () => $('novelcap').textContent = `view ${i} rendered from views ` +
    `${seeds.sources.join(', ')} (${seeds.seeds.length} seeds), ${img.naturalWidth}x` +
    `${img.naturalHeight}, ${ms} ms in the browser`;
  img.onerror = () => $('novelcap').textContent = 'error: the browser could not decode the image';
  img.src = URL.createObjectURL(blob);
  $('timing').hidden = false;
  $('timing').textContent = 'Server-Timing: ' + (r.headers.get('Server-Timing') || '') +
    '\nTriangles: ' + (r.headers.get('X-Sparseview-Triangles') || '') +
    ' (sources drawn: ' + (r.headers.get('X-Sparseview-Sources') || '') + ')';
}
document.querySelectorAll('.ov').forEach(e => e.onchange = () => current && renderView(
  Number(($('realcap').textContent.match(/view (\d+)/) || [0, 0])[1])));
loadScenes().catch(e => $('scenes').textContent = 'error: ' + e);
</script></body></html>
)HTML";

}  // namespace sv::server
