// The instructor's assessment control: the room's warning and damage limits and its task, sent
// as `set_assessment` (assessment.js checks them first). Filled from the room's settings as they
// change, unless the instructor is editing it (then it waits for the submit, as commands.js).
import { escapeHtml } from '../ui/users.js';
import { assessmentValues, checkAssessment, KNOWN_TASKS } from './assessment.js';

export class AssessmentControl {
  /** @param {HTMLElement} element filled here @param {(command: object) => void} emit */
  constructor(element, emit) {
    this.element = element;
    this.emit = emit;
    this.edited = false;
    this.shown = null;
    const options = KNOWN_TASKS.map((t) => `<option value="${t}"></option>`).join('');
    element.innerHTML = `<fieldset><legend>Assessment</legend><form data-form="assessment" novalidate>
        <label title="the gauge and the charts warn from this force">warning N <input name="warning" type="number" step="any" min="0" inputmode="decimal"></label>
        <label title="a pull past this would damage the tissue">damage N <input name="damage" type="number" step="any" min="0" inputmode="decimal"></label>
        <label>task <input name="task" list="assessment-tasks" autocomplete="off" placeholder="none"></label>
        <datalist id="assessment-tasks">${options}</datalist>
        <button type="submit">Set limits and task</button>
        <p class="hint" data-k="now"></p>
        <p class="error" data-k="error" role="alert"></p></form></fieldset>`;
    this.form = element.querySelector('form');
    this.k = Object.fromEntries([...element.querySelectorAll('[data-k]')].map((e) => [e.dataset.k, e]));
    this.form.addEventListener('submit', (event) => {
      event.preventDefault();
      this.submit();
    });
    const mark = () => {
      this.edited = true;
    };
    this.form.addEventListener('input', mark);
    this.form.addEventListener('change', mark);
  }

  submit() {
    const form = this.form;
    for (const input of form.querySelectorAll('input')) input.removeAttribute('aria-invalid');
    const { command, problems } = checkAssessment(Object.fromEntries(new FormData(form)));
    if (!command) {
      for (const name of Object.keys(problems)) form[name].setAttribute('aria-invalid', 'true');
      this.k.error.textContent = Object.values(problems).join('; ');
      return;
    }
    this.k.error.textContent = '';
    this.edited = false;
    try {
      this.emit(command);
    } catch (e) {
      this.k.error.textContent = `not sent: ${e.message}`; // the codec's check (SPEC §9.3)
    }
  }

  /** The room's settings (SPEC §7.1): the limits and task now, and the form unless edited. */
  settings(settings) {
    const values = assessmentValues(settings);
    const text = values.warning
      ? `now: warning ${values.warning} N · damage ${values.damage} N · task ${values.task || 'none'}`
      : 'this server sends no force limits';
    if (this.k.now.textContent !== text) this.k.now.innerHTML = escapeHtml(text);
    const key = JSON.stringify(values);
    if (key === this.shown || this.edited) return;
    this.shown = key;
    Object.assign(this.form.warning, { value: values.warning });
    Object.assign(this.form.damage, { value: values.damage });
    Object.assign(this.form.task, { value: values.task });
  }
}
