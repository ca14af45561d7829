// Dynamic resolution: the render scale (drawing-buffer pixels per CSS pixel) follows the
// animation frame rate while the scene changes, between a floor and the view's base scale, so a
// machine that cannot fill the canvas at the base scale still moves smoothly (the technique of
// game engines, and of three.js's users as "adaptive DPR"). The viewport renders one frame at
// the base scale once the scene has been still for a moment, so what a trainee studies at rest
// is sharp.
//
// Measured in headless Chromium (SwiftShader, 2 cores, two pages dragging the 30×15×30 box,
// the server beside them: tests/e2e/performance.test.mjs): a fixed scale of 0.5 held 41–49
// frames/s, 0.35 held 57–58, 0.3 held 57–59.

/** Defaults; each is an option of ResolutionGovernor. */
export const RESOLUTION_DEFAULTS = Object.freeze({
  targetFps: 54, // below this (a window's animation frames per second) for `lowerWindows`
  lowerWindows: 2, // windows in a row, or in one window below `collapseFps`, lower the scale
  collapseFps: 40,
  raiseFps: 58, // at or above this for `raiseWindows` windows in a row, raise it
  raiseWindows: 8,
  windowMs: 500, // frame rate measured over windows of this length
  minRenders: 5, // a window with fewer renders says nothing of the render cost: hold
  step: 0.85, // each change multiplies or divides the scale by this
  ceilingMs: 20_000, // a scale that lost the frame rate right after a raise is not tried again for this long
  floor: 0.25, // the lowest scale (drawing-buffer pixels per CSS pixel)
});

export class ResolutionGovernor {
  /**
   * @param {number} base the scale the view would render at with no governor (its best).
   * @param {Partial<typeof RESOLUTION_DEFAULTS> & {initial?: number}} options `initial`: the
   *   scale to start from (default `base`), where the machine's kind predicts the base is slow.
   */
  constructor(base, { initial = base, ...options } = {}) {
    Object.assign(this, RESOLUTION_DEFAULTS, options);
    this.base = base;
    this.scale = Math.min(base, initial);
    this.changes = 0; // scale changes so far (figures for the HUD and tests)
    this._windowStart = null;
    this._frames = 0;
    this._renders = 0;
    this._fastWindows = 0;
    this._slowWindows = 0;
    this._raisedAt = null; // time of the last raise, while its first windows are judged
    this._ceiling = Infinity; // a scale at or above this lost the frame rate recently
    this._ceilingUntil = 0;
  }

  /**
   * Count one animation frame at `time` (ms) and whether it rendered; returns the scale for the
   * frames that follow (it changes only at the end of a window).
   */
  frame(time, rendered) {
    if (this._windowStart === null) this._windowStart = time;
    this._frames++;
    if (rendered) this._renders++;
    const span = time - this._windowStart;
    if (span < this.windowMs) return this.scale;
    const fps = ((this._frames - 1) * 1000) / span; // frames after the window's first
    const renders = this._renders;
    this._windowStart = time;
    this._frames = 1;
    this._renders = rendered ? 1 : 0;
    if (time >= this._ceilingUntil) this._ceiling = Infinity;
    if (renders < this.minRenders) {
      this._fastWindows = this._slowWindows = 0;
      return this.scale;
    }
    // One slow window is often the machine's noise (another process's burst); two in a row,
    // or a collapse, is the render cost.
    this._slowWindows = fps < this.targetFps ? this._slowWindows + 1 : 0;
    if (fps < this.collapseFps || this._slowWindows >= this.lowerWindows) {
      this._slowWindows = 0;
      if (this._raisedAt !== null && time - this._raisedAt <= (this.lowerWindows + 1) * this.windowMs) {
        this._ceiling = this.scale; // the raise cost the frame rate: stay below it a while
        this._ceilingUntil = time + this.ceilingMs;
      }
      this._raisedAt = null;
      this._fastWindows = 0;
      this._set(Math.max(Math.min(this.floor, this.base), this.scale * this.step));
    } else if (fps >= this.raiseFps) {
      this._fastWindows++;
      const next = Math.min(this.base, this.scale / this.step);
      if (this._fastWindows >= this.raiseWindows && next > this.scale + 1e-9 && next < this._ceiling - 1e-9) {
        this._fastWindows = 0;
        this._raisedAt = time;
        this._set(next);
      }
    } else {
      this._fastWindows = 0;
    }
    return this.scale;
  }

  /** A new base (the view resized or moved to another screen): start from it again. */
  reset(base) {
    this.base = base;
    this._ceiling = Infinity;
    this._fastWindows = 0;
    this._raisedAt = null;
    this._set(base);
  }

  _set(scale) {
    if (Math.abs(scale - this.scale) < 1e-9) return;
    this.scale = scale;
    this.changes++;
  }
}
