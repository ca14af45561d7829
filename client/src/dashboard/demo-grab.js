// The instructor's demonstration grab (issue 20): with "Grab to demonstrate" pressed, a press
// on the organ in the dashboard's view grabs it and a drag pulls it, as a trainee's would
// (input/grab-controls.js), under the same locks and limits (the server's, SPEC §6.2); everyone
// sees the tool with the instructor's name (render/marks.js). Unpressed, a press orbits the
// camera and nothing is sent: a live class is not disturbed by a look around. Only an
// instructor in a live room has the button (an observer may not grab; a replay is read-only).
import { GrabControls } from '../input/grab-controls.js';
import { releaseCommand } from '../input/commands.js';

const DRAG_INTERVAL_MS = 1000 / 60; // at most 60 drags per second, as the trainee page sends

export class DemoGrab {
  /**
   * @param {import('../render/viewport.js').Viewport} viewport
   * @param {HTMLButtonElement} button the toggle
   */
  constructor(viewport, button) {
    this.button = button;
    this.session = null;
    this.lastDrag = null;
    this.timer = null;
    this.controls = new GrabControls(viewport, (command) => this._command(command));
    this.controls.enabled = false;
    button.addEventListener('click', () => this.setOn(!this.on));
    this.attach(null, null);
  }

  get on() {
    return this.controls.enabled;
  }

  /** The session it sends on; `allowed` whether this user may grab there (a live instructor). */
  attach(session, allowed) {
    this.setOn(false);
    this.session = session;
    this.button.hidden = !allowed;
  }

  setOn(on) {
    if (!on && this.controls.active) {
      this.controls.active = null;
      this.controls.target = null;
      this.controls.viewport.controls.enabled = true;
      this._command(releaseCommand());
    }
    this.controls.enabled = on;
    this.button.setAttribute('aria-pressed', String(on));
    this.button.textContent = on ? 'Grabbing: press the organ (click to stop)' : 'Grab to demonstrate';
  }

  _command(command) {
    if (!this.session) return;
    if (command.type === 'drag') {
      this.lastDrag = command;
      if (!this.timer) this.timer = setTimeout(() => this._flush(), DRAG_INTERVAL_MS);
      return;
    }
    if (command.type === 'release') this._flush();
    this.session.send(command);
  }

  _flush() {
    clearTimeout(this.timer);
    this.timer = null;
    if (this.lastDrag && this.controls.active) this.session?.send(this.lastDrag);
    this.lastDrag = null;
  }
}
