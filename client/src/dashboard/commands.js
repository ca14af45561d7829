// The instructor's commands (SPEC §6.8–6.13) as a panel of buttons and two small forms; each
// control emits a command object, and the panel shows the room's settings as they change.
import { escapeHtml } from '../ui/users.js';

/** The set_material command from the form's values (SPEC §6.10). */
export function materialCommand(values) {
  return {
    type: 'set_material',
    material: {
      stiffness_n_per_m: [Number(values.kx), Number(values.ky), Number(values.kz)],
      retardation_time_s: Number(values.retardation),
      relaxation_ratio: Number(values.ratio),
      relaxation_time_s: Number(values.relaxation),
      stiffening: Number(values.stiffening),
    },
  };
}

export class Commands {
  constructor(element, emit) {
    this.element = element;
    this.emit = emit;
    element.innerHTML = `
      <fieldset><legend>Room</legend>
        <button data-cmd="freeze">Freeze</button><button data-cmd="resume">Resume</button>
        <button data-cmd="reset">Reset</button> <span data-k="settings"></span></fieldset>
      <fieldset><legend>Material</legend><form data-form="material">
        k (N/m) <input name="kx" type="number" step="any" min="0"><input name="ky" type="number" step="any" min="0"><input name="kz" type="number" step="any" min="0"><br>
        τ retard. (s) <input name="retardation" type="number" step="any" min="0">
        ratio <input name="ratio" type="number" step="any" min="0">
        τ relax. (s) <input name="relaxation" type="number" step="any" min="0">
        β <input name="stiffening" type="number" step="any" min="0">
        <button type="submit">Set material</button></form></fieldset>
      <fieldset><legend>Depth</legend><form data-form="depth">
        <select name="policy"><option>fixed</option><option>adaptive</option></select>
        n <input name="depth" type="number" min="1" max="64" step="1">
        <button type="submit">Set depth</button></form></fieldset>`;
    element.addEventListener('click', (event) => {
      const cmd = event.target.closest('[data-cmd]')?.dataset.cmd;
      if (cmd) emit({ type: cmd });
    });
    const material = element.querySelector('[data-form=material]');
    material.addEventListener('submit', (event) => {
      event.preventDefault();
      emit(materialCommand(Object.fromEntries(new FormData(material))));
    });
    const depth = element.querySelector('[data-form=depth]');
    depth.addEventListener('submit', (event) => {
      event.preventDefault();
      emit({ type: 'set_depth', policy: depth.policy.value, depth: Number(depth.depth.value) });
    });
    this.forms = { material, depth };
    // A form the instructor is editing is never overwritten by a live settings update (a
    // resume's room_changed used to reset a half-filled depth form before its submit).
    this.edited = { material: false, depth: false };
    this.shown = { material: null, depth: null };
    for (const [name, form] of Object.entries(this.forms)) {
      const mark = () => {
        this.edited[name] = true;
      };
      form.addEventListener('input', mark);
      form.addEventListener('change', mark);
      form.addEventListener('submit', () => {
        this.edited[name] = false;
      });
    }
  }

  /**
   * Show the room's settings (SPEC §7.1). Each form is filled the first time and when its own
   * settings change, unless the instructor has edited it since (then it waits for the submit).
   */
  settings(settings) {
    const text = `${settings.frozen ? 'frozen' : 'running'} · ${settings.physics_hz} Hz physics · ${settings.send_hz} Hz send · depth ${settings.depth_policy} ${settings.depth}`;
    this.element.querySelector('[data-k=settings]').innerHTML = escapeHtml(text);
    const materialKey = JSON.stringify(settings.material);
    if (materialKey !== this.shown.material && !this.edited.material) {
      this.shown.material = materialKey;
      const m = settings.material;
      const f = this.forms.material;
      [f.kx.value, f.ky.value, f.kz.value] = m.stiffness_n_per_m;
      f.retardation.value = m.retardation_time_s;
      f.ratio.value = m.relaxation_ratio;
      f.relaxation.value = m.relaxation_time_s;
      f.stiffening.value = m.stiffening;
    }
    const depthKey = `${settings.depth_policy} ${settings.depth}`;
    if (depthKey !== this.shown.depth && !this.edited.depth) {
      this.shown.depth = depthKey;
      this.forms.depth.policy.value = settings.depth_policy;
      this.forms.depth.depth.value = settings.depth;
    }
  }
}
