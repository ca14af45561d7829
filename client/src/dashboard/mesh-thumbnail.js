// A still picture of an upload preview's surface (server/web/upload_preview.py: positions in m,
// triangles, at most a few thousand): one three.js render per preview, from a three-quarter
// view that fits the mesh. No animation loop: the
// form's thumbnail costs one frame each time the preview changes.
import * as THREE from 'three';

const SIZE = { width: 240, height: 160 };

export class MeshThumbnail {
  /** @param {HTMLElement} container the element the canvas goes in */
  constructor(container) {
    this.container = container;
    this.renderer = null; // made on the first picture: a dashboard without uploads needs no context
    this.mesh = null;
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x1d2430);
    this.scene.add(new THREE.HemisphereLight(0xfff4ee, 0x3a3030, 1.4));
    const key = new THREE.DirectionalLight(0xffffff, 2.0);
    key.position.set(1, 2, 1.5);
    this.scene.add(key);
    this.camera = new THREE.PerspectiveCamera(35, SIZE.width / SIZE.height, 1e-4, 100);
  }

  _renderer() {
    if (this.renderer) return this.renderer;
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true }); // kept: a still, read back by tests
    } catch {
      return null; // no WebGL: the form's lines say it all
    }
    this.renderer.setSize(SIZE.width, SIZE.height);
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.domElement.className = 'mesh-thumbnail';
    this.container.appendChild(this.renderer.domElement);
    return this.renderer;
  }

  /** Draw `surface` ({positions_m, triangles}); null clears the picture. */
  show(surface) {
    if (this.mesh) {
      this.scene.remove(this.mesh);
      this.mesh.geometry.dispose();
      this.mesh = null;
    }
    this.container.hidden = !surface;
    const renderer = surface && this._renderer();
    if (!renderer) return;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(surface.positions_m, 3));
    geometry.setIndex(surface.triangles);
    geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    this.mesh = new THREE.Mesh(
      geometry,
      new THREE.MeshStandardMaterial({ color: 0xd9776b, roughness: 0.55, side: THREE.DoubleSide }),
    );
    this.scene.add(this.mesh);
    const { center, radius } = geometry.boundingSphere;
    const distance = radius / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2));
    const direction = new THREE.Vector3(0.8, 0.6, 1).normalize();
    this.camera.position.copy(center).addScaledVector(direction, distance * 1.05);
    this.camera.near = distance / 100;
    this.camera.far = distance * 10;
    this.camera.updateProjectionMatrix();
    this.camera.lookAt(center);
    renderer.render(this.scene, this.camera);
  }

  dispose() {
    this.show(null);
    this.renderer?.dispose();
    this.renderer?.domElement.remove();
    this.renderer = null;
  }
}
