// tissue-material.js: the organ's material in each look, and its pattern's shader edits.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import * as THREE from 'three';
import { PALETTES } from '../src/render/look.js';
import { organMaterial, patternOf, shadingOf } from '../src/render/tissue-material.js';

const options = { side: THREE.FrontSide, shading: 'physical', size: 0.25 };

test('the tissue look is a wet physical material in the organ’s colour', () => {
  const material = organMaterial('tissue', PALETTES.solid, options);
  assert.equal(material.type, 'MeshPhysicalMaterial');
  assert.equal(material.color.getHex(), PALETTES.solid.base);
  assert.ok(material.clearcoat > 0 && material.clearcoatRoughness < material.roughness, 'a wet film');
  assert.ok(material.sheen > 0);
  assert.equal(material.userData.uniforms.restScale.value, 1 / 0.25);
  assert.equal(material.userData.look, 'tissue');
});

test('the box has no vessels; the organs have', () => {
  assert.equal(organMaterial('tissue', PALETTES.box, options).userData.uniforms.vesselStrength.value, 0);
  assert.ok(organMaterial('tissue', PALETTES.hollow, options).userData.uniforms.vesselStrength.value > 0);
});

test('per vertex, the noise runs in the vertex shader and the fragment shader only mixes', () => {
  const material = organMaterial('tissue', PALETTES.solid, { ...options, shading: 'phong', pattern: 'vertex' });
  const { vertexShader, fragmentShader, uniforms } = THREE.ShaderLib.phong;
  const shader = { vertexShader, fragmentShader, uniforms: { ...uniforms } };
  material.onBeforeCompile(shader);
  assert.match(shader.vertexShader, /vTissue = tissuePattern\(rest\);/);
  assert.match(shader.vertexShader, /float tissueNoise/);
  assert.doesNotMatch(shader.fragmentShader, /tissueNoise/);
  assert.match(shader.fragmentShader, /vec2 tissueMix = vTissue;/);
  assert.match(shader.fragmentShader, /uniform vec3 mottleColour;/);
});

test('the pattern edits three.js’s own physical shader at each chunk it names', () => {
  const material = organMaterial('tissue', PALETTES.hollow, options);
  const { vertexShader, fragmentShader, uniforms } = THREE.ShaderLib.physical;
  const shader = { vertexShader, fragmentShader, uniforms: { ...uniforms } };
  material.onBeforeCompile(shader);
  assert.match(shader.vertexShader, /attribute vec3 rest;/);
  assert.match(shader.vertexShader, /vRest = rest;/);
  assert.match(shader.fragmentShader, /float tissueNoise/);
  assert.match(shader.fragmentShader, /mix\(diffuseColor\.rgb, vesselColour/);
  assert.match(shader.fragmentShader, /vec2 tissueMix = tissuePattern\(vRest\);/);
  assert.match(shader.fragmentShader, /roughnessFactor \*= /);
  assert.ok(shader.fragmentShader.indexOf('tissueMix =') < shader.fragmentShader.indexOf('roughnessFactor *='));
  assert.equal(shader.uniforms.mottleColour.value.getHex(), PALETTES.hollow.mottle);
});

test('a GPU shades the tissue physically, software GL with Blinn-Phong; ?shading= picks within a look', () => {
  assert.equal(shadingOf('tissue', false), 'physical');
  assert.equal(shadingOf('tissue', true), 'phong');
  assert.equal(shadingOf('plain', false), 'standard');
  assert.equal(shadingOf('plain', true), 'lambert');
  assert.equal(shadingOf('tissue', true, 'physical'), 'physical');
  assert.throws(
    () => shadingOf('tissue', false, 'lambert'),
    /shading=lambert: for the tissue look one of physical, phong/,
  );
  const phong = organMaterial('tissue', PALETTES.hollow, { ...options, shading: 'phong' });
  assert.equal(phong.type, 'MeshPhongMaterial');
  assert.equal(phong.color.getHex(), PALETTES.hollow.base);
  assert.ok(phong.shininess > 60, 'a tight, wet highlight');
  assert.equal(phong.userData.uniforms.mottleColour.value.getHex(), PALETTES.hollow.mottle);
});

test('the pattern per pixel on a GPU, per vertex in software GL; ?pattern= picks; none leaves it out', () => {
  assert.equal(patternOf(false), 'pixel');
  assert.equal(patternOf(true), 'vertex');
  assert.equal(patternOf(true, 'pixel'), 'pixel');
  assert.throws(() => patternOf(false, 'texture'), /pattern=texture: one of pixel, vertex, none/);
  const material = organMaterial('tissue', PALETTES.solid, { ...options, pattern: 'none' });
  assert.equal(material.userData.uniforms, undefined);
  assert.equal(material.onBeforeCompile.toString(), new THREE.MeshPhysicalMaterial().onBeforeCompile.toString());
});

test('the plain look is one flat colour: Lambert in software GL, standard on a GPU', () => {
  const soft = organMaterial('plain', PALETTES.solid, { ...options, shading: 'lambert' });
  const gpu = organMaterial('plain', PALETTES.solid, { ...options, shading: 'standard' });
  assert.equal(soft.type, 'MeshLambertMaterial');
  assert.equal(gpu.type, 'MeshStandardMaterial');
  assert.equal(soft.color.getHex(), gpu.color.getHex());
  assert.equal(soft.onBeforeCompile.toString(), new THREE.MeshLambertMaterial().onBeforeCompile.toString());
});
