// The on-screen readouts: frames per second received, lateness, the style in effect,
// the locomotion state, the last few events and any error.
const $ = (id) => document.getElementById(id);
const MAX_EVENTS = 6;

export class Hud {
  constructor() {
    this.arrivals = [];
    this.events = [];
  }

  // Frames received in the last second (arrival times in ms).
  framesPerSecond(now) {
    this.arrivals.push(now);
    while (this.arrivals.length && this.arrivals[0] < now - 1000) this.arrivals.shift();
    return this.arrivals.length;
  }

  showFrame(frame, now) {
    $('fps').textContent = String(this.framesPerSecond(now));
    $('lateness').textContent = `${(frame.lateness_seconds * 1000).toFixed(1)} ms`;
    $('style-now').textContent = frame.style
      .map((w) => `${w.style} ${w.weight.toFixed(2)}`).join(', ');
    $('locomotion').textContent = frame.locomotion.replace('LOCOMOTION_', '');
    $('frame').textContent = String(frame.index);
  }

  showEvent(event) {
    const line = `${event.kind.replace('KIND_', '')} @${event.frame_index}` +
      (event.message ? `: ${event.message}` : '');
    this.events = [line, ...this.events].slice(0, MAX_EVENTS);
    $('events').textContent = this.events.join('\n');
  }

  showError(message) {
    $('error').textContent = message;
  }
}
