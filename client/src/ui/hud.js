// The heads-up display: connection state, round-trip time, frame rates, my reaction force and
// the last notice (a refused grab says who holds it). Text only; updated a few times a second.

export class Hud {
  constructor(element) {
    this.element = element;
    element.innerHTML = `
      <div class="hud-row"><span class="dot" data-k="dot"></span><span data-k="state">idle</span>
        <span data-k="room"></span></div>
      <div class="hud-row">RTT <b data-k="rtt">–</b> ms · <b data-k="fps">–</b> fps · render <b data-k="rps">–</b>/s at <b data-k="scale">–</b>× · state <b data-k="sps">–</b>/s</div>
      <div class="hud-row">delta apply <b data-k="apply">–</b> ms · tick <b data-k="tick">–</b></div>
      <div class="hud-row force">force <b data-k="force">–</b> N</div>
      <div class="hud-row notice" data-k="notice" role="status"></div>`;
    this.fields = Object.fromEntries([...element.querySelectorAll('[data-k]')].map((e) => [e.dataset.k, e]));
  }

  set(key, text) {
    const field = this.fields[key];
    if (field && field.textContent !== text) field.textContent = text;
  }

  state(state) {
    this.set('state', state);
    this.fields.dot.dataset.state = state;
    this.element.dataset.state = state;
  }

  notice(text, kind = 'info') {
    this.set('notice', text);
    this.fields.notice.dataset.kind = kind;
  }
}
