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
// octave for the mottling, one ridged for the vessels: three noise lookups a pixel (or, in
// software GL, a vertex: `pattern: 'vertex'`).
const NOISE = /* glsl */ `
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
// How much of the mottling's and the vessels' colours a rest point gets.
vec2 tissuePattern(vec3 rest) {
  vec3 at = rest * restScale;
  float mottle = 0.65 * tissueNoise(at * ${MOTTLE_CYCLES.toFixed(1)}) + 0.35 * tissueNoise(at * ${(MOTTLE_CYCLES * 2.7).toFixed(1)});
  float ridge = abs(tissueNoise(at * ${VESSEL_CYCLES.toFixed(1)} + 7.3) - 0.5);
  return vec2(smoothstep(0.3, 0.8, mottle) * 0.55, (1.0 - smoothstep(0.0, 0.025, ridge)) * vesselStrength);
}
`;

const COLOUR = /* glsl */ `
#include <color_fragment>
vec2 tissueMix = TISSUE_MIX;
diffuseColor.rgb = mix(diffuseColor.rgb, mottleColour, tissueMix.x);
diffuseColor.rgb = mix(diffuseColor.rgb, vesselColour, tissueMix.y);
`;

const ROUGHNESS = /* glsl */ `
#include <roughnessmap_fragment>
roughnessFactor *= 0.75 + 0.9 * tissueMix.x;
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

/** Where the pattern is evaluated: `?pattern=` pixel, vertex or none; else per pixel on a GPU, per vertex in software GL. */
export function patternOf(software, asked = null) {
  if (asked === null || asked === '') return software ? 'vertex' : 'pixel';
  if (!PATTERNS.includes(asked)) throw new RangeError(`pattern=${asked}: one of ${PATTERNS.join(', ')}`);
  return asked;
}

export const PATTERNS = Object.freeze(['pixel', 'vertex', 'none']);

/** The wet tissue's lighting model for software GL: Blinn-Phong with a tight highlight. */
function phongTissue(palette, side) {
  return new THREE.MeshPhongMaterial({
    color: palette.base,
    specular: 0x2e2e2e,
    shininess: 120,
    emissive: palette.base,
    emissiveIntensity: 0.08,
    side,
  });
}

/**
 * The organ's material.
 * @param {'tissue'|'plain'} look
 * @param {{base: number, mottle: number, vessel: number, sheen: number}} palette look.js PALETTES
 * @param {{side: THREE.Side, shading: string, size: number, pattern?: string}} options
 *   shading: shadingOf's; size: the organ's bounding-box diagonal, m (the pattern's scale);
 *   pattern: patternOf's
 */
export function organMaterial(look, palette, { side, shading, size, pattern = 'pixel' }) {
  if (look === 'plain') {
    const material =
      shading === 'lambert'
        ? new THREE.MeshLambertMaterial({ color: PLAIN_COLOUR, side })
        : new THREE.MeshStandardMaterial({ color: PLAIN_COLOUR, roughness: 0.55, metalness: 0.0, side });
    material.userData.look = 'plain';
    return material;
  }
  const material = shading === 'phong' ? phongTissue(palette, side) : physicalTissue(palette, side);
  if (pattern === 'none') {
    material.userData.look = 'tissue';
    return material;
  }
  return patterned(material, palette, size, pattern);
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

/**
 * Adds the procedural mottling and vessels (and, where it has one, the roughness's variation),
 * evaluated `where`: 'pixel' or 'vertex'.
 */
function patterned(material, palette, size, where) {
  const uniforms = {
    mottleColour: { value: new THREE.Color(palette.mottle) },
    vesselColour: { value: new THREE.Color(palette.vessel) },
    restScale: { value: size > 0 ? 1 / size : 1 },
    vesselStrength: { value: palette.vessel === palette.mottle ? 0 : 0.5 },
  };
  const perVertex = where === 'vertex';
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    // Per pixel the rest position is interpolated and the noise taken in the fragment shader;
    // per vertex the noise is taken at the nodes and its mix interpolated (cheaper, coarser).
    const vertexHead = perVertex ? `${NOISE}\nvarying vec2 vTissue;` : 'varying vec3 vRest;';
    const fragmentHead = perVertex
      ? NOISE.split('float tissueHash')[0] + 'varying vec2 vTissue;'
      : `${NOISE}\nvarying vec3 vRest;`;
    shader.vertexShader = shader.vertexShader
      .replace('#include <common>', `#include <common>\nattribute vec3 rest;\n${vertexHead}`)
      .replace(
        '#include <begin_vertex>',
        `#include <begin_vertex>\n${perVertex ? 'vTissue = tissuePattern(rest);' : 'vRest = rest;'}`,
      );
    shader.fragmentShader = shader.fragmentShader
      .replace('#include <common>', `#include <common>\n${fragmentHead}`)
      .replace(
        '#include <color_fragment>',
        COLOUR.replace('TISSUE_MIX', perVertex ? 'vTissue' : 'tissuePattern(vRest)'),
      )
      .replace('#include <roughnessmap_fragment>', ROUGHNESS);
  };
  material.customProgramCacheKey = () => `softroom-tissue-${material.type}-${where}`;
  material.userData.look = 'tissue';
  material.userData.uniforms = uniforms;
  return material;
}
