// Drives the browser viewer (GET /, server/viewer) in Debian's Chromium (headless, playwright-core
// over the DevTools protocol; no browser download) against a running `sparseview serve` with its
// demo scene, and prints what it measured as one JSON line; tests/server/viewer_browser_test.cc
// starts the server, runs each scenario and checks the figures:
//   node tests/js/viewer_test.mjs URL SCENARIO OUT_DIR
// Scenarios: link, slider, blend, drag, fps, path, badlinks, mobile, upload, axe, screenshot. The render
// requests in flight are counted here from the browser's own network events (not from the page's
// counters), frames shown from the <img> element's src changes, images compared by SHA-256.
import { chromium } from 'playwright-core';
import { createRequire } from 'node:module';
import { mkdirSync, readFileSync, readdirSync } from 'node:fs';
import { join } from 'node:path';

const [base, scenario, outDir] = process.argv.slice(2);
if (!base || !scenario || !outDir) {
  console.error('usage: node viewer_test.mjs URL SCENARIO OUT_DIR');
  process.exit(2);
}
mkdirSync(outDir, {recursive: true});
const require = createRequire(import.meta.url);
const axePath = require.resolve('axe-core/axe.min.js');

const browser = await chromium.launch({
  executablePath: process.env.SPARSEVIEW_BROWSER || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});

