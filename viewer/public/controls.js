// The control panel: model picker, one slider per style of the model, mode and
// raw/cleaned toggles (either re-opens the session), stop/start buttons. Slider moves
// become normalised style weights, sent at most every THROTTLE_MS (the last one always).
const $ = (id) => document.getElementById(id);
const THROTTLE_MS = 50;

export class Controls {
  // handlers: reopen(), style(weights), stop(), start()
  constructor(models, handlers) {
    this.models = models;
    this.handlers = handlers;
    this.sliders = {};
    this.lastSent = 0;
    this.pending = null;
    this.fillModels();
    $('model').addEventListener('change', () => { this.buildSliders(); handlers.reopen(); });
    $('mode').addEventListener('change', () => handlers.reopen());
    $('raw').addEventListener('change', () => handlers.reopen());
    $('stop').addEventListener('click', () => handlers.stop());
    $('start').addEventListener('click', () => handlers.start());
    this.buildSliders();
  }

  fillModels() {
    for (const model of this.models) {
      const option = document.createElement('option');
      option.value = option.textContent = model.id;
      $('model').appendChild(option);
    }
  }

  model() {
    return this.models.find((m) => m.id === $('model').value);
  }

  // One slider per style; the first style starts at 1, the others at 0.
  buildSliders() {
    const box = $('styles');
    box.replaceChildren();
    this.sliders = {};
    this.model().styles.forEach((style, i) => {
      const label = document.createElement('label');
      const input = Object.assign(document.createElement('input'),
        { type: 'range', min: 0, max: 1, step: 0.01, value: i === 0 ? 1 : 0, id: `style-${style}` });
      const value = document.createElement('span');
      value.textContent = Number(input.value).toFixed(2);
      input.addEventListener('input', () => {
        value.textContent = Number(input.value).toFixed(2);
        this.styleMoved();
      });
      label.append(style, input, value);
      box.appendChild(label);
      this.sliders[style] = input;
    });
  }

  // The sliders' weights normalised to sum to 1, or null if all are 0.
  weights() {
    const raw = Object.entries(this.sliders).map(([s, input]) => [s, Number(input.value)]);
    const sum = raw.reduce((total, [, w]) => total + w, 0);
    if (sum <= 0) return null;
    return Object.fromEntries(raw.filter(([, w]) => w > 0).map(([s, w]) => [s, w / sum]));
  }

  styleMoved() {
    const weights = this.weights();
    if (!weights) return;
    this.handlers.moved(weights);
    clearTimeout(this.pending);
    const wait = this.lastSent + THROTTLE_MS - performance.now();
    const send = () => { this.lastSent = performance.now(); this.handlers.style(this.weights()); };
    if (wait <= 0) send();
    else this.pending = setTimeout(send, wait);
  }

  settings() {
    return {
      model_id: $('model').value, style: this.weights() || { [this.model().styles[0]]: 1 },
      mode: $('mode').value, raw_motion: $('raw').checked,
    };
  }

  setCanStop(canStop) {
    $('stop').disabled = $('start').disabled = !canStop;
  }
}
