// The live viewer end to end, in real headless Chromium against the real bridge and
// server: frames arrive and the character moves (joint positions and pixels), a style
// slider move shows in the frames within 0.5 s, a click on the floor is an accepted
// walk_to goal, Stop stands the walk and Start walks it on, the mode toggle re-opens
// the session, bad input to the bridge is an
// error message, and closing the page ends the session on the server.
//   node viewer_test.mjs VIEWER_URL METRICS_URL VIEWER_DIR OUT_DIR
import { createRequire } from 'module';
import fs from 'fs';
import path from 'path';

const [viewerUrl, metricsUrl, viewerDir, outDir] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(viewerDir), 'package.json'));
const { chromium } = require('playwright-core');
const WebSocket = require('ws');
const CHROMIUM_ARGS = ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  '--ignore-gpu-blocklist'];

function fail(message) {
  throw new Error(message);
}

async function sessionsActive() {
  const text = await (await fetch(metricsUrl)).text();
  const m = /^stylemotion_sessions_active (\S+)$/m.exec(text);
  return m ? Number(m[1]) : fail('no stylemotion_sessions_active on /metrics');
}

async function waitFor(what, seconds, probe) {
  const end = Date.now() + seconds * 1000;
  for (;;) {
    const value = await probe();
    if (value) return value;
    if (Date.now() > end) fail(`timed out after ${seconds} s waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

const state = (page, expr) => page.evaluate(`(() => { const s = window.viewerState; return ${expr}; })()`);

async function checkWalking(page) {
  await waitFor('30 frames', 15, () => state(page, 's && s.framesReceived >= 30'));
  const before = await state(page, 's.jointWorldPositions()');
  const firstIndex = await state(page, 's.lastFrame.index');
  const shotBefore = await page.screenshot();
  await page.waitForTimeout(500);
  const after = await state(page, 's.jointWorldPositions()');
  const frames = (await state(page, 's.lastFrame.index')) - firstIndex;
  const shotAfter = await page.screenshot({ path: path.join(outDir, 'viewer_walking.png') });
  const moved = Math.max(...before.map((p, i) => Math.hypot(...p.map((v, k) => v - after[i][k]))));
  if (before.length !== 31 || !(moved > 0.05)) fail(`bones moved ${moved} m in ${frames} frames (${before.length} joints)`);
  if (shotBefore.equals(shotAfter)) fail('the two screenshots 0.5 s apart are the same');
  console.log(`ok   walking: 31 joints, the farthest moved ${moved.toFixed(3)} m in ${frames} frames ` +
    `(sampled around two screenshots taken 0.5 s apart, which differ)`);
}

async function moveSlider(page, style, value) {
  await page.evaluate(([id, v]) => {
    const input = document.getElementById(id);
    input.value = String(v);
    input.dispatchEvent(new Event('input', { bubbles: true }));
  }, [`style-${style}`, value]);
}

async function checkStyleSlider(page) {
  await moveSlider(page, 'quickwalk', 1);
  await page.waitForTimeout(100);
  await moveSlider(page, 'march', 0);
  const probe = await waitFor('a frame in quickwalk', 3, () =>
    state(page, 's.styleProbe.current.reachedMs !== null && s.styleProbe.current'));
  const shown = await page.textContent('#style-now');
  if (probe.reachedMs > 500) fail(`quickwalk=1 showed in a frame ${probe.reachedMs.toFixed(0)} ms after the move`);
  if (!/^quickwalk 1\.00$/.test(shown)) fail(`the page shows style "${shown}"`);
  console.log(`ok   style slider: first changed frame ${probe.firstChangeMs.toFixed(0)} ms, ` +
    `quickwalk=1 in a frame ${probe.reachedMs.toFixed(0)} ms after the move (ramp 0.1 s)`);
}

// A click on the floor right of and below the character (the camera looks down at it).
async function checkFloorClick(page) {
  const at = { x: 560, y: 380 };
  const hit = await page.evaluate(([x, y]) => document.elementFromPoint(x, y).tagName, [at.x, at.y]);
  if (hit !== 'CANVAS') fail(`pixel ${at.x},${at.y} shows a ${hit}, not the stage`);
  await page.mouse.click(at.x, at.y);
  const event = await waitFor('KIND_GOAL_ACCEPTED', 3, () =>
    state(page, 's.events.find((e) => e.kind === "KIND_GOAL_ACCEPTED")'));
  const goal = await state(page, 's.lastGoal');
  const shown = await page.textContent('#events');
  if (!shown.includes('GOAL_ACCEPTED')) fail(`the page's events do not show it: ${shown}`);
  const root = await state(page, 's.lastFrame.root_position');
  const away = Math.hypot(goal.x - root.x, goal.z - root.z);
  console.log(`ok   floor click: walk_to (${goal.x.toFixed(2)}, ${goal.z.toFixed(2)}), ` +
    `${away.toFixed(1)} m from the character: ${event.message}`);
}

// Stop: the walk stands (frames say STANDING, KIND_STOPPED); Start: it walks again.
async function checkStopStart(page) {
  await page.click('#stop');
  const stopped = await waitFor('KIND_STOPPED', 5, () =>
    state(page, 's.events.find((e) => e.kind === "KIND_STOPPED")'));
  await waitFor('a STANDING frame', 3, () => state(page, 's.lastFrame.locomotion === "LOCOMOTION_STANDING"'));
  await page.click('#start');
  const started = await waitFor('KIND_STARTED', 5, () =>
    state(page, 's.events.find((e) => e.kind === "KIND_STARTED")'));
  const now = await state(page, 's.lastFrame.locomotion');
  if (now === 'LOCOMOTION_STANDING') fail('still standing after Start');
  console.log(`ok   stop and start buttons: ${stopped.message}; ${started.message}`);
}

async function checkModeToggle(page) {
  await page.selectOption('#mode', 'label');
  await waitFor('a label session', 10, () =>
    state(page, 's.sessionsOpened === 2 && s.started && s.started.mode === "INTERPOLATION_MODE_STYLE_LABEL"'));
  const active = await waitFor('1 session on the server', 5, async () => (await sessionsActive()) === 1);
  console.log(`ok   mode toggle: re-opened in label mode; sessions_active ${active ? 1 : '?'}`);
}

async function checkBadInput() {
  const socket = new WebSocket(viewerUrl.replace(/^http/, 'ws') + 'session');
  const replies = [];
  socket.on('message', (data) => replies.push(JSON.parse(data.toString())));
  await new Promise((resolve, reject) => { socket.on('open', resolve); socket.on('error', reject); });
  for (const text of ['not json', '{"type":"dance"}', '{"type":"style","style":{}}']) socket.send(text);
  await waitFor('3 error replies', 3, () => replies.length >= 3);
  socket.close();
  if (!replies.every((r) => r.type === 'error')) fail(`replies: ${JSON.stringify(replies)}`);
  const models = await (await fetch(viewerUrl + 'api/models')).json();
  if (!models.models || models.models.length < 1) fail(`/api/models: ${JSON.stringify(models)}`);
  console.log(`ok   bad input: ${replies.map((r) => r.message).join(' | ')}; the bridge still serves`);
}

async function main() {
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS });
  try {
    const page = await browser.newPage({ viewport: { width: 720, height: 450 } });
    page.on('pageerror', (e) => console.log(`page error: ${e.message}`));
    await page.goto(viewerUrl);
    await checkWalking(page);
    await checkStyleSlider(page);
    await checkFloorClick(page);
    await checkStopStart(page);
    await checkModeToggle(page);
    await checkBadInput();
    const errors = await state(page, 's.errors');
    if (errors.length) fail(`the page showed errors: ${errors.join('; ')}`);
    await page.close();
    const start = Date.now();
    await waitFor('sessions_active 0 after the page closed', 5, async () => (await sessionsActive()) === 0);
    console.log(`ok   page closed: sessions_active 0 after ${Date.now() - start} ms`);
  } finally {
    await browser.close();
  }
}

main().then(() => console.log('7 passed, 0 failed'), (e) => { console.log(`FAIL ${e.message}`); process.exit(1); });
