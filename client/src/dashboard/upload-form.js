// The mesh part of the dashboard's "New room" form (issue 20, item 1): the file, its unit, solid
// or hollow, the attachment, and what the server made of them (POST /api/rooms/upload/preview)
// before the room is made: the unit read or guessed, the size in mm, the counts, the mass, what
// was done to the mesh, the hints, a thumbnail, or why the file is refused. Each change of the
// file or a choice asks again; an answer to an older question is dropped.
import { escapeHtml } from '../ui/users.js';
import { MeshThumbnail } from './mesh-thumbnail.js';
import { ATTACHMENTS, BUILDS, previewLines, uploadFields } from './upload-preview-model.js';

const MESH_TYPES = '.msh,.vtk,.vtu,.mesh,.inp,.obj,.stl,.ply,.off';
const options = (list) => list.map((o) => `<option value="${o.value}">${o.label}</option>`).join('');

const TEMPLATE = `
  <label>Or a mesh file <input type="file" name="mesh" accept="${MESH_TYPES}"></label>
  <label>Units <select name="units"><option value="">from the file, else guessed</option><option>m</option><option>cm</option><option>mm</option></select></label>
  <label>Built <select name="build">${options(BUILDS)}</select></label>
  <label>Attached <select name="fixed">${options(ATTACHMENTS)}</select></label>
  <section class="upload-preview" data-k="preview" aria-live="polite" hidden>
    <h3 data-k="preview-title"></h3>
    <div class="upload-thumbnail" data-k="thumbnail" hidden></div>
    <dl data-k="preview-lines"></dl>
    <ul class="upload-notes" data-k="preview-changes"></ul>
    <ul class="upload-notes upload-hints" data-k="preview-hints"></ul>
    <p class="error" data-k="preview-error" role="alert"></p>
  </section>`;

export class UploadForm {
  /**
   * @param {HTMLElement} element where the fields go (inside the "New room" form)
   * @param {{api: () => import('./rooms-api.js').RoomsApi | null}} hooks
   */
  constructor(element, hooks) {
    this.element = element;
    this.hooks = hooks;
    element.innerHTML = TEMPLATE;
    this.k = Object.fromEntries([...element.querySelectorAll('[data-k]')].map((e) => [e.dataset.k, e]));
    this.input = (name) => element.querySelector(`[name=${name}]`);
    this.thumbnail = new MeshThumbnail(this.k.thumbnail);
    this.asked = 0; // the number of the latest question; older answers are dropped
    this.preview = null; // the latest answer's data, or null
    for (const name of ['mesh', 'units', 'build', 'fixed']) {
      this.input(name).addEventListener('change', () => this.ask());
    }
  }

  get file() {
    return this.input('mesh').files[0] ?? null;
  }

  /** The upload's fields as chosen (units "" reads the file). */
  fields() {
    return uploadFields({
      units: this.input('units').value,
      build: this.input('build').value,
      fixed: this.input('fixed').value,
    });
  }

  /** Ask the server what it makes of the file as chosen, and show it. */
  async ask() {
    const file = this.file;
    const api = this.hooks.api();
    const number = ++this.asked;
    if (!file || !api) return this._show(null);
    this.k.preview.hidden = false;
    this.k['preview-title'].textContent = `${file.name}: reading…`;
    this.element.dataset.preview = 'loading';
    const answer = await api.preview(file, this.fields());
    if (number !== this.asked) return;
    this._show(answer, file.name);
  }

  _show(answer, name = '') {
    this.preview = answer?.ok ? answer.data : null;
    this.element.dataset.preview = answer === null ? '' : answer.ok ? 'ok' : 'refused';
    this.k.preview.hidden = answer === null;
    const p = this.preview;
    this.k['preview-title'].textContent =
      answer === null ? '' : p ? `${p.file}: what the room will simulate` : `${name}: refused`;
    this.k['preview-error'].textContent =
      answer && !answer.ok ? `${answer.problem} Change a choice above or the file.` : '';
    this.k['preview-lines'].innerHTML = p
      ? previewLines(p)
          .map((l) => `<div data-line="${l.key}"><dt>${l.label}</dt><dd>${escapeHtml(l.text)}</dd></div>`)
          .join('')
      : '';
    const notes = (items) => items.map((t) => `<li>${escapeHtml(t)}</li>`).join('');
    this.k['preview-changes'].innerHTML = p ? notes(p.changes) : '';
    this.k['preview-hints'].innerHTML = p ? notes(p.hints.map((h) => `Hint: ${h}`)) : '';
    this.thumbnail.show(p?.surface ?? null);
  }

  /** After a room was made: the form empty again. */
  clear() {
    this.input('mesh').value = '';
    this.asked++;
    this._show(null);
  }
}
