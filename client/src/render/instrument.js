// A user's tool: a laparoscopic grasper (an insulated shaft with a band in the user's colour, a
// steel joint and two jaws that close while the user holds the tissue) or a palpation probe
// (the same shaft and band, a steel rod ending in a ball). Which one a user holds is
// tool-choice.js's. The jaws, or the probe's tip, turn amber past the room's warning limit and
// red past its damage limit (SPEC §6.15 force_limits, look.js forceTint). Simple three.js
// geometry, shared by every instrument.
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
  // The probe: a thinner steel rod from the shaft down to a blunt ball whose surface is the tip.
  const rod = new THREE.CylinderGeometry(0.08, 0.1, 1.05, 12, 1, false);
  rod.translate(0, 0.15 + 1.05 / 2, 0);
  const ball = new THREE.SphereGeometry(PROBE_BALL, 16, 10);
  ball.translate(0, PROBE_BALL, 0);
  shared = { shaft, band, joint, jaw, rod, ball };
  return shared;
}

/** The probe's ball radius in jaw lengths (a 5 mm probe's blunt tip). */
const PROBE_BALL = 0.15;

/** The steel, the insulation and the band in the user's colour: every tool's materials. */
function toolMaterials(colour) {
  return {
    steel: new THREE.MeshStandardMaterial({ color: STEEL, metalness: 0.6, roughness: 0.25 }),
    insulation: new THREE.MeshStandardMaterial({ color: 0x3c424c, metalness: 0.2, roughness: 0.35 }),
    band: new THREE.MeshStandardMaterial({ color: colour, emissive: colour, emissiveIntensity: 0.35 }),
  };
}

const STEEL = 0xdde2e8;

/** Colour `material` (the jaws or the probe's tip) with a force tint, or give it the steel back. */
function applyTint(material, tint) {
  material.color.set(tint ?? STEEL);
  material.emissive.set(tint ?? 0x000000);
  material.emissiveIntensity = tint === null ? 0 : 0.6;
}

/**
 * What every tool has: a group named `name` holding its meshes, the user's `colour` on its
 * band, a force tint on `tinted` (the material of its jaws or tip), `place` and `dispose`.
 */
class Tool {
  constructor(colour, name) {
    this.colour = colour;
    this.group = new THREE.Group();
    this.group.name = name;
    const materials = toolMaterials(colour);
    this.steel = materials.steel;
    this.insulation = materials.insulation;
    this.bandMaterial = materials.band;
    this.tinted = this.steel;
    this.tint = null;
  }

  /** A mesh of `geometry_` in `material`, named `name`, added to the group. */
  addMesh(geometry_, material, name) {
    const mesh = new THREE.Mesh(geometry_, material);
    mesh.name = name;
    this.group.add(mesh);
    return mesh;
  }

  /** The jaws' or the tip's tint (hex; look.js forceTint) or null for plain steel. */
  setTint(tint) {
    if (tint === this.tint) return false;
    this.tint = tint;
    this.group.userData.tint = tint;
    applyTint(this.tinted, tint);
    return true;
  }

  /**
   * Put the tool's tip (the jaws' tip, the probe ball's far point) at `tip` (THREE.Vector3) with
   * the shaft along `axis` (unit, from the tip out), sized so a jaw is `jawLength` m long.
   */
  place(tip, axis, jawLength) {
    this.group.position.copy(tip);
    this.group.quaternion.setFromUnitVectors(UP, axis);
    this.group.scale.setScalar(jawLength);
  }

  /** The meshes' own materials (the geometry is shared and stays). */
  dispose() {
    for (const material of new Set([this.steel, this.tinted, this.insulation, this.bandMaterial])) material.dispose();
  }
}

/** A laparoscopic grasper: the shaft, the band, a steel joint and two jaws that close. */
export class Instrument extends Tool {
  /** @param {number} colour the user's colour (hex). */
  constructor(colour) {
    super(colour, 'instrument');
    const parts = geometry();
    this.jawSteel = this.steel.clone();
    this.tinted = this.jawSteel;
    this.addMesh(parts.shaft, this.insulation, 'shaft');
    this.addMesh(parts.band, this.bandMaterial, 'band');
    this.addMesh(parts.joint, this.steel, 'joint');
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
}

/** A palpation probe: the grasper's shaft and band, a steel rod and a blunt ball at the tip. */
export class Probe extends Tool {
  /** @param {number} colour the user's colour (hex). */
  constructor(colour) {
    super(colour, 'probe');
    const parts = geometry();
    this.tipSteel = this.steel;
    this.addMesh(parts.shaft, this.insulation, 'shaft');
    this.addMesh(parts.band, this.bandMaterial, 'band');
    this.addMesh(parts.rod, this.tipSteel, 'rod');
    this.addMesh(parts.ball, this.tipSteel, 'ball');
  }

  /** A probe has no jaws: nothing to close. */
  setClosure() {
    return false;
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
