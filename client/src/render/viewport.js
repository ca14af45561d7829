// The 3D view: a three.js scene with the organ lit and shaded (the tissue look: a wet tissue
// on a surgical field, look.js; or the plain one), an orbit camera, and marks for the users' tools. It only reacts: each animation frame it looks at the tissue and the room
// and renders when something changed or the camera moved (three.js editor's Viewport).
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { normaliseBarycentric } from '../input/commands.js';
import { antialiasMode, FxaaRenderer, MAX_PIXEL_RATIO } from './antialias.js';
import { SurgicalField } from './field.js';
import { lookOf, PALETTES, paletteKind } from './look.js';
import { ResolutionGovernor } from './resolution.js';
import { organMaterial, patternOf, shadingOf } from './tissue-material.js';

// After this long without a change (ms), a view rendering below its base scale renders one
// frame at the base scale: sharp at rest.
const REFINE_AFTER_MS = 300;

/**
 * Whether WebGL runs in software (SwiftShader, llvmpipe: headless browsers, VMs). There,
 * multisampling costs more than the whole scene, so the viewport draws without it.
 */
export function softwareGl() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    const info = gl?.getExtension('WEBGL_debug_renderer_info');
    const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : '';
    gl?.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|software/i.test(name);
  } catch {
    return false;
  }
}

/**
 * Whether the tissue look gets its fill light: not in software GL, which pays for every light
 * on every pixel (as the plain look there: the hemisphere and the key only); `?fill=1` or `0`.
 */
function fillLight(query, software) {
  return query.has('fill') ? query.get('fill') === '1' : !software;
}

