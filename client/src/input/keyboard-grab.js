// Grab and pull with the keyboard, on the focused view: Space or Enter grabs the organ under a
// cursor at the view's centre (or lets go), the arrow keys pull it in the plane facing the
// camera (Shift: bigger steps), Escape lets go. It drives GrabControls with a virtual pointer,
// so a key grab is the same grab as a mouse grab.

/** Pixels the virtual pointer moves per arrow key press (with Shift: BIG_STEP_PX). */
export const STEP_PX = 6;
export const BIG_STEP_PX = 24;

const ARROWS = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
const POINTER_ID = -1; // no real pointer has it

export class KeyboardGrab {
  /**
   * @param {import('./grab-controls.js').GrabControls} controls
   * @param {(text: string) => void} say a notice for the page (e.g. "aim at the organ")
   */
  constructor(controls, say = () => {}) {
    this.controls = controls;
    this.say = say;
    this.at = null; // the virtual pointer, client px
    const canvas = controls.viewport.canvas;
    canvas.tabIndex = 0;
    canvas.setAttribute('role', 'application');
    canvas.setAttribute(
      'aria-label',
      'the organ: Space grabs at the centre, arrow keys pull, Space or Escape lets go; drag with the mouse to turn the view',
    );
    canvas.addEventListener('keydown', (event) => this.onKey(event));
    canvas.addEventListener('blur', () => this.release());
  }

  _event(x, y) {
    return {
      virtual: true,
      button: 0,
      pointerId: POINTER_ID,
      clientX: x,
      clientY: y,
      stopImmediatePropagation() {},
      preventDefault() {},
    };
  }

  get holding() {
    return this.controls.active?.pointerId === POINTER_ID;
  }

  onKey(event) {
    if (event.key === ' ' || event.key === 'Enter') {
      event.preventDefault();
      if (this.holding) this.release();
      else this.grab();
    } else if (event.key === 'Escape') {
      this.release();
    } else if (ARROWS[event.key] && this.holding) {
      event.preventDefault();
      const step = event.shiftKey ? BIG_STEP_PX : STEP_PX;
      const [dx, dy] = ARROWS[event.key];
      this.at = { x: this.at.x + dx * step, y: this.at.y + dy * step };
      this.controls.onPointerMove(this._event(this.at.x, this.at.y));
    }
  }

  grab() {
    if (this.controls.active) return;
    const rect = this.controls.viewport.canvas.getBoundingClientRect();
    this.at = { x: rect.left + rect.width / 2, y: rect.top + rect.height / 2 };
    this.controls.onPointerDown(this._event(this.at.x, this.at.y));
    if (!this.holding) this.say('nothing to grab at the centre of the view: turn the view towards the organ');
  }

  release() {
    if (this.holding) this.controls.onPointerUp(this._event(this.at.x, this.at.y));
  }
}
