// A user's tool as a laparoscopic grasper: an insulated shaft with a band in the user's
// colour, a steel joint and two jaws that close while the user holds the tissue. The jaws turn
// amber past the room's warning limit and red past its damage limit (SPEC §6.15 force_limits,
// look.js forceTint). Simple three.js geometry: six meshes, shared by every instrument.
import * as THREE from 'three';

/** Jaw opening, radians from the shaft's axis: wide open, and closed on the tissue. */
const JAW_OPEN = 0.42;
const JAW_CLOSED = 0.05;
/** Time the jaws take to close after a grab starts, ms. */
export const CLOSE_MS = 180;
/** Shaft length in jaw lengths (a 5 mm laparoscopic grasper: 20 mm jaws on a long shaft). */
const SHAFT_JAWS = 7;

let shared = null;

/** Geometry shared by every instrument (unit jaw length; the tip at the origin, the shaft along +y). */
function geometry() {
  if (shared) return shared;
  const shaft = new THREE.CylinderGeometry(0.16, 0.16, SHAFT_JAWS, 16, 1, false);
  shaft.translate(0, 1.15 + SHAFT_JAWS / 2, 0);
  const band = new THREE.CylinderGeometry(0.18, 0.18, 0.7, 16, 1, false);
  band.translate(0, 1.9, 0);
  const joint = new THREE.CylinderGeometry(0.17, 0.14, 0.3, 16, 1, false);
  joint.translate(0, 1.05, 0);
  // A jaw hangs from its pivot (the origin of its own group) down to the tip, serrated side in.
  const jaw = new THREE.BoxGeometry(0.13, 1.0, 0.28);
  jaw.translate(0.065, -0.5, 0);
  shared = { shaft, band, joint, jaw };
  return shared;
}

export class Instrument {
  /** @param {number} colour the user's colour (hex). */
  constructor(colour) {
    const parts = geometry();
    this.colour = colour;
    this.group = new THREE.Group();
    this.group.name = 'instrument';
    this.steel = new THREE.MeshStandardMaterial({ color: 0xdde2e8, metalness: 0.6, roughness: 0.25 });
    this.jawSteel = this.steel.clone();
    this.insulation = new THREE.MeshStandardMaterial({ color: 0x3c424c, metalness: 0.2, roughness: 0.35 });
    this.bandMaterial = new THREE.MeshStandardMaterial({ color: colour, emissive: colour, emissiveIntensity: 0.35 });
    const add = (geometry_, material, name) => {
      const mesh = new THREE.Mesh(geometry_, material);
      mesh.name = name;
      this.group.add(mesh);
      return mesh;
    };
    add(parts.shaft, this.insulation, 'shaft');
    add(parts.band, this.bandMaterial, 'band');
    add(parts.joint, this.steel, 'joint');
    this.jaws = [1, -1].map((sign) => {
      const pivot = new THREE.Group();
      pivot.name = 'jaw';
      pivot.position.set(0, 1.0, 0);
      const mesh = new THREE.Mesh(parts.jaw, this.jawSteel);
      mesh.scale.x = sign; // the two jaws mirror each other across the shaft
      pivot.add(mesh);
      this.group.add(pivot);
      return { pivot, sign };
    });
    this.closure = -1;
    this.tint = null;
    this.setClosure(0);
  }

  /** How far the jaws are closed, 0 (open) to 1 (closed on the tissue). */
  setClosure(closure) {
    const c = Math.min(Math.max(closure, 0), 1);
    if (c === this.closure) return false;
    this.closure = c;
    this.group.userData.closure = c;
    const angle = JAW_OPEN + (JAW_CLOSED - JAW_OPEN) * c;
    for (const { pivot, sign } of this.jaws) pivot.rotation.z = sign * angle;
    return true;
  }

  /** The jaws' tint (hex; look.js forceTint) or null for plain steel. */
  setTint(tint) {
    if (tint === this.tint) return false;
    this.tint = tint;
    this.group.userData.tint = tint;
    this.jawSteel.color.set(tint ?? 0xdde2e8);
    this.jawSteel.emissive.set(tint ?? 0x000000);
    this.jawSteel.emissiveIntensity = tint === null ? 0 : 0.6;
    return true;
  }

  /**
   * Put the jaws' tip at `tip` (THREE.Vector3) with the shaft along `axis` (unit, from the tip
   * out), sized so a jaw is `jawLength` m long.
   */
  place(tip, axis, jawLength) {
    this.group.position.copy(tip);
    this.group.quaternion.setFromUnitVectors(UP, axis);
    this.group.scale.setScalar(jawLength);
  }

  /** The meshes' own materials (the geometry is shared and stays). */
  dispose() {
    for (const material of [this.steel, this.jawSteel, this.insulation, this.bandMaterial]) material.dispose();
  }
}

const UP = new THREE.Vector3(0, 1, 0);

/**
 * The shaft's axis for a tool at a surface point: out of the surface, tilted up and towards
 * the viewer (a laparoscopic port is above the field, and a tool behind the organ stays seen).
 */
export function shaftAxis(normal, toCamera, out = new THREE.Vector3()) {
  out.copy(normal).multiplyScalar(0.6).addScaledVector(UP, 0.5).addScaledVector(toCamera, 0.4);
  if (out.lengthSq() < 1e-12) out.copy(UP);
  return out.normalize();
}
