// What the server made of a mesh file (POST /api/rooms/upload/preview, server/web/upload_preview.py)
// as the upload form's lines (no DOM): the unit and how it was decided, the size in mm, the
// counts, the mass, solid or hollow, the attachment, what was done to the mesh, and the hints.

/** The form's choices as the upload's fields: units "" reads the file (its header, else a guess). */
export const BUILDS = [
  { value: 'solid', label: 'solid (a closed surface is filled)' },
  { value: 'hollow', label: 'hollow wall (a stomach, a bladder)' },
];
export const ATTACHMENTS = [
  { value: 'bottom', label: 'at its bottom' },
  { value: 'none', label: 'nowhere' },
];

const count = (n) => Number(n).toLocaleString('en');
const mm = (v) => String(v >= 1000 ? Math.round(v) : Number(v.toPrecision(3)));

/** "cm (guessed from its size)", "mm (from the file's header)", "m (as chosen)". */
export function unitsText(units, source) {
  if (source === 'argument') return `${units} (as chosen)`;
  if (source === 'file header') return `${units} (from the file's header)`;
  return `${units} (${source})`;
}

/** "252 × 163 × 148 mm". */
export function sizeText(sizeMm) {
  return `${sizeMm.map(mm).join(' × ')} mm`;
}

/** "0.94 kg", "240 kg", "3.1 g". */
export function massText(kg) {
  if (kg < 0.1) return `${(kg * 1e3).toPrecision(2)} g`;
  return `${kg < 10 ? kg.toPrecision(2) : kg.toFixed(0)} kg`;
}

/** The preview's lines: [{label, text, key}] in the form's order. */
export function previewLines(p) {
  const elements =
    p.tetrahedra === null
      ? `${count(p.surface_triangles)} surface triangles`
      : `${count(p.tetrahedra)} tetrahedra, ${count(p.surface_triangles)} surface triangles`;
  const kind =
    p.kind === 'solid' ? 'solid' : `hollow wall${p.closed === false ? ' (open surface)' : p.closed ? ' (closed)' : ''}`;
  const fixed =
    p.fixed === 'none' ? 'nowhere (it can be pulled away)' : `at its bottom (${count(p.fixed_nodes)} nodes fixed)`;
  return [
    { key: 'units', label: 'Units', text: unitsText(p.units, p.units_source) },
    { key: 'size', label: 'Size', text: sizeText(p.size_mm) },
    { key: 'counts', label: 'Mesh', text: `${count(p.nodes)} nodes, ${elements}` },
    { key: 'mass', label: 'Mass', text: `${massText(p.mass_kg)}` },
    { key: 'kind', label: 'Built', text: kind },
    { key: 'fixed', label: 'Attached', text: fixed },
    ...(p.substeps > 1 ? [{ key: 'step', label: 'Physics', text: `${p.substeps} substeps per 1 ms tick` }] : []),
  ];
}

/** The fields an upload and its preview send, from the form's values. */
export function uploadFields({ units = '', build = 'solid', fixed = 'bottom' } = {}) {
  return { units, build, fixed };
}
