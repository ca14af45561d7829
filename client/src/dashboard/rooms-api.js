// The REST routes the room list uses (server/web/api.py, access_api.py; OpenAPI at /docs), each
// with the dashboard's token as Bearer. Every call resolves {ok, status, data, problem} and
// never throws: the panel shows `problem` (problemText: the server's detail) instead.
import { bearer } from '../ui/join.js';
import { problemText } from './rooms-model.js';

const room = (id) => `/api/rooms/${encodeURIComponent(id)}`;

export class RoomsApi {
  constructor(token, fetchImpl = globalThis.fetch.bind(globalThis)) {
    this.token = token;
    this.fetch = fetchImpl;
  }

  async call(method, path, { json, form } = {}) {
    const headers = bearer(this.token);
    let body;
    if (json !== undefined) {
      headers['content-type'] = 'application/json';
      body = JSON.stringify(json);
    } else if (form) body = form;
    let response;
    try {
      response = await this.fetch(path, { method, headers, body });
    } catch (error) {
      return { ok: false, status: 0, data: null, problem: `no answer from the server: ${error.message}` };
    }
    const text = await response.text();
    let data = null;
    try {
      data = text ? JSON.parse(text) : null;
    } catch {
      data = text;
    }
    const problem = response.ok ? null : problemText(response.status, data);
    return { ok: response.ok, status: response.status, data, problem };
  }

  me = () => this.call('GET', '/api/me');
  list = () => this.call('GET', '/api/rooms');
  one = (id) => this.call('GET', room(id));
  phantoms = () => this.call('GET', '/api/phantoms');
  create = (body) => this.call('POST', '/api/rooms', { json: body });
  close = (id) => this.call('POST', `${room(id)}/close`);
  reopen = (id) => this.call('POST', `${room(id)}/reopen`);
  remove = (id) => this.call('DELETE', room(id));
  invitations = (id) => this.call('GET', `${room(id)}/invitations`);
  invite = (id, body) => this.call('POST', `${room(id)}/invitations`, { json: body });
  batch = (id, body) => this.call('POST', `${room(id)}/invitations/batch`, { json: body });
  revoke = (id, invitation) => this.call('DELETE', `${room(id)}/invitations/${encodeURIComponent(invitation)}`);

  /** POST /api/rooms/upload: multipart, the file and how to read it (see ui/join.js uploadRoom). */
  upload(file, { units = '', build = 'auto', fixed = 'bottom', options = {} } = {}) {
    const form = new FormData();
    form.append('file', file, file.name ?? 'mesh');
    if (units) form.append('units', units);
    form.append('build', build);
    form.append('fixed', fixed);
    form.append('options', JSON.stringify(options));
    return this.call('POST', '/api/rooms/upload', { form });
  }
}
