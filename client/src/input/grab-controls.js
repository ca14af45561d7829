// Grab, pull, let go: press on the surface to grab (raycast → triangle hit), drag in the plane
// facing the camera through the hit point, release to let go. Emits commands only
// (three.js Controls: connect / disconnect / dispose); it neither sends nor renders.
// A press that misses the organ is left to the orbit camera.
import * as THREE from 'three';
import { dragCommand, grabCommand, releaseCommand } from './commands.js';

export class GrabControls {
  /**
   * @param {import('../render/viewport.js').Viewport} viewport
   * @param {(command: object) => void} emit called with each command
   */
  constructor(viewport, emit) {
    this.viewport = viewport;
    this.emit = emit;
    this.enabled = true;
    this.active = null; // {pointerId, plane, offset}
    this.target = null; // the latest drag target [x, y, z], m
    this._pending = null;
    this._down = (e) => this.onPointerDown(e);
    this._move = (e) => this.onPointerMove(e);
    this._up = (e) => this.onPointerUp(e);
    this.connect();
  }

  connect() {
    const canvas = this.viewport.canvas;
    // Capture phase: we see the press before OrbitControls and keep it when it hits the organ.
    canvas.addEventListener('pointerdown', this._down, { capture: true });
    canvas.addEventListener('pointermove', this._move);
    canvas.addEventListener('pointerup', this._up);
    canvas.addEventListener('pointercancel', this._up);
  }

  disconnect() {
    const canvas = this.viewport.canvas;
    canvas.removeEventListener('pointerdown', this._down, { capture: true });
    canvas.removeEventListener('pointermove', this._move);
    canvas.removeEventListener('pointerup', this._up);
    canvas.removeEventListener('pointercancel', this._up);
  }

  dispose() {
    this.disconnect();
  }

  onPointerDown(event) {
    if (!this.enabled || event.button !== 0 || this.active) return;
    const hit = this.viewport.pick(event.clientX, event.clientY);
    if (!hit) return;
    event.stopImmediatePropagation(); // not an orbit
    event.preventDefault();
    this.viewport.controls.enabled = false;
    if (!event.virtual) this.viewport.canvas.setPointerCapture?.(event.pointerId); // a key grab has no pointer
    const normal = this.viewport.camera.getWorldDirection(new THREE.Vector3()).negate();
    const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(normal, hit.point);
    // Pull the contact node, not the hit point: keep the hit → node offset while dragging.
    const node = this.viewport.tissue.nodePosition(hit.node);
    const offset = new THREE.Vector3(...node).sub(hit.point);
    this.active = { pointerId: event.pointerId, plane, offset, node: hit.node };
    this.emit(grabCommand(hit.triangle, hit.barycentric));
  }

  onPointerMove(event) {
    if (!this.active || event.pointerId !== this.active.pointerId) return;
    const ray = this.viewport.rayAt(event.clientX, event.clientY);
    const point = ray.intersectPlane(this.active.plane, new THREE.Vector3());
    if (!point) return;
    point.add(this.active.offset);
    this.target = [point.x, point.y, point.z];
    this.emit(dragCommand(this.target));
  }

  onPointerUp(event) {
    if (!this.active || event.pointerId !== this.active.pointerId) return;
    this.active = null;
    this.target = null;
    this.viewport.controls.enabled = true;
    if (!event.virtual) this.viewport.canvas.releasePointerCapture?.(event.pointerId);
    this.emit(releaseCommand());
  }
}
