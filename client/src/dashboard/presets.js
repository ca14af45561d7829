// Tissue presets by organ for the instructor's material form: a published Young's modulus per
// tissue, turned into the room's per-axis spring stiffness (SPEC §6.10) by one stated rule,
// k = E · h, h the organ's node spacing (docs/tissue-presets.md: the data, its sources, the
// rule and its limits). A preset sets the stiffness only; the viscoelastic fields stay.

/**
 * Young's modulus E, kPa, per preset (docs/tissue-presets.md). Shear moduli μ measured in
 * nearly incompressible tissue are converted with E = 3μ.
 */
export const PRESETS = Object.freeze({
  soft: { label: 'soft (gastric mucosa)', youngKpa: 1.7 },
  liver: { label: 'liver (healthy)', youngKpa: 4.1 },
  stomach: { label: 'stomach wall (muscularis)', youngKpa: 10.3 },
  firm: { label: 'firm (cardiac muscularis, stiffer than a cirrhotic liver)', youngKpa: 23.9 },
});

/** Most surface edges sampled for the spacing (a median needs no more). */
const SPACING_SAMPLE_EDGES = 30_000;

/**
 * The organ's node spacing h, m: the median length of its render surface's triangle edges at
 * rest (a lattice's faces: its spacing; a mesh's: its typical edge).
 * @param {Float32Array|number[]} rest node positions, x y z per node
 * @param {Uint32Array|number[]} triangle three node indices per triangle
 */
export function nodeSpacing(rest, triangle) {
  const triangles = Math.floor(triangle.length / 3);
  if (!triangles) return null;
  const stride = Math.max(1, Math.floor((triangles * 3) / SPACING_SAMPLE_EDGES));
  const lengths = [];
  for (let e = 0; e < triangles * 3; e += stride) {
    const t = e - (e % 3);
    const a = triangle[e];
    const b = triangle[t + (((e % 3) + 1) % 3)];
    lengths.push(
      Math.hypot(rest[3 * a] - rest[3 * b], rest[3 * a + 1] - rest[3 * b + 1], rest[3 * a + 2] - rest[3 * b + 2]),
    );
  }
  lengths.sort((x, y) => x - y);
  const median = lengths[Math.floor(lengths.length / 2)];
  return median > 0 ? median : null;
}

/** The rule: spring stiffness k = E · h, N/m, for E in kPa and h in m. */
export function stiffnessFor(youngKpa, spacingM) {
  return youngKpa * 1000 * spacingM;
}

/** The rule backwards: the Young's modulus, kPa, that a stiffness k (N/m) stands for. */
export function youngFor(stiffnessNPerM, spacingM) {
  return stiffnessNPerM / spacingM / 1000;
}

/**
 * The material a preset gives: `current` (a wire material, SPEC §6.10) with the preset's
 * isotropic stiffness, rounded to 3 significant figures.
 */
export function presetMaterial(name, spacingM, current) {
  const preset = PRESETS[name];
  if (!preset) throw new RangeError(`no preset ${name}: one of ${Object.keys(PRESETS).join(', ')}`);
  if (!(spacingM > 0)) throw new RangeError('the organ has no node spacing yet (no welcome)');
  const k = Number(stiffnessFor(preset.youngKpa, spacingM).toPrecision(3));
  return { ...current, stiffness_n_per_m: [k, k, k] };
}
