// Measures how fast a slider move shows in the frames: from the move (the input
// event) to the first frame whose style differs from the one before the move, and
// to the first frame whose style is the move's target (every weight within 0.01).
const TOLERANCE = 0.01;

function distance(frameStyle, weights) {
  const names = new Set([...frameStyle.map((w) => w.style), ...Object.keys(weights)]);
  const inFrame = Object.fromEntries(frameStyle.map((w) => [w.style, w.weight]));
  let worst = 0;
  for (const n of names) worst = Math.max(worst, Math.abs((inFrame[n] || 0) - (weights[n] || 0)));
  return worst;
}

export class StyleProbe {
  constructor() {
    this.current = null;
    this.history = [];
  }

  moved(target, before, now) {
    const beforeWeights = Object.fromEntries((before || []).map((w) => [w.style, w.weight]));
    this.current = { movedAt: now, target, before: beforeWeights, firstChangeMs: null, reachedMs: null };
    this.history.push(this.current);
  }

  frame(style, now) {
    const probe = this.current;
    if (!probe) return;
    if (probe.firstChangeMs === null && distance(style, probe.before) > TOLERANCE) {
      probe.firstChangeMs = now - probe.movedAt;
    }
    if (probe.reachedMs === null && distance(style, probe.target) <= TOLERANCE) {
      probe.reachedMs = now - probe.movedAt;
    }
  }
}
