// The panel the trainee page shows when it cannot go on (wrong link, removed, room closed, …):
// what happened, what to do, and the way back to the join form (ui/status.js says the words).
import { joinLink } from './join.js';
import { escapeHtml } from './users.js';

/** The join form's address for `room` and `name`: the form, filled in, without credentials. */
export function backToFormLink(origin, { room, name }) {
  return joinLink(origin, '/', { room, name });
}

/**
 * Show `ending` ({key, title, text, todo}) in `element`, with a button back to the form at
 * `href` (a fragment change alone does not reload, so the button reloads the page there).
 */
export function showEnding(element, ending, href) {
  element.hidden = false;
  element.dataset.ending = ending.key;
  element.innerHTML = `
    <div class="join-form ending" role="alertdialog" aria-labelledby="ending-title">
      <h1 id="ending-title">${escapeHtml(ending.title)}</h1>
      <p>${escapeHtml(ending.text)}</p>
      <p><b>${escapeHtml(ending.todo)}</b></p>
      <div class="row"><button type="button" data-action="back">Back to the join form</button></div>
    </div>`;
  const back = element.querySelector('[data-action=back]');
  back.addEventListener('click', () => {
    globalThis.location.assign(href);
    globalThis.location.reload();
  });
  back.focus();
}
