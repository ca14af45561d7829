// The list of people in the room, each in their colour, with what they hold.
import { userColour } from '../state/room-state.js';

export function renderUsers(element, room) {
  const rows = [...room.users.values()].map((u) => {
    const colour = userColour(u.user).css;
    const me = u.user === room.self ? ' (you)' : '';
    const grab = u.grab === null ? '' : ' · holding the organ'; // the node's number is in the HUD's details
    return `<li data-user="${u.user}" style="--c:${colour}"><span class="swatch"></span>${escapeHtml(u.name)}${me}
      <small>${u.role}${grab}</small></li>`;
  });
  const html = rows.join('');
  if (element.innerHTML !== html) element.innerHTML = html;
}

export function escapeHtml(text) {
  return String(text).replace(
    /[&<>"']/g,
    (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c],
  );
}
