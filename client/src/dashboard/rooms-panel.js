// The dashboard's left panel: the rooms the token manages (GET /api/rooms, polled) with their
// state, organ and users, and per room open, close, reopen, delete (asked first) and invite: a
// form for personal invitations (several names: a batch) or a class link, the new links shown
// once with copy buttons and a CSV download, the room's invitations with revoke buttons; and a
// "New room" form (a phantom or a mesh file). A token that is no principal's (an invitation's:
// GET /api/me answers 401) sees its one room, read-only. Server errors show in the panel. The
// mesh file's fields and the server's preview of it are upload-form.js's.
import { escapeHtml } from '../ui/users.js';
import { confirmAction } from './confirm.js';
import { RoomsApi } from './rooms-api.js';
import { UploadForm } from './upload-form.js';
import { invitationRequest, invitationRows, linksCsv, listedFromDescribe, roomRows } from './rooms-model.js';

const TEMPLATE = `
  <p class="error" data-k="error" role="alert"></p>
  <ul class="rooms" id="rooms"></ul>
  <section class="room-manage" data-k="manage" hidden>
    <h3 data-k="manage-title"></h3>
    <form data-form="invite" novalidate>
      <label>Role <select name="role"><option>trainee</option><option>observer</option><option>instructor</option></select></label>
      <label>Kind <select name="kind"><option value="personal">personal, by name</option><option value="class">class link (asks a name)</option></select></label>
      <label data-k="names-label">Names, one a line <textarea name="names" rows="3"></textarea></label>
      <label>Expires after (hours, empty: never) <input name="expires" type="number" step="any" min="0"></label>
      <div class="row"><button type="submit">Invite</button><button type="button" data-act="hide">Done</button></div>
      <p class="error" data-k="invite-error" role="alert"></p>
    </form>
    <div data-k="links" hidden>
      <p class="hint">The links, shown once: copy them now or download them.</p>
      <ul class="links" data-k="link-list"></ul>
      <button type="button" data-act="csv">Download CSV</button>
    </div>
    <h3>Invitations</h3>
    <ul class="invitations" data-k="invitations"></ul>
  </section>
  <details class="new-room" data-k="new-room">
    <summary>New room</summary>
    <form data-form="new-room" novalidate>
      <label>Room id (empty: random) <input name="room" autocomplete="off" pattern="[A-Za-z0-9_.\\-]{1,64}"></label>
      <label>Phantom <select name="phantom"></select></label>
      <div class="row"><button type="submit">Create</button></div>
      <div data-k="upload"></div>
      <div class="row"><button type="button" data-act="upload">Create on file</button></div>
      <p class="error" data-k="new-error" role="alert"></p>
    </form>
  </details>`;

function rowHtml(row, readOnly) {
  const button = (act, label, shown) => (shown ? `<button type="button" data-act="${act}">${label}</button>` : '');
  const names = row.names.length ? `: ${row.names.map(escapeHtml).join(', ')}` : '';
  const served = row.served ? ` · <span data-k="served">${escapeHtml(row.served)}</span>` : '';
  const actions = readOnly
    ? ''
    : `<div class="room-actions">${button('open', 'Open', row.actions.open)}${button('close', 'Close', row.actions.close)}${button('reopen', 'Reopen', row.actions.reopen)}${button('invite', 'Invite…', row.actions.invite)}${button('sessions', 'Sessions…', row.actions.sessions)}${button('delete', 'Delete…', row.actions.delete)}</div>`;
  return `<li data-room="${escapeHtml(row.room)}" data-state="${row.state}"${row.selected ? ' class="selected"' : ''}>
    <div class="room-name">${escapeHtml(row.room)} <span class="room-state" data-k="state">${escapeHtml(row.stateText)}</span></div>
    <small>${escapeHtml(row.source)} · ${row.users} ${row.users === 1 ? 'user' : 'users'}${names}${served}</small>${actions}</li>`;
}

