// Anti-aliasing. On a GPU the drawing buffer is multisampled (WebGLRenderer's `antialias`) at
// the device's pixel ratio, capped at 2. In software GL multisampling costs more than the
// whole scene (viewport.js), so the frames drawn while the scene moves are drawn without it
// (and at a lowered scale, whose upscaling blurs the edges anyway), and the one frame drawn at
// rest gets FXAA, a post-process pass over the finished image (three.js's FXAAPass): the
// still image a trainee studies has smooth edges, the moving ones pay nothing.
// `?aa=1` forces multisampling, `?aa=fxaa` FXAA, `?aa=0` neither (docs/decisions/tissue-look.md).
import { Vector2 } from 'three';
import { EffectComposer } from 'three/examples/jsm/postprocessing/EffectComposer.js';
import { FXAAPass } from 'three/examples/jsm/postprocessing/FXAAPass.js';
import { OutputPass } from 'three/examples/jsm/postprocessing/OutputPass.js';
import { RenderPass } from 'three/examples/jsm/postprocessing/RenderPass.js';

/** The anti-aliasing modes: multisampled buffer, FXAA on the frame at rest, none. */
export const AA_MODES = Object.freeze(['msaa', 'fxaa', 'none']);

/** The pixel ratio a multisampled view renders at, at most (a 3× phone would pay 9× the pixels). */
export const MAX_PIXEL_RATIO = 2;

/**
 * The mode for a page: `?aa=` when given (1 msaa, fxaa, 0 none), else msaa on a GPU and fxaa
 * in software GL.
 */
export function antialiasMode(search, software) {
  const asked = new URLSearchParams(search).get('aa');
  if (asked === null || asked === '') return software ? 'fxaa' : 'msaa';
  const mode = { 1: 'msaa', fxaa: 'fxaa', 0: 'none' }[asked];
  if (!mode) throw new RangeError(`aa=${asked}: one of 1, fxaa, 0`);
  return mode;
}

/** Renders a scene through FXAA: the scene into a buffer, to sRGB, then FXAA onto the canvas. */
export class FxaaRenderer {
  /** @param {import('three').WebGLRenderer} renderer */
  constructor(renderer) {
    this.renderer = renderer;
    this.composer = null; // made on first use: a view that never rests needs no buffers
    this.pixelRatio = 0;
    this.width = 0;
    this.height = 0;
  }

  render(scene, camera) {
    const ratio = this.renderer.getPixelRatio();
    const size = this.renderer.getSize(new Vector2());
    if (!this.composer) {
      this.composer = new EffectComposer(this.renderer);
      this.renderPass = new RenderPass(scene, camera);
      this.composer.addPass(this.renderPass);
      this.composer.addPass(new OutputPass()); // FXAA works on the display's (sRGB) values
      this.composer.addPass(new FXAAPass());
    }
    this.renderPass.scene = scene;
    this.renderPass.camera = camera;
    if (ratio !== this.pixelRatio || size.x !== this.width || size.y !== this.height) {
      this.pixelRatio = ratio;
      this.width = size.x;
      this.height = size.y;
      this.composer.setPixelRatio(ratio);
      this.composer.setSize(size.x, size.y);
    }
    this.composer.render();
  }

  dispose() {
    this.composer?.dispose();
  }
}
