// The organ's surface material. The tissue look: a wet tissue, physically based (three.js's
// MeshPhysicalMaterial: a clearcoat for the wet film's sharp highlight over a rougher tissue,
// a sheen for the soft back-scatter at grazing angles, a faint emissive warmth standing in for
// subsurface scattering), its colour mottled and veined by a procedural noise of the node's
// rest position, so the pattern moves with the tissue as it deforms (no UVs needed). The plain
// look: one flat colour, Lambert in software GL, standard elsewhere (docs/decisions/tissue-look.md).
import * as THREE from 'three';

const PLAIN_COLOUR = 0xd9776b;

/** Pattern scales, in cycles per organ size: the mottling's (lobules) and the vessels'. */
const MOTTLE_CYCLES = 28;
const VESSEL_CYCLES = 5;

// 3-D value noise (a hash of the lattice corners, smoothstep blend; Inigo Quilez's form), one
// octave for the mottling, one ridged for the vessels: three noise lookups a pixel.
const NOISE = /* glsl */ `
varying vec3 vRest;
uniform vec3 mottleColour;
uniform vec3 vesselColour;
uniform float restScale;
uniform float vesselStrength;
float tissueHash(vec3 p) {
  p = fract(p * 0.3183099 + 0.1);
  p *= 17.0;
  return fract(p.x * p.y * p.z * (p.x + p.y + p.z));
}
float tissueNoise(vec3 x) {
  vec3 i = floor(x);
  vec3 f = fract(x);
  f = f * f * (3.0 - 2.0 * f);
  return mix(
    mix(mix(tissueHash(i), tissueHash(i + vec3(1, 0, 0)), f.x),
        mix(tissueHash(i + vec3(0, 1, 0)), tissueHash(i + vec3(1, 1, 0)), f.x), f.y),
    mix(mix(tissueHash(i + vec3(0, 0, 1)), tissueHash(i + vec3(1, 0, 1)), f.x),
        mix(tissueHash(i + vec3(0, 1, 1)), tissueHash(i + vec3(1, 1, 1)), f.x), f.y), f.z);
}
`;

const COLOUR = /* glsl */ `
#include <color_fragment>
vec3 tissueAt = vRest * restScale;
float mottle = 0.65 * tissueNoise(tissueAt * ${MOTTLE_CYCLES.toFixed(1)}) + 0.35 * tissueNoise(tissueAt * ${(MOTTLE_CYCLES * 2.7).toFixed(1)});
diffuseColor.rgb = mix(diffuseColor.rgb, mottleColour, smoothstep(0.3, 0.8, mottle) * 0.55);
float ridge = abs(tissueNoise(tissueAt * ${VESSEL_CYCLES.toFixed(1)} + 7.3) - 0.5);
diffuseColor.rgb = mix(diffuseColor.rgb, vesselColour, (1.0 - smoothstep(0.0, 0.025, ridge)) * vesselStrength);
`;

const ROUGHNESS = /* glsl */ `
#include <roughnessmap_fragment>
roughnessFactor *= 0.75 + 0.5 * mottle;
`;

/** The shading models a look can use (`?shading=`); the first of each look's is a GPU's default. */
export const SHADINGS = Object.freeze({ tissue: ['physical', 'phong'], plain: ['standard', 'lambert'] });

/** The shading for a look: `asked` (`?shading=`) if given, else the GPU's or software GL's default. */
export function shadingOf(look, software, asked = null) {
  const allowed = SHADINGS[look];
  if (asked === null || asked === '') return allowed[software ? 1 : 0];
  if (!allowed.includes(asked))
    throw new RangeError(`shading=${asked}: for the ${look} look one of ${allowed.join(', ')}`);
  return asked;
}

/** The wet tissue's lighting model for software GL: Blinn-Phong with a tight highlight. */
function phongTissue(palette, side) {
  return new THREE.MeshPhongMaterial({
    color: palette.base,
    specular: 0x5a5a5a,
    shininess: 70,
    emissive: palette.base,
    emissiveIntensity: 0.08,
    side,
  });
}

/**
 * The organ's material.
 * @param {'tissue'|'plain'} look
 * @param {{base: number, mottle: number, vessel: number, sheen: number}} palette look.js PALETTES
 * @param {{side: THREE.Side, shading: string, size: number}} options shading: shadingOf's;
 *   size: the organ's bounding-box diagonal, m (the pattern's scale)
 */
export function organMaterial(look, palette, { side, shading, size, pattern = true }) {
  if (look === 'plain') {
    const material =
      shading === 'lambert'
        ? new THREE.MeshLambertMaterial({ color: PLAIN_COLOUR, side })
        : new THREE.MeshStandardMaterial({ color: PLAIN_COLOUR, roughness: 0.55, metalness: 0.0, side });
    material.userData.look = 'plain';
    return material;
  }
  const material = shading === 'phong' ? phongTissue(palette, side) : physicalTissue(palette, side);
  if (!pattern) {
    material.userData.look = 'tissue';
    return material;
  }
  return patterned(material, palette, size);
}

function physicalTissue(palette, side) {
  return new THREE.MeshPhysicalMaterial({
    color: palette.base,
    roughness: 0.55,
    metalness: 0.0,
    clearcoat: 0.7,
    clearcoatRoughness: 0.12,
    sheen: 0.4,
    sheenRoughness: 0.45,
    sheenColor: palette.sheen,
    emissive: palette.base,
    emissiveIntensity: 0.08,
    side,
  });
}

/** Adds the procedural mottling and vessels (and, where it has one, the roughness's variation). */
function patterned(material, palette, size) {
  const uniforms = {
    mottleColour: { value: new THREE.Color(palette.mottle) },
    vesselColour: { value: new THREE.Color(palette.vessel) },
    restScale: { value: size > 0 ? 1 / size : 1 },
    vesselStrength: { value: palette.vessel === palette.mottle ? 0 : 0.5 },
  };
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    shader.vertexShader = shader.vertexShader
      .replace('#include <common>', '#include <common>\nattribute vec3 rest;\nvarying vec3 vRest;')
      .replace('#include <begin_vertex>', '#include <begin_vertex>\nvRest = rest;');
    shader.fragmentShader = shader.fragmentShader
      .replace('#include <common>', `#include <common>\n${NOISE}`)
      .replace('#include <color_fragment>', COLOUR)
      .replace('#include <roughnessmap_fragment>', ROUGHNESS);
  };
  material.customProgramCacheKey = () => `softroom-tissue-${material.type}`;
  material.userData.look = 'tissue';
  material.userData.uniforms = uniforms;
  return material;
}