export class RoomsPanel {
  /**
   * @param {HTMLElement} element the panel's container (filled here)
   * @param {{token: () => string, selected: () => string | null, open: (room: string) => void,
   *   select: (room: string) => void, sessions?: (room: string) => void, fetchImpl?: typeof fetch}} hooks
   */
  constructor(element, hooks) {
    this.element = element;
    this.hooks = hooks;
    this.api = null;
    this.principal = undefined; // GET /api/me: the principal, null for an invitation's token
    this.listed = [];
    this.managed = null; // the room whose invitations show
    this.created = []; // the links of the last invitations made, shown once
    element.innerHTML = TEMPLATE;
    this.k = Object.fromEntries([...element.querySelectorAll('[data-k]')].map((e) => [e.dataset.k, e]));
    this.list = element.querySelector('#rooms');
    this.upload = new UploadForm(this.k.upload, { api: () => this.api });
    this.forms = {
      invite: element.querySelector('[data-form=invite]'),
      create: element.querySelector('[data-form=new-room]'),
    };
    this._listen();
  }

  _listen() {
    this.list.addEventListener('click', (event) => {
      const room = event.target.closest('[data-room]')?.dataset.room;
      if (!room) return;
      const act = event.target.closest('[data-act]')?.dataset.act;
      if (act) this.act(act, room);
      else this.hooks.select(room);
    });
    this.forms.invite.addEventListener('submit', (event) => {
      event.preventDefault();
      this.inviteFromForm();
    });
    this.forms.invite.kind.addEventListener('change', () => {
      this.k['names-label'].hidden = this.forms.invite.kind.value === 'class';
    });
    this.k.manage.addEventListener('click', (event) => {
      const act = event.target.closest('[data-act]')?.dataset.act;
      if (act === 'hide') this.manage(null);
      if (act === 'csv') this.downloadCsv();
      if (act === 'copy') this.copy(event.target.closest('li').querySelector('input'), event.target);
      const revoke = event.target.closest('[data-revoke]')?.dataset.revoke;
      if (revoke) this.revoke(revoke);
    });
    this.forms.create.addEventListener('submit', (event) => {
      event.preventDefault();
      this.createFromForm(false);
    });
    this.forms.create.querySelector('[data-act=upload]').addEventListener('click', () => this.createFromForm(true));
  }

  /** Show a failed answer's problem in `where` (the panel's line by default); true if it failed. */
  _failed(answer, where = this.k.error, what = '') {
    where.textContent = answer.ok ? '' : `${what}${answer.problem}`;
    return !answer.ok;
  }

  /** Ask who the token is (once per token), then list its rooms; a poll while one runs is skipped. */
  async refresh() {
    if (this.busy) return;
    this.busy = true;
    try {
      await this._refresh();
    } finally {
      this.busy = false;
    }
  }

  async _refresh() {
    const token = this.hooks.token();
    if (this.api?.token !== token) {
      this.api = new RoomsApi(token, this.hooks.fetchImpl);
      this.principal = undefined;
    }
    if (this.principal === undefined) {
      const me = await this.api.me();
      if (me.status === 401 || me.status === 403) this.principal = null;
      else if (me.ok) {
        this.principal = me.data;
        this._loadPhantoms();
      } else return this._failed(me);
      this._showManagement();
    }
    await this._list();
  }

  get readOnly() {
    return !this.principal;
  }

  _showManagement() {
    this.k['new-room'].hidden = this.readOnly;
    if (this.readOnly) this.manage(null);
  }

  async _list() {
    if (this.readOnly) {
      const room = this.hooks.selected();
      const one = room ? await this.api.one(room) : { ok: true, data: null };
      this.listed = one.ok && one.data ? [listedFromDescribe(one.data)] : [];
    } else {
      const answer = await this.api.list();
      if (this._failed(answer)) return;
      this.listed = answer.data;
    }
    this.render();
  }

  render() {
    const rows = roomRows(this.listed, this.hooks.selected());
    const html = rows.map((r) => rowHtml(r, this.readOnly)).join('') || '<li>no rooms</li>';
    if (this.list.innerHTML !== html) this.list.innerHTML = html;
    if (this.managed && !rows.some((r) => r.room === this.managed && r.actions.invite)) this.manage(null);
  }

  async act(act, room) {
    const api = this.api;
    if (act === 'open') this.hooks.open(room);
    else if (act === 'invite') this.manage(room);
    else if (act === 'sessions') this.hooks.sessions?.(room);
    else if (act === 'close') this._failed(await api.close(room), this.k.error, `close ${room}: `);
    else if (act === 'reopen') this._failed(await api.reopen(room), this.k.error, `reopen ${room}: `);
    else if (act === 'delete') {
      const yes = await confirmAction({
        title: `Delete room ${room} for good?`,
        text: 'Its tissue state, recordings and every invitation go; everyone in it is disconnected. This cannot be undone.',
        yes: 'Delete',
      });
      if (!yes) return;
      this._failed(await api.remove(room), this.k.error, `delete ${room}: `);
    }
    if (!['open', 'invite', 'sessions'].includes(act)) await this._list();
  }

