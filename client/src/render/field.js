// The surgical field around the organ in the tissue look: a green drape under it with a soft
// contact shadow painted in (a blob shadow: one unlit disc, where a shadow map would
// render the scene a second time, which software GL cannot afford), a dark theatre behind, and
// the theatre's lights: a hemisphere (the lamp's white above, the drape's bounce below), a
// warm key light from above like the operating lamp and a cool fill from the other side (on a
// GPU: software GL pays for every light on every pixel).
import * as THREE from 'three';

export const THEATRE_COLOUR = 0x0f1d1c;
const DRAPE_COLOUR = 0x2f6f66;
const SEGMENTS = 48;

// The drape's rings, from its middle (0) to its edge (1, where it meets the theatre): the share
// of the drape's colour (the rest the theatre's) and the shadow's darkening. The organ's
// footprint reaches FOOTPRINT (SurgicalField.place); the shadow fades out past it. The disc is
// no larger than it must be: software GL pays for each of its pixels on every frame.
const FOOTPRINT = 0.55;
const RINGS = [
  { r: 0, drape: 1, shadow: 0.55 },
  { r: 0.45, drape: 1, shadow: 0.3 },
  { r: 0.72, drape: 1, shadow: 0 },
  { r: 0.86, drape: 0.55, shadow: 0 },
  { r: 1, drape: 0, shadow: 0 },
];

/**
 * The drape: a disc of rings whose vertex colours carry the gradient and the shadow, so a pixel
 * costs an interpolated colour (no texture fetch: software GL fills it on every frame).
 */
function drapeGeometry() {
  const drape = new THREE.Color(DRAPE_COLOUR);
  const theatre = new THREE.Color(THEATRE_COLOUR);
  const position = [];
  const colour = [];
  for (const ring of RINGS) {
    const c = theatre
      .clone()
      .lerp(drape, ring.drape)
      .multiplyScalar(1 - ring.shadow);
    const count = ring.r === 0 ? 1 : SEGMENTS;
    for (let k = 0; k < count; k++) {
      const a = (2 * Math.PI * k) / SEGMENTS;
      position.push(ring.r * Math.cos(a), 0, ring.r * Math.sin(a));
      colour.push(c.r, c.g, c.b);
    }
  }
  const index = [];
  for (let k = 0; k < SEGMENTS; k++) index.push(0, 1 + ((k + 1) % SEGMENTS), 1 + k);
  for (let ring = 1; ring < RINGS.length - 1; ring++) {
    const inner = 1 + (ring - 1) * SEGMENTS;
    const outer = inner + SEGMENTS;
    for (let k = 0; k < SEGMENTS; k++) {
      const k1 = (k + 1) % SEGMENTS;
      index.push(inner + k, inner + k1, outer + k, inner + k1, outer + k1, outer + k);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(position, 3));
  geometry.setAttribute('color', new THREE.Float32BufferAttribute(colour, 3));
  geometry.setIndex(index);
  return geometry;
}

export class SurgicalField {
  /** Adds the theatre's background, lights and drape to `scene`. */
  constructor(scene, { fill = true } = {}) {
    scene.background = new THREE.Color(THEATRE_COLOUR);
    this.lights = [
      new THREE.HemisphereLight(0xfff6ec, 0x3a2a26, 0.9),
      new THREE.DirectionalLight(0xfff1e0, 2.6), // the key: the operating lamp
      new THREE.DirectionalLight(0xcfe0ff, 0.7), // the fill
    ];
    this.lights[1].position.set(0.6, 2.0, 1.2);
    this.lights[2].position.set(-1.5, 0.6, 0.4);
    if (!fill) this.lights.pop();
    for (const light of this.lights) scene.add(light);
    this.drape = new THREE.Mesh(
      drapeGeometry(),
      new THREE.MeshBasicMaterial({ vertexColors: true, depthWrite: false }),
    );
    this.drape.name = 'drape';
    this.drape.renderOrder = -1; // under everything: drawn first, never hides the organ
    scene.add(this.drape);
  }

  /** Lay the drape under an organ's bounding box (THREE.Box3): its shadow under the footprint. */
  place(box) {
    const size = box.getSize(new THREE.Vector3());
    const centre = box.getCenter(new THREE.Vector3());
    this.drape.position.set(centre.x, box.min.y - 0.02 * size.length(), centre.z);
    this.drape.scale.set(size.x / 2 / FOOTPRINT, 1, size.z / 2 / FOOTPRINT);
  }
}