// A page with the network watch: render requests in flight now and at most, page errors.
async function open(contextOptions = {}) {
  const context = await browser.newContext({viewport: {width: 1280, height: 900}, acceptDownloads: true,
                                            ...contextOptions});
  const page = await context.newPage();
  const net = {inFlight: 0, maxInFlight: 0, renders: 0, interactive: 0, finished: 0, finishedAt: [], errors: []};
  const isRender = req => req.method() === 'POST' && /\/v1\/scenes\/[^/]+\/render$/.test(new URL(req.url()).pathname);
  page.on('request', req => {
    if (!isRender(req)) return;
    net.renders++;
    if ((req.postDataJSON() || {}).interactive === true) net.interactive++;
    net.inFlight++;
    net.maxInFlight = Math.max(net.maxInFlight, net.inFlight);
  });
  const done = req => {
    if (!isRender(req)) return;
    net.inFlight--;
    net.finished++;
    net.finishedAt.push(Date.now());
  };
  page.on('requestfinished', done);
  page.on('requestfailed', done);
  page.on('pageerror', e => net.errors.push(e.message));
  return {context, page, net};
}
async function goto(page, fragment) {
  await page.goto(`${base}/${fragment}`);
}
// Waits for a still frame of `match` (a predicate on the view, run in the page) to be shown.
async function waitStill(page, match = 'true', timeout = 30000) {
  await page.waitForFunction(`(() => { const s = window.sparseview && window.sparseview.lastShown;
    if (!s || s.interactive) return false; const view = s.view; return (${match}); })()`,
  null, {timeout});
  return page.evaluate(() => window.sparseview.lastShown);
}
// SHA-256 of the image the page shows (the bytes of its blob URL).
async function frameHash(page) {
  return page.evaluate(async () => {
    const src = document.getElementById('frame').src;
    const bytes = await (await fetch(src)).arrayBuffer();
    const d = new Uint8Array(await crypto.subtle.digest('SHA-256', bytes));
    return [...d].map(b => b.toString(16).padStart(2, '0')).join('');
  });
}
async function renderHash(page, body) {
  return page.evaluate(async b => {
    const r = await fetch('/v1/scenes/demo/render', {method: 'POST', headers: {'Content-Type': 'application/json'},
                                                     body: JSON.stringify(b)});
    const bytes = await r.arrayBuffer();
    const d = new Uint8Array(await crypto.subtle.digest('SHA-256', bytes));
    return {status: r.status, hash: [...d].map(x => x.toString(16).padStart(2, '0')).join('')};
  }, body);
}
// Counts the frames put on screen: changes of the <img>'s src, with their times.
async function watchFrames(page) {
  await page.evaluate(() => {
    window.__shown = [];
    new MutationObserver(() => window.__shown.push(performance.now()))
      .observe(document.getElementById('frame'), {attributes: true, attributeFilter: ['src']});
  });
}
async function setSlider(page, t) {
  await page.$eval('#between-t', (e, v) => {
    e.value = String(v);
    e.dispatchEvent(new Event('input', {bubbles: true}));
    e.dispatchEvent(new Event('change', {bubbles: true}));
  }, t);
}
async function visible(page, selector) {
  return page.$eval(selector, e => {
    const r = e.getBoundingClientRect();
    return !e.hidden && r.width > 0 && r.height > 0 && getComputedStyle(e).visibility !== 'hidden';
  });
}
async function runAxe(page) {
  await page.addScriptTag({path: axePath});
  return page.evaluate(async () => {
    const r = await window.axe.run(document, {
      runOnly: {type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa', 'wcag22aa', 'best-practice']},
      resultTypes: ['violations'],
    });
    return {violations: r.violations.map(v => ({id: v.id, impact: v.impact, help: v.help,
                                                 nodes: v.nodes.map(n => n.target.join(' ')).slice(0, 5)})),
            passes: r.passes.length, checked: r.passes.map(p => p.id)};
  });
}
const fromB64url = s => JSON.parse(Buffer.from(s.replace(/-/g, '+').replace(/_/g, '/'), 'base64').toString('utf8'));

const scenarios = {
  // Opening #scene=demo&between=0,1&t=0.5 shows that view: the same bytes as a render of it.
  async link() {
    const {page, net} = await open();
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    const shown = await waitStill(page, 'view.between && view.between[0] === 0 && view.between[1] === 1 && view.t === 0.5');
    const hash = await frameHash(page);
    const direct = await renderHash(page, {view: {between: [0, 1], t: 0.5}, width: 768, height: 576,
                                           format: 'jpeg', quality: 90, background: [32, 32, 32]});
    const view0 = await renderHash(page, {view: {between: [0, 1], t: 0}, width: 768, height: 576,
                                          format: 'jpeg', quality: 90, background: [32, 32, 32]});
    const first = {hashAfter: await page.evaluate(() => location.hash),
                   slider: await page.$eval('#between-t', e => e.value),
                   caption: await page.$eval('#caption', e => e.textContent),
                   timing: await page.$eval('#server-timing', e => e.textContent),
                   triangles: await page.$eval('#triangles', e => e.textContent),
                   error: await page.$eval('#error', e => (e.hidden ? '' : e.textContent))};
    // The rectified link: view morphing, another frame than the direct one.
    await goto(page, '#scene=demo&between=0,1&t=0.5&method=rectified');
    await page.reload();
    const rectified = await waitStill(page, 'view.method === "rectified"');
    const rectifiedHash = await frameHash(page);
    const rectifiedMethod = await page.$eval('#between-method', e => e.value);
    return {shown, hash, direct, view0, rectified: rectified.view, rectifiedHash, rectifiedMethod, ...first, net};
  },
  // 10 slider positions: 10 different stills; then a fast sweep: still one request at most.
  async slider() {
    const {page, net} = await open();
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    await waitStill(page);
    const historyBefore = await page.evaluate(() => history.length);
    const positions = [-0.5, -0.28, -0.06, 0.17, 0.39, 0.61, 0.83, 1.06, 1.28, 1.5];
    const hashes = [];
    const fragments = [];
    for (const t of positions) {
      await setSlider(page, t);
      await waitStill(page, `view.between && view.t === ${t}`);
      hashes.push(await frameHash(page));
      fragments.push(await page.evaluate(() => location.hash));
    }
    const stepped = {renders: net.renders, maxInFlight: net.maxInFlight};
    // The sweep: 41 positions 5 ms apart (faster than frames come), then the user lets go.
    const before = net.renders;
    await page.$eval('#between-t', async e => {
      for (let k = 0; k <= 40; ++k) {
        e.value = String(Math.round((-0.5 + k * 0.05) * 100) / 100);
        e.dispatchEvent(new Event('input', {bubbles: true}));
        await new Promise(resolve => setTimeout(resolve, 5));
      }
      e.dispatchEvent(new Event('change', {bubbles: true}));
    });
    const last = await waitStill(page, 'view.between && view.t === 1.5');
    await page.waitForTimeout(500);
    const stats = await page.evaluate(() => ({...window.sparseview.stats, frames: undefined}));
    return {positions, hashes, distinct: new Set(hashes).size, fragments, stepped,
            sweep: {inputs: 41, renders: net.renders - before, last}, historyBefore, historyAfter: await page.evaluate(() => history.length),
            maxInFlight: net.maxInFlight, pageStats: stats, net};
  },
  // The blend pad: dragging the dot to a corner gives that view all the weight; the middle of
  // the opposite edge extrapolates (negative weight); the fragment follows.
  async blend() {
    const {page, net} = await open();
    await goto(page, '#scene=demo&blend=0.2,0.3,0.5');
    const linked = await waitStill(page, 'view.blend !== undefined');
    const linkedHash = await frameHash(page);
    await page.locator('#blend-pad').scrollIntoViewIfNeeded();
    const pad = await page.$eval('#blend-pad', e => { const r = e.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; });
    const at = (x, y) => [pad.x + x * pad.w / 200, pad.y + y * pad.h / 180];
    await page.mouse.move(...at(100, 115));
    await page.mouse.down();
    await page.mouse.move(...at(100, 14), {steps: 8});
    await page.mouse.up();
    const corner = await waitStill(page, 'view.blend && view.blend[0] > 0.99');
    const cornerFragment = await page.evaluate(() => location.hash);
    await page.mouse.move(...at(100, 115));
    await page.mouse.down();
    await page.mouse.move(...at(100, 178), {steps: 8});
    await page.mouse.up();
    const beyond = await waitStill(page, 'view.blend && view.blend[0] < 0');
    await page.fill('#blend-wa', '0.6');
    const typed = await waitStill(page, 'view.blend && view.blend[0] === 0.6');
    return {linked: linked.view, linkedHash, corner: corner.view, cornerHash: await frameHash(page), cornerFragment,
            beyond: beyond.view, typed: typed.view, wc: await page.$eval('#blend-wc', e => e.textContent),
            error: await page.$eval('#error', e => (e.hidden ? '' : e.textContent)), maxInFlight: net.maxInFlight};
  },
  // A drag in camera mode changes the view and the fragment.
  async drag() {
    const {page, net} = await open();
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    await waitStill(page);
    await page.check('input[name=mode][value=camera]');
    const start = await waitStill(page, 'view.orbit !== undefined');
    const startHash = await frameHash(page);
    const startFragment = await page.evaluate(() => location.hash);
    const box = await page.$eval('#stage', e => { const r = e.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; });
    await page.mouse.move(box.x + box.w / 2, box.y + box.h / 2);
    await page.mouse.down();
    for (let k = 1; k <= 20; ++k) {
      await page.mouse.move(box.x + box.w / 2 + k * 6, box.y + box.h / 2 + k * 2);
      await page.waitForTimeout(15);
    }
    await page.mouse.up();
    const end = await waitStill(page, 'view.orbit && view.orbit.azimuth_deg');
    const endHash = await frameHash(page);
    const endFragment = await page.evaluate(() => location.hash);
    const camera = new URLSearchParams(endFragment.slice(1)).get('camera');
    // The fragment is a link: opening it in a fresh page shows the same frame.
    const again = await open();
    await goto(again.page, endFragment);
    await waitStill(again.page, 'view.orbit !== undefined');
    const reopenedHash = await frameHash(again.page);
    // Keys: W moves forward (dolly), 2 jumps to source view 2.
    await page.focus('#stage');
    await page.keyboard.press('w');
    const dollied = await waitStill(page, 'view.orbit && view.orbit.dolly > 0');
    await page.keyboard.press('2');
    const jumped = await waitStill(page, 'view.orbit && view.orbit.from === 2 && !view.orbit.azimuth_deg');
    // Wheel dollies back; right-drag pans.
    await page.mouse.move(box.x + box.w / 2, box.y + box.h / 2);
    await page.mouse.wheel(0, 200);
    const wheeled = await waitStill(page, 'view.orbit && view.orbit.dolly < 0');
    await page.mouse.down({button: 'right'});
    await page.mouse.move(box.x + box.w / 2 + 60, box.y + box.h / 2, {steps: 6});
    await page.mouse.up({button: 'right'});
    const panned = await waitStill(page, 'view.orbit && view.orbit.pan && view.orbit.pan[0] !== 0');
    await page.fill('#camera-focal', '500');
    await page.press('#camera-focal', 'Enter');
    const focal = await waitStill(page, 'view.orbit && view.orbit.focal_px === 500');
    return {start, end, startHash, endHash, reopenedHash, startFragment, endFragment,
            cameraSpec: camera ? fromB64url(camera) : null, dollied: dollied.view, jumped: jumped.view,
            wheeled: wheeled.view, panned: panned.view, focal: focal.view,
            error: await page.$eval('#error', e => (e.hidden ? '' : e.textContent)), maxInFlight: net.maxInFlight};
  },
  // Interactive frames per second while dragging across the demo scene for 4 s.
  async fps() {
    const {page, net} = await open();
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    await waitStill(page);
    await page.check('input[name=mode][value=camera]');
    await waitStill(page, 'view.orbit !== undefined');
    await watchFrames(page);
    const box = await page.$eval('#stage', e => { const r = e.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; });
    const cx = box.x + box.w / 2;
    const cy = box.y + box.h / 2;
    // Mouse events through the DevTools protocol at 60 Hz, not awaited one by one (an awaited
    // move costs a round trip, which on a loaded machine is slower than the frames).
    const cdp = await page.context().newCDPSession(page);
    const mouse = (type, x, y) => cdp.send('Input.dispatchMouseEvent', {type, x, y, button: 'left',
      buttons: type === 'mouseReleased' ? 0 : 1, clickCount: 1});
    await mouse('mousePressed', cx, cy);
    const t0 = await page.evaluate(() => performance.now());
    const requests0 = net.renders;
    const interactive0 = net.interactive;
    const wall0 = Date.now();
    let k = 0;
    const sent = [];
    while (Date.now() - wall0 < 4000) {
      // Back and forth across a quarter of the view (about +-15 degrees of azimuth).
      const phase = (k++ % 120) / 120;
      sent.push(mouse('mouseMoved', cx + box.w * 0.25 * Math.sin(2 * Math.PI * phase),
                      cy + box.h * 0.05 * Math.cos(2 * Math.PI * phase)));
      await new Promise(resolve => setTimeout(resolve, 16));
    }
    await Promise.all(sent);
    const t1 = await page.evaluate(() => performance.now());
    await mouse('mouseReleased', cx, cy);
    const shown = await page.evaluate(([a, b]) => window.__shown.filter(t => t >= a && t <= b).length, [t0, t1]);
    const frames = await page.evaluate(([a, b]) => window.sparseview.stats.frames.filter(f => f.at >= a && f.at <= b), [t0, t1]);
    const interactive = frames.filter(f => f.interactive);
    const median = key => { const v = interactive.map(f => f[key]).sort((a, b) => a - b); return v.length ? v[Math.floor(v.length / 2)] : 0; };
    const ms = interactive.map(f => f.ms).sort((a, b) => a - b);
    await waitStill(page);
    return {seconds: (t1 - t0) / 1000, moves: k, shown, fps: shown / ((t1 - t0) / 1000),
            interactiveFrames: interactive.length,
            sizes: [...new Set(interactive.map(f => `${f.width}x${f.height}`))],
            largest: interactive.reduce((m, f) => Math.max(m, f.width), 0),
            smallest: interactive.reduce((m, f) => Math.min(m, f.width), 1e9),
            lastSize: interactive.length ? `${interactive.at(-1).width}x${interactive.at(-1).height}` : '',
            latencyMedianMs: ms.length ? ms[Math.floor(ms.length / 2)] : 0,
            serverMedianMs: median('server'), headersMedianMs: median('headers'), bodyMedianMs: median('body'),
            renders: net.renders - requests0, interactiveRequests: net.interactive - interactive0, maxInFlight: net.maxInFlight,
            hud: await page.$eval('#hud', e => e.textContent)};
  },
  // Three keyframes -> MP4 (saved for the C++ side to decode); the path saved as JSON and loaded.
  async path() {
    const {page, net} = await open();
    await goto(page, '#scene=demo&between=0,1&t=0');
    await waitStill(page);
    await page.click('#key-add');
    await setSlider(page, 1);
    await waitStill(page, 'view.t === 1');
    await page.click('#key-add');
    await page.check('input[name=mode][value=camera]');
    await page.selectOption('#camera-from', '2');
    await waitStill(page, 'view.orbit && view.orbit.from === 2');
    await page.click('#key-add');
    await page.selectOption('#path-size', '0.5');
    await page.fill('#path-fps', '12');
    const keyframes = await page.$$eval('#keyframes li', ls => ls.map(l => l.querySelector('.kf-label').textContent));
    const [download] = await Promise.all([page.waitForEvent('download', {timeout: 120000}), page.click('#path-movie')]);
    const movie = join(outDir, 'path.mp4');
    await download.saveAs(movie);
    const status = await page.$eval('#movie-status', e => e.textContent);
    const progress = await page.$eval('#movie-progress', e => e.value);
    const [saved] = await Promise.all([page.waitForEvent('download'), page.click('#path-save')]);
    const pathFile = join(outDir, 'path.json');
    await saved.saveAs(pathFile);
    const pathJson = JSON.parse(readFileSync(pathFile, 'utf8'));
    // Reorder, delete, then load the saved path back: three keyframes again, in order.
    await page.click('#keyframes li:nth-child(1) button[aria-label^="Move keyframe 1 down"]');
    const reordered = await page.$$eval('#keyframes .kf-label', ls => ls.map(l => l.textContent));
    await page.click('#keyframes li:nth-child(3) button[aria-label^="Delete"]');
    const afterDelete = await page.$$eval('#keyframes li', ls => ls.length);
    await page.setInputFiles('#path-load', pathFile);
    await page.waitForFunction(() => document.querySelectorAll('#keyframes li').length === 3);
    const loaded = await page.$$eval('#keyframes .kf-label', ls => ls.map(l => l.textContent));
    // The preview: a small movie of the path played in the page.
    await page.click('#path-preview');
    await page.waitForFunction(() => { const v = document.getElementById('preview'); return !v.hidden && v.readyState >= 2; },
                               null, {timeout: 120000});
    const preview = await page.$eval('#preview', v => ({width: v.videoWidth, height: v.videoHeight, duration: v.duration}));
    return {keyframes, movie, preview, downloadName: download.suggestedFilename(), status, progress, pathJson,
            reordered, afterDelete, loaded, error: await page.$eval('#movie-error', e => (e.hidden ? '' : e.textContent)),
            pageErrors: net.errors};
  },
  // Bad links: an inline error saying what is wrong; the page still lists and shows a scene.
  async badlinks() {
    const links = {
      unknownScene: '#scene=nope&between=0,1&t=0.5',
      tNotANumber: '#scene=demo&between=0,1&t=abc',
      unknownField: '#scene=demo&betwen=0,1&t=0.5',
      badCamera: '#scene=demo&camera=%%%',
      viewOutOfRange: '#scene=demo&between=0,7&t=0.5',
      // A well-formed link the server refuses (422: the camera sees no point): its message.
      renderRefused: '#scene=demo&camera=' + Buffer.from(JSON.stringify({orbit: {from: 0, dolly: 50}}))
        .toString('base64').replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, ''),
    };
    const out = {};
    for (const [name, link] of Object.entries(links)) {
      const {page, net} = await open();
      await goto(page, link);
      await page.waitForSelector('#error:not([hidden])', {timeout: 20000});
      // The fallback scene's frame (none for the refused render: its error is the answer).
      if (name !== 'renderRefused') {
        await page.waitForFunction(() => window.sparseview && window.sparseview.lastShown, null, {timeout: 30000}).catch(() => {});
      }
      out[name] = {error: await page.$eval('#error', e => e.textContent), errorVisible: await visible(page, '#error'),
                   scenes: await page.$$eval('#scenes .open', bs => bs.map(b => b.textContent)),
                   frameShown: await page.evaluate(() => !!(window.sparseview.lastShown)),
                   hash: await page.evaluate(() => location.hash), pageErrors: net.errors};
      await page.context().close();
    }
    return out;
  },
  // 375 px wide, touch: no horizontal scrolling, the view fills the width, tap targets >= 44 px,
  // a one-finger drag (touch events through the DevTools protocol) orbits.
  async mobile() {
    const {page, net} = await open({viewport: {width: 375, height: 812}, isMobile: true, hasTouch: true,
                                    deviceScaleFactor: 2});
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    await waitStill(page);
    const layout = await page.evaluate(() => {
      const stage = document.getElementById('stage').getBoundingClientRect();
      const small = [];
      for (const e of document.querySelectorAll('button, select, input:not([type=checkbox]):not([type=radio]), .file-button')) {
        const r = e.getBoundingClientRect();
        if (r.width === 0 || e.closest('[hidden]') || getComputedStyle(e).opacity === '0') continue;
        if (r.height < 44 || r.right > window.innerWidth + 0.5 || r.left < -0.5) {
          small.push(`${e.id || e.tagName} ${r.width.toFixed(0)}x${r.height.toFixed(0)} at ${r.left.toFixed(0)}`);
        }
      }
      return {innerWidth: window.innerWidth, scrollWidth: document.documentElement.scrollWidth,
              stageWidth: stage.width, stageLeft: stage.left, stageHeight: stage.height, bad: small};
    });
    await page.screenshot({path: join(outDir, 'mobile.png')});
    await page.check('input[name=mode][value=camera]');
    await waitStill(page, 'view.orbit !== undefined');
    const box = await page.$eval('#stage', e => { const r = e.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; });
    const cdp = await page.context().newCDPSession(page);
    const touch = (type, x) => cdp.send('Input.dispatchTouchEvent', {type,
      touchPoints: type === 'touchEnd' ? [] : [{x, y: box.y + box.h / 2, id: 1}]});
    await touch('touchStart', box.x + box.w * 0.3);
    for (let k = 1; k <= 10; ++k) {
      await touch('touchMove', box.x + box.w * (0.3 + 0.04 * k));
      await page.waitForTimeout(20);
    }
    await touch('touchEnd', 0);
    const orbit = await waitStill(page, 'view.orbit && view.orbit.azimuth_deg');
    // Two fingers moving apart: pinch to dolly.
    const two = (type, d) => cdp.send('Input.dispatchTouchEvent', {type, touchPoints: type === 'touchEnd' ? [] :
      [{x: box.x + box.w / 2 - d, y: box.y + box.h / 2, id: 1}, {x: box.x + box.w / 2 + d, y: box.y + box.h / 2, id: 2}]});
    await two('touchStart', 30);
    for (let k = 1; k <= 8; ++k) {
      await two('touchMove', 30 + 8 * k);
      await page.waitForTimeout(20);
    }
    await two('touchEnd', 0);
    const pinch = await waitStill(page, 'view.orbit && view.orbit.dolly > 0');
    return {layout, orbit: orbit.view, pinch: pinch.view, maxInFlight: net.maxInFlight, pageErrors: net.errors};
  },
  // Photos (the demo's images, $SPARSEVIEW_VIEWER_PHOTOS) packed into a tar by the page and put
  // as a new scene: the import job's progress, then the scene listed and opened; deleting it
  // without the token is refused inline, with it the scene goes.
  async upload() {
    const dir = process.env.SPARSEVIEW_VIEWER_PHOTOS;
    const token = process.env.SPARSEVIEW_VIEWER_TOKEN;
    const {page, net} = await open();
    page.on('dialog', d => d.accept());
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    await waitStill(page);
    await page.evaluate(() => {
      window.__status = [];
      const s = document.getElementById('upload-status');
      new MutationObserver(() => window.__status.push(
        [s.textContent, document.getElementById('upload-progress').value]))
        .observe(s, {childList: true, characterData: true, subtree: true});
    });
    await page.fill('#upload-name', 'photos');
    await page.setInputFiles('#upload-files', readdirSync(dir).sort().map(f => join(dir, f)));
    // Without the token: the server's 401 shown inline.
    await page.click('#upload-go');
    await page.waitForSelector('#upload-error:not([hidden])', {timeout: 20000});
    const refused = await page.$eval('#upload-error', e => e.textContent);
    await page.fill('#token', token);
    await page.click('#upload-go');
    await page.waitForFunction(() => [...document.querySelectorAll('#scenes .open')].some(b => b.textContent.startsWith('photos ')),
                               null, {timeout: 120000});
    const opened = await waitStill(page, 'true');
    const status = await page.evaluate(() => window.__status);
    const scenes = await page.$$eval('#scenes .open', bs => bs.map(b => b.textContent));
    const current = await page.evaluate(() => window.sparseview.state.scene.name);
    await page.fill('#token', 'wrong');
    await page.click('button[aria-label="Delete scene photos"]');
    await page.waitForSelector('#upload-error:not([hidden])');
    const deleteRefused = await page.$eval('#upload-error', e => e.textContent);
    await page.fill('#token', token);
    await page.click('button[aria-label="Delete scene photos"]');
    await page.waitForFunction(() => ![...document.querySelectorAll('#scenes .open')].some(b => b.textContent.startsWith('photos ')));
    const after = await page.$$eval('#scenes .open', bs => bs.map(b => b.textContent));
    return {refused, status, scenes, current, opened: opened.view, deleteRefused, after, pageErrors: net.errors};
  },
  // axe-core (labels, contrast, ARIA) in each mode, wide and 375 px.
  async axe() {
    const out = {};
    for (const [layout, options] of [['wide', {}], ['narrow', {viewport: {width: 375, height: 812}, isMobile: true, hasTouch: true}]]) {
      const {page} = await open(options);
      await goto(page, '#scene=demo&between=0,1&t=0.5');
      await waitStill(page);
      out[`${layout}-between`] = await runAxe(page);
      await page.check('input[name=mode][value=blend]');
      await waitStill(page, 'view.blend !== undefined');
      out[`${layout}-blend`] = await runAxe(page);
      await page.check('input[name=mode][value=camera]');
      await waitStill(page, 'view.orbit !== undefined');
      await page.click('#key-add');
      await page.goto(`${base}/#scene=nope`);
      await page.reload();
      await page.waitForSelector('#error:not([hidden])');
      out[`${layout}-error`] = await runAxe(page);
      await page.context().close();
    }
    return out;
  },
  // The README's screenshot (docs/figures/viewer.jpg): camera mode, a keyframe added, overlays.
  async screenshot() {
    const {page} = await open({viewport: {width: 1280, height: 1080}});
    await goto(page, '#scene=demo&between=0,1&t=0.5');
    await waitStill(page);
    await page.click('#key-add');
    await setSlider(page, 1.2);
    await waitStill(page, 'view.t === 1.2');
    await page.click('#key-add');
    await page.check('input[name=mode][value=camera]');
    await waitStill(page, 'view.orbit !== undefined');
    const box = await page.$eval('#stage', e => { const r = e.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; });
    await page.mouse.move(box.x + box.w / 2, box.y + box.h / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.w / 2 - 90, box.y + box.h / 2 - 30, {steps: 10});
    await page.mouse.up();
    await waitStill(page, 'view.orbit && view.orbit.azimuth_deg');
    await page.click('#key-add');
    const file = join(outDir, 'viewer.jpg');
    await page.screenshot({path: file, type: 'jpeg', quality: 75});
    if (process.env.SPARSEVIEW_VIEWER_PNG) await page.screenshot({path: process.env.SPARSEVIEW_VIEWER_PNG});
    return {file};
  },
};

try {
  if (!scenarios[scenario]) throw new Error(`unknown scenario "${scenario}" (${Object.keys(scenarios).join(', ')})`);
  console.log(JSON.stringify(await scenarios[scenario]()));
} catch (e) {
  console.error(`viewer_test ${scenario}: ${e.stack || e.message}`);
  process.exitCode = 1;
} finally {
  await browser.close();
}