  /** Show the invitations of `room` (null: hide them). */
  async manage(room) {
    if (room !== this.managed) this._showLinks([]);
    this.managed = room;
    this.k.manage.hidden = room === null;
    if (room === null) return;
    this.k['manage-title'].textContent = `Invite to ${room}`;
    this.k['invite-error'].textContent = '';
    await this._invitations();
  }

  async _invitations() {
    const room = this.managed;
    const answer = await this.api.invitations(room);
    if (room !== this.managed || this._failed(answer, this.k['invite-error'])) return;
    this.k.invitations.innerHTML =
      invitationRows(answer.data)
        .map(
          (
            r,
          ) => `<li data-invitation="${escapeHtml(r.id)}" data-status="${r.status}">${escapeHtml(r.who)} · ${r.role} · ${r.status}
        ${r.revocable ? `<button type="button" data-revoke="${escapeHtml(r.id)}">Revoke</button>` : ''}</li>`,
        )
        .join('') || '<li>none yet</li>';
  }

  async inviteFromForm() {
    const form = this.forms.invite;
    const room = this.managed;
    const request = invitationRequest({
      role: form.role.value,
      kind: form.kind.value,
      names: form.names.value,
      expiresHours: form.expires.value,
    });
    const error = this.k['invite-error'];
    if (request.error) {
      error.textContent = request.error;
      return;
    }
    const answer = request.batch ? await this.api.batch(room, request.body) : await this.api.invite(room, request.body);
    if (this._failed(answer, error)) return;
    form.names.value = '';
    this._showLinks(request.batch ? answer.data : [answer.data]);
    await this._invitations();
  }

  _showLinks(created) {
    this.created = created;
    this.k.links.hidden = created.length === 0;
    this.k['link-list'].innerHTML = created
      .map(
        (c) => `<li><span>${escapeHtml(c.name ?? 'class link')} (${c.role})</span>
        <div class="row"><input readonly value="${escapeHtml(c.link)}"><button type="button" data-act="copy">Copy</button></div></li>`,
      )
      .join('');
  }

  async copy(input, button) {
    try {
      await navigator.clipboard.writeText(input.value);
      button.textContent = 'Copied';
    } catch {
      input.select(); // no clipboard (an insecure origin, a denied permission): select it to copy by hand
      button.textContent = 'Selected';
    }
  }

  /** The links shown as a CSV file (a Blob download; nothing is sent again). */
  downloadCsv() {
    const blob = new Blob([linksCsv(this.created)], { type: 'text/csv' });
    const url = URL.createObjectURL(blob);
    const a = document.createElement('a');
    a.href = url;
    a.download = `${this.managed}-links.csv`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 0);
  }

  async revoke(id) {
    const row = this.k.invitations.querySelector(`[data-invitation="${CSS.escape(id)}"]`);
    const yes = await confirmAction({
      title: 'Revoke this invitation?',
      text: `${row?.textContent.split('·')[0].trim() ?? 'Its holder'} can no longer join with it; if in the room, they are disconnected.`,
      yes: 'Revoke',
    });
    if (!yes) return;
    this._failed(await this.api.revoke(this.managed, id), this.k['invite-error']);
    await this._invitations();
  }

  async _loadPhantoms() {
    const answer = await this.api.phantoms();
    if (this._failed(answer, this.k['new-error'])) return;
    this.forms.create.phantom.innerHTML = answer.data.map((p) => `<option>${escapeHtml(p)}</option>`).join('');
  }

  async createFromForm(upload) {
    const form = this.forms.create;
    const error = this.k['new-error'];
    const options = form.room.value.trim() ? { room: form.room.value.trim() } : {};
    let answer;
    if (upload) {
      const file = this.upload.file;
      if (!file) {
        error.textContent = 'choose a mesh file first';
        return;
      }
      answer = await this.api.upload(file, { ...this.upload.fields(), options });
    } else answer = await this.api.create({ phantom: form.phantom.value, ...options });
    if (this._failed(answer, error)) return;
    error.textContent = '';
    form.room.value = '';
    if (upload) this.upload.clear();
    this.hooks.select(answer.data.room);
    await this._list();
  }
}