export class Viewport {
  /** @param {HTMLElement} container the element the canvas fills. */
  constructor(container, { look = null, aa = null } = {}) {
    const software = softwareGl();
    const search = globalThis.location?.search ?? '';
    const query = new URLSearchParams(search);
    this.search = search;
    this.look = look ?? lookOf(search); // 'tissue', or 'plain' (`?look=plain`) for weak GPUs
    this.software = software;
    this.shading = shadingOf(this.look, software, query.get('shading'));
    this.pattern = patternOf(software, query.get('pattern'));
    this.container = container;
    this.aa = aa ?? antialiasMode(search, software);
    const antialias = this.aa === 'msaa';
    this.antialias = antialias;
    this.renderer = new THREE.WebGLRenderer({ antialias });
    // A browser may refuse the multisampled buffer: then FXAA at rest instead.
    if (antialias && !this.renderer.getContext().getContextAttributes()?.antialias) this.aa = 'fxaa';
    this.fxaa = this.aa === 'fxaa' ? new FxaaRenderer(this.renderer) : null;
    // Software GL is bound by fill rate: measured in headless Chromium (SwiftShader, 2 cores)
    // with two users dragging the 30×15×30 box, a render every frame held 21.5 frames/s at full
    // resolution and 53.5 at half, so there the canvas renders at half resolution and is
    // scaled up (`?scale=1` overrides; on a GPU the device's pixel ratio, up to 2).
    // While the scene changes, a ResolutionGovernor lowers the scale when the frame rate
    // drops (resolution.js); `?scale=` fixes the scale and `?adaptive=0` keeps the base.
    const scale = Number(query.get('scale')) || (software ? 0.5 : 0);
    this.baseScale = scale || (antialias ? Math.min(window.devicePixelRatio, MAX_PIXEL_RATIO) : 1);
    const adaptive = !query.has('scale') && query.get('adaptive') !== '0';
    // Under software GL the moving scale starts at 0.35, which held 57–58 frames/s where 0.5
    // held 41–49 (resolution.js); the governor raises it where there is room.
    const initial = software ? Math.min(0.35, this.baseScale) : this.baseScale;
    this.governor = adaptive ? new ResolutionGovernor(this.baseScale, { initial }) : null;
    this.renderScale = this.baseScale;
    this.renderer.setPixelRatio(this.renderScale);
    this.lastChangeTime = 0; // animation-frame time (ms) of the last render of a change
    this.sharp = true; // the last render was at the base scale
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.canvas = this.renderer.domElement;
    this.canvas.className = 'viewport-canvas';
    container.appendChild(this.canvas);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.001, 100);
    this.field = this.look === 'tissue' ? new SurgicalField(this.scene, { fill: fillLight(query, software) }) : null;
    if (!this.field) this._plainLights(software);
    this.scene.add(this.camera);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => this.requestRender());
    this.mesh = null;
    this.tissue = null;
    this.marks = new THREE.Group();
    this.scene.add(this.marks);
    this.dirty = true;
    this.updaters = []; // per-frame callbacks (markers, HUD) that return true when they changed the scene
    this.frames = 0; // animation frames seen
    this.renders = 0; // frames rendered
    this.renderMs = 0; // main-thread time in renderer.render, ms, in total
    this.drawCalls = 0; // draw calls of the last render (three.js renderer.info)
    this.finalRenders = 0; // frames rendered at rest through FXAA
    this.finalMs = 0; // their main-thread time, ms, in total
    this.loopMs = 0; // main-thread time in the frame loop (updates + render), ms, in total
    this.raycaster = new THREE.Raycaster();
    this._resize = () => this.resize();
    window.addEventListener('resize', this._resize);
    new ResizeObserver(this._resize).observe(container);
    this.resize();
    this._loop = this._loop.bind(this);
    requestAnimationFrame(this._loop);
  }

  /** The plain look's lights (the hemisphere and a key; on a GPU a rim and the camera's fill too). */
  _plainLights(software) {
    this.scene.background = new THREE.Color(0x1d2430);
    this.scene.add(new THREE.HemisphereLight(0xfff4ee, 0x3a3030, 1.2));
    const key = new THREE.DirectionalLight(0xffffff, 2.2);
    key.position.set(1, 2, 1.5);
    this.scene.add(key);
    // Software GL pays for every light on every pixel: there, the hemisphere and the key light
    // only (the rim and the camera's fill light cost more frame time than they add shape).
    if (!software) {
      const rim = new THREE.DirectionalLight(0x99bbff, 0.8);
      rim.position.set(-1.5, 0.5, -1);
      this.scene.add(rim);
      this.camera.add(new THREE.PointLight(0xffffff, 0.4, 0, 0));
    }
  }

  /** Show a new tissue (after a welcome): its position array becomes the mesh's attribute. */
  setTissue(tissue) {
    const first = this.tissue === null;
    if (this.mesh) {
      this.scene.remove(this.mesh);
      this.mesh.geometry.dispose();
      this.mesh.material.dispose();
    }
    this.tissue = tissue;
    const geometry = new THREE.BufferGeometry();
    this.positionAttribute = new THREE.BufferAttribute(tissue.position, 3);
    this.normalAttribute = new THREE.BufferAttribute(tissue.normal, 3);
    this.positionAttribute.setUsage(THREE.DynamicDrawUsage);
    this.normalAttribute.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('position', this.positionAttribute);
    geometry.setAttribute('normal', this.normalAttribute);
    // The rest position places the tissue's pattern (tissue-material.js): it moves with the nodes.
    geometry.setAttribute('rest', new THREE.BufferAttribute(tissue.restPosition, 3));
    geometry.setIndex(new THREE.BufferAttribute(tissue.triangle, 1));
    geometry.computeBoundingBox();
    geometry.computeBoundingSphere();
    geometry.boundingSphere.radius *= 1.6; // room for the deformation: raycasts stay valid
    // Front faces only: the render surface is counter-clockwise seen from outside (SPEC §8.2);
    // hollow organs get both sides (their inside shows through openings).
    const side = tissue.closed ? THREE.FrontSide : THREE.DoubleSide;
    this.organKind = paletteKind(tissue, this.search); // 'solid', 'hollow' or 'box' (look.js)
    const size = geometry.boundingBox.getSize(new THREE.Vector3()).length();
    const material = organMaterial(this.look, PALETTES[this.organKind], {
      side,
      shading: this.shading,
      size,
      pattern: this.pattern,
    });
    this.mesh = new THREE.Mesh(geometry, material);
    this.mesh.name = 'organ';
    this.scene.add(this.mesh);
    this.field?.place(geometry.boundingBox);
    if (first) this.frame(geometry.boundingBox);
    this.requestRender();
  }

  /** Point the camera at a box from above and in front. */
  frame(box) {
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    this.controls.target.copy(centre);
    // A portrait view (a phone) backs off until the organ's width fits, not only its height.
    const portrait = 1 / Math.max(Math.min(this.camera.aspect, 1), 0.4);
    this.camera.position
      .copy(centre)
      .add(new THREE.Vector3(0.55, 0.75, 1.0).normalize().multiplyScalar(size * 1.5 * portrait));
    this.camera.near = size / 100;
    this.camera.far = size * 50;
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  /**
   * Follow a point (a replayed trainee's grab): the camera keeps its offset from the point it
   * looks at and moves with it; `ease` of the way each call, so a follow glides.
   */
  follow(x, y, z, ease = 0.5) {
    const target = this.controls.target;
    const step = new THREE.Vector3(x, y, z).sub(target).multiplyScalar(ease);
    if (step.lengthSq() < 1e-10) return; // within 10 µm: nothing to redraw
    target.add(step);
    this.camera.position.add(step);
    this.controls.update();
    this.requestRender();
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender() {
    this.dirty = true;
  }

  /** Run fn(viewport) every animation frame; it returns true when it changed the scene. */
  onFrame(fn) {
    this.updaters.push(fn);
  }

  _loop(time) {
    const loopStart = performance.now();
    requestAnimationFrame(this._loop);
    this.frames++;
    this.lastFrameTime = time;
    if (this.tissue) {
      const range = this.tissue.takeMovedRange();
      if (range) {
        // Upload only the nodes that changed (and their normals), not the whole mesh.
        const [low, high] = range;
        for (const attribute of [this.positionAttribute, this.normalAttribute]) {
          attribute.clearUpdateRanges();
          attribute.addUpdateRange(3 * low, 3 * (high - low + 1));
          attribute.needsUpdate = true;
        }
        this.dirty = true;
      }
    }
    for (const fn of this.updaters) if (fn(this)) this.dirty = true;
    const changed = this.dirty;
    if (changed) {
      this.dirty = false;
      this.lastChangeTime = time;
      this._render(this.governor ? this.governor.scale : this.baseScale);
    } else if (!this.sharp && time - this.lastChangeTime >= REFINE_AFTER_MS) {
      this._render(this.baseScale, true); // still for a moment: one sharp frame (FXAA'd, antialias.js)
    }
    this.governor?.frame(time, changed);
    this.loopMs += performance.now() - loopStart;
  }

  _render(scale, final = false) {
    if (scale !== this.renderScale) {
      this.renderScale = scale;
      this.renderer.setPixelRatio(scale); // resizes the drawing buffer, keeps the CSS size
    }
    // Without FXAA a frame at the base scale is final; with it, only the frame at rest.
    const smoothed = final && this.fxaa !== null;
    this.sharp = scale === this.baseScale && (this.fxaa === null || smoothed);
    const start = performance.now();
    if (smoothed) this.fxaa.render(this.scene, this.camera);
    else this.renderer.render(this.scene, this.camera);
    const took = performance.now() - start;
    this.renderMs += took;
    if (smoothed) {
      this.finalRenders++;
      this.finalMs += took;
    } else {
      this.drawCalls = this.renderer.info.render.calls;
    }
    this.renders++;
  }

  /** A ray from the camera through a client (CSS pixel) point. */
  rayAt(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(
      ((clientX - rect.left) / rect.width) * 2 - 1,
      -((clientY - rect.top) / rect.height) * 2 + 1,
    );
    this.raycaster.setFromCamera(ndc, this.camera);
    return this.raycaster.ray;
  }

  /**
   * The organ's surface under a client point: {triangle, barycentric [a,b,c], node (nearest
   * corner), point (THREE.Vector3)} or null.
   */
  pick(clientX, clientY) {
    if (!this.mesh) return null;
    this.rayAt(clientX, clientY);
    const hits = this.raycaster.intersectObject(this.mesh, false);
    if (!hits.length) return null;
    const hit = hits[0];
    const { a, b, c } = hit.face;
    const p = this.tissue.position;
    const corner = (i) => new THREE.Vector3(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    const bary = new THREE.Triangle(corner(a), corner(b), corner(c)).getBarycoord(hit.point, new THREE.Vector3());
    const barycentric = normaliseBarycentric([bary.x, bary.y, bary.z]);
    const corners = [a, b, c];
    const node = corners[barycentric.indexOf(Math.max(...barycentric))]; // the server's rule (nearest corner)
    return { triangle: hit.faceIndex, barycentric, node, point: hit.point.clone() };
  }

  /** Screen position (CSS px, relative to the canvas) of a world point, or null behind the camera. */
  project(x, y, z) {
    const v = new THREE.Vector3(x, y, z).project(this.camera);
    if (v.z > 1) return null;
    return { x: ((v.x + 1) / 2) * this.canvas.clientWidth, y: ((1 - v.y) / 2) * this.canvas.clientHeight };
  }
}
