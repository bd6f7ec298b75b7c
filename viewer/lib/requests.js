// Turns the page's JSON messages into SessionRequests (see docs/design/viewer.md):
//   {type:'open', model_id, style:{name:w}, mode:'label'|'multipath', raw_motion}
//   {type:'style', style:{name:w}, transition_seconds}
//   {type:'walk_to', x, z}   {type:'stop'}   {type:'start'}
// Each function returns {request} or {error}; nothing here throws on bad input.
'use strict';

const MODES = {
  label: 'INTERPOLATION_MODE_STYLE_LABEL',
  multipath: 'INTERPOLATION_MODE_MULTI_PATH',
};

function isFiniteNumber(v) {
  return typeof v === 'number' && Number.isFinite(v);
}

// {march: 0.3, quickwalk: 0.7} -> [{style, weight}], weights checked (the server
// normalises them and rejects unknown names).
function styleWeights(style) {
  if (!style || typeof style !== 'object' || Array.isArray(style)) {
    return { error: 'style must be an object of style name to weight' };
  }
  const weights = [];
  for (const [name, weight] of Object.entries(style)) {
    if (!isFiniteNumber(weight) || weight < 0) {
      return { error: `style.${name} = ${JSON.stringify(weight)}; must be a number >= 0` };
    }
    if (weight > 0) weights.push({ style: name, weight });
  }
  if (weights.length === 0) return { error: 'style: at least one weight must be > 0' };
  return { weights };
}

function openRequest(msg) {
  if (typeof msg.model_id !== 'string' || msg.model_id === '') {
    return { error: 'open.model_id must be a non-empty string' };
  }
  const mode = msg.mode === undefined ? 'multipath' : msg.mode;
  if (!MODES[mode]) return { error: `open.mode = ${JSON.stringify(mode)}; must be label or multipath` };
  const style = styleWeights(msg.style);
  if (style.error) return { error: `open.${style.error}` };
  return {
    request: {
      open: {
        model_id: msg.model_id, style: style.weights, mode: MODES[mode],
        pacing: 'PACING_REAL_TIME', coordinates: 'COORDINATE_SYSTEM_NATIVE',
        raw_motion: msg.raw_motion === true,
      },
    },
  };
}

function styleRequest(msg) {
  const style = styleWeights(msg.style);
  if (style.error) return { error: style.error };
  const ramp = msg.transition_seconds === undefined ? 0 : msg.transition_seconds;
  if (!isFiniteNumber(ramp) || ramp < 0) return { error: 'transition_seconds must be a number >= 0' };
  return { request: { style: { style: style.weights, transition_seconds: ramp } } };
}

function walkToRequest(msg) {
  if (!isFiniteNumber(msg.x) || !isFiniteNumber(msg.z)) {
    return { error: 'walk_to needs finite numbers x and z' };
  }
  return { request: { goal: { goal: { walk_to: { x: msg.x, y: 0, z: msg.z } } } } };
}

const BUILDERS = {
  open: openRequest,
  style: styleRequest,
  walk_to: walkToRequest,
  stop: () => ({ request: { goal: { goal: { stop: true } } } }),
  start: () => ({ request: { goal: { goal: { start: true } } } }),
};

// The page's text -> {type, request} or {error}.
function parsePageMessage(text) {
  let msg;
  try {
    msg = JSON.parse(text);
  } catch (e) {
    return { error: `not JSON: ${e.message}` };
  }
  if (!msg || typeof msg !== 'object' || typeof msg.type !== 'string') {
    return { error: 'a message must be a JSON object with a string "type"' };
  }
  const build = BUILDERS[msg.type];
  if (!build) return { error: `unknown message type ${JSON.stringify(msg.type)}` };
  const built = build(msg);
  return built.error ? { error: built.error } : { type: msg.type, request: built.request };
}

module.exports = { parsePageMessage, styleWeights };
