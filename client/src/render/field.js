// The surgical field around the organ in the tissue look: a green drape under it with a soft
// contact shadow painted in (a blob shadow: one unlit textured quad, where a shadow map would
// render the scene a second time, which software GL cannot afford), a dark theatre behind, and
// the theatre's lights: a hemisphere (the lamp's white above, the drape's bounce below), a
// warm key light from above like the operating lamp and a cool fill from the other side.
import * as THREE from 'three';

export const THEATRE_COLOUR = 0x0f1d1c;
const DRAPE_COLOUR = '#2f6f66';
const TEXTURE_PX = 256;

/** The drape's texture: the drape's green fading into the theatre, the organ's shadow in its middle. */
function drapeTexture() {
  const canvas = document.createElement('canvas');
  canvas.width = canvas.height = TEXTURE_PX;
  const g = canvas.getContext('2d');
  const half = TEXTURE_PX / 2;
  const drape = g.createRadialGradient(half, half, 0, half, half, half);
  drape.addColorStop(0, DRAPE_COLOUR);
  drape.addColorStop(0.55, DRAPE_COLOUR);
  drape.addColorStop(1, `#${THEATRE_COLOUR.toString(16).padStart(6, '0')}`);
  g.fillStyle = drape;
  g.fillRect(0, 0, TEXTURE_PX, TEXTURE_PX);
  // The shadow covers the organ's footprint (the middle 40 % of the quad) and fades past it.
  const shadow = g.createRadialGradient(half, half, 0, half, half, TEXTURE_PX * 0.28);
  shadow.addColorStop(0, 'rgba(0, 0, 0, 0.55)');
  shadow.addColorStop(0.6, 'rgba(0, 0, 0, 0.3)');
  shadow.addColorStop(1, 'rgba(0, 0, 0, 0)');
  g.fillStyle = shadow;
  g.fillRect(0, 0, TEXTURE_PX, TEXTURE_PX);
  const texture = new THREE.CanvasTexture(canvas);
  texture.colorSpace = THREE.SRGBColorSpace;
  return texture;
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
      new THREE.PlaneGeometry(1, 1),
      new THREE.MeshBasicMaterial({ map: drapeTexture(), depthWrite: false }),
    );
    this.drape.name = 'drape';
    this.drape.rotation.x = -Math.PI / 2;
    this.drape.renderOrder = -1; // under everything: drawn first, never hides the organ
    scene.add(this.drape);
  }

  /** Lay the drape under an organ's bounding box (THREE.Box3): its shadow under the footprint. */
  place(box) {
    const size = box.getSize(new THREE.Vector3());
    const centre = box.getCenter(new THREE.Vector3());
    const footprint = Math.max(size.x, size.z);
    const span = footprint / 0.4; // the shadow's 40 % of the quad is the footprint
    this.drape.position.set(centre.x, box.min.y - 0.02 * size.length(), centre.z);
    this.drape.scale.set(span * (size.x / footprint), span * (size.z / footprint), 1);
  }
}
