// A confirmation before an instructor's command that cannot be undone (reset, remove) or that
// the room may not afford (a deep depth): a modal <dialog> (keyboard: Tab between its buttons,
// Escape cancels). Resolves true for the confirming button, false otherwise.
import { escapeHtml } from '../ui/users.js';

let dialog = null;

function theDialog() {
  if (dialog) return dialog;
  dialog = document.createElement('dialog');
  dialog.className = 'confirm';
  dialog.dataset.panel = 'confirm';
  document.body.appendChild(dialog);
  return dialog;
}

/**
 * @param {{title: string, text?: string, yes: string, no?: string}} question
 * @returns {Promise<boolean>}
 */
export function confirmAction({ title, text = '', yes, no = 'Cancel' }) {
  const d = theDialog();
  d.innerHTML = `<form method="dialog">
      <h2>${escapeHtml(title)}</h2>
      <p>${escapeHtml(text)}</p>
      <div class="row"><button value="yes" data-confirm="yes">${escapeHtml(yes)}</button>
        <button value="no" data-confirm="no" autofocus>${escapeHtml(no)}</button></div>
    </form>`;
  d.returnValue = '';
  return new Promise((resolve) => {
    d.addEventListener('close', () => resolve(d.returnValue === 'yes'), { once: true });
    d.showModal();
  });
}
