// The StyleMotion live viewer: fetches the model list from the bridge, opens a session
// over a WebSocket, poses the character with every frame, and sends the user's style
// moves, clicks on the floor (walk_to) and stop/start. window.viewerState exposes
// what the page received, for tests (tests/viewer/viewer_test.mjs).
import { Stage } from './stage.js';
import { Character } from './character.js';
import { Session } from './session.js';
import { Controls } from './controls.js';
import { Hud } from './hud.js';
import { StyleProbe } from './style_probe.js';

const STYLE_RAMP_SECONDS = 0.1;
const stage = new Stage(document.getElementById('stage'));
const hud = new Hud();
const probe = new StyleProbe();
const state = {
  sessionsOpened: 0, started: null, framesReceived: 0, lastFrame: null, events: [],
  errors: [], styleProbe: probe,
  jointWorldPositions: () => (character ? character.worldPositions() : []),
  lastGoal: null,
  screenOf: (x, z) => stage.screenOf(x, z),
};
window.viewerState = state;
let character = null;
let session = null;
let controls = null;

const handlers = {
  started(started) {
    state.started = started;
    if (character) character.dispose();
    character = new Character(started.skeleton);
    stage.scene.add(character.group);
    controls.setCanStop(started.can_stop);
    hud.showError('');
  },
  frame(frame) {
    const now = performance.now();
    state.framesReceived++;
    state.lastFrame = frame;
    if (character) character.apply(frame);
    probe.frame(frame.style, now);
    hud.showFrame(frame, now);
  },
  event(event) {
    state.events.push(event);
    hud.showEvent(event);
  },
  error(error) {
    state.errors.push(error.message);
    hud.showError(error.message);
  },
  ended() {
    hud.showError('the session ended (frame limit): pick a model to start again');
  },
};

function open() {
  if (session) session.close();
  state.started = null;
  state.sessionsOpened++;
  session = new Session(controls.settings(), handlers);
}

function onFloorClick(point) {
  if (!session) return;
  stage.showGoal(point.x, point.z);
  state.lastGoal = { x: point.x, z: point.z };
  session.send({ type: 'walk_to', x: point.x, z: point.z });
}

function animate() {
  if (character) stage.follow(character.rootPosition());
  stage.render();
  requestAnimationFrame(animate);
}

async function main() {
  const response = await fetch('/api/models');
  const body = await response.json();
  if (!response.ok) throw new Error(body.error || response.statusText);
  controls = new Controls(body.models, {
    reopen: open,
    moved: (weights) => probe.moved(weights, state.lastFrame && state.lastFrame.style, performance.now()),
    style: (weights) => session.send({ type: 'style', style: weights, transition_seconds: STYLE_RAMP_SECONDS }),
    stop: () => session.send({ type: 'stop' }),
    start: () => session.send({ type: 'start' }),
  });
  stage.onFloorClick(onFloorClick);
  open();
  animate();
}

main().catch((e) => { state.errors.push(String(e)); hud.showError(String(e)); });
