// Marks in the scene for the room's people: each grabbing user's tool (a sphere in their
// colour at the contact node, with their name), my drag target, and my reaction force as an
// arrow. Reads the room and the tissue every frame; says whether it changed anything.
import * as THREE from 'three';
import { userColour } from '../state/room-state.js';

const ARROW_M_PER_N = 0.02; // arrow length per newton of reaction force
const ARROW_MAX_M = 0.05;

export class Marks {
  /**
   * @param {import('./viewport.js').Viewport} viewport
   * @param {HTMLElement} labels a positioned element over the canvas for the name tags
   * @param {{room: import('../state/room-state.js').RoomState, target: () => number[]|null, allForces?: boolean}} sources
   */
  constructor(viewport, labels, sources) {
    this.viewport = viewport;
    this.labels = labels;
    this.sources = sources;
    this.tools = new Map(); // user → {sphere, label}
    this.arrows = new Map(); // user → THREE.ArrowHelper
    const ring = new THREE.Mesh(
      new THREE.SphereGeometry(1, 12, 8),
      new THREE.MeshBasicMaterial({ color: 0xffffff, wireframe: true }),
    );
    this.targetMark = ring;
    ring.visible = false;
    viewport.marks.add(ring);
    this._key = '';
    viewport.onFrame(() => this.update());
  }

  _size() {
    const box = this.viewport.mesh?.geometry.boundingBox;
    return box ? box.getSize(new THREE.Vector3()).length() : 0.1;
  }

  update() {
    const { room } = this.sources;
    const tissue = this.viewport.tissue;
    if (!tissue) return false;
    const radius = this._size() * 0.012;
    const seen = new Set();
    let key = `${tissue.version}|${room.version}|`;
    for (const user of room.users.values()) {
      if (user.grab === null || user.grab >= tissue.nodeTotal) continue;
      seen.add(user.user);
      let tool = this.tools.get(user.user);
      if (!tool) {
        const colour = userColour(user.user);
        const sphere = new THREE.Mesh(
          new THREE.SphereGeometry(1, 20, 14),
          new THREE.MeshStandardMaterial({ color: colour.hex, emissive: colour.hex, emissiveIntensity: 0.35 }),
        );
        this.viewport.marks.add(sphere);
        const label = document.createElement('div');
        label.className = 'tool-label';
        label.style.borderColor = colour.css;
        label.style.color = colour.css;
        this.labels.appendChild(label);
        tool = { sphere, label };
        this.tools.set(user.user, tool);
      }
      const [x, y, z] = tissue.nodePosition(user.grab);
      tool.sphere.position.set(x, y, z);
      tool.sphere.scale.setScalar(radius);
      tool.label.textContent = user.user === room.self ? `${user.name} (you)` : user.name;
      tool.label.dataset.user = String(user.user);
      const at = this.viewport.project(x, y, z);
      if (at) tool.label.style.transform = `translate(${at.x + 10}px, ${at.y - 24}px)`;
      key += `${user.user}:${user.grab}:${user.force},`;
    }
    for (const [id, tool] of this.tools) {
      if (seen.has(id)) continue;
      this.viewport.marks.remove(tool.sphere);
      tool.sphere.geometry.dispose();
      tool.label.remove();
      this.tools.delete(id);
    }
    // Reaction forces: an arrow at the contact along the force (mine; everyone's on the dashboard).
    const shown = new Set();
    for (const user of room.users.values()) {
      const mine = user.user === room.self;
      if (!(mine || this.sources.allForces) || user.grab === null || !user.force || user.grab >= tissue.nodeTotal)
        continue;
      const f = new THREE.Vector3(...user.force);
      const newtons = f.length();
      if (!(newtons > 1e-9)) continue;
      let arrow = this.arrows.get(user.user);
      if (!arrow) {
        arrow = new THREE.ArrowHelper(
          new THREE.Vector3(0, 1, 0),
          new THREE.Vector3(),
          0.01,
          mine ? 0xffe14d : userColour(user.user).hex,
        );
        for (const part of [arrow.line, arrow.cone]) {
          part.material.depthTest = false; // the reaction force points into the organ: draw it on top
          part.renderOrder = 10;
        }
        this.viewport.marks.add(arrow);
        this.arrows.set(user.user, arrow);
      }
      shown.add(user.user);
      arrow.position.set(...tissue.nodePosition(user.grab));
      arrow.setDirection(f.normalize());
      const length = Math.min(newtons * ARROW_M_PER_N, ARROW_MAX_M) + radius * 2;
      arrow.setLength(length, radius * 2.5, radius * 1.5);
    }
    for (const [id, arrow] of this.arrows) {
      if (shown.has(id)) continue;
      this.viewport.marks.remove(arrow);
      arrow.dispose();
      this.arrows.delete(id);
    }
    const target = this.sources.target?.() ?? null;
    this.targetMark.visible = Boolean(target);
    if (target) {
      this.targetMark.position.set(...target);
      this.targetMark.scale.setScalar(radius * 0.7);
      key += `t${target}`;
    }
    const changed = key !== this._key;
    this._key = key;
    return changed;
  }
}
