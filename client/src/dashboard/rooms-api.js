// The REST routes the room list uses (server/web/api.py, access_api.py; the sessions, replay and
// report routes of issue 19: sessions_api.py, replay_api.py, reports_api.py; OpenAPI at /docs),
// each with the dashboard's token as Bearer. Every call resolves {ok, status, data, problem} and
// never throws: the panel shows `problem` (problemText: the server's detail) instead.
import { bearer } from '../ui/join.js';
import { problemText } from './rooms-model.js';
import { dispositionName } from './sessions-model.js';

const room = (id) => `/api/rooms/${encodeURIComponent(id)}`;
const session = (id) => `/api/sessions/${encodeURIComponent(id)}`;

/** The multipart fields of a mesh upload: the file, its unit ("" reads the file), build, fixed. */
function meshForm(file, { units, build, fixed }) {
  const form = new FormData();
  form.append('file', file, file.name ?? 'mesh');
  if (units) form.append('units', units);
  form.append('build', build);
  form.append('fixed', fixed);
  return form;
}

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
  sessions = (id) => this.call('GET', `${room(id)}/sessions`);
  session = (id) => this.call('GET', session(id));
  openReplay = (id) => this.call('POST', `${session(id)}/replay`);
  assessment = (id) => this.call('GET', `${session(id)}/report.json`);
  revoke = (id, invitation) => this.call('DELETE', `${room(id)}/invitations/${encodeURIComponent(invitation)}`);

  /** POST /api/rooms/upload: multipart, the file and how to read it (see ui/join.js uploadRoom). */
  upload(file, { units = '', build = 'auto', fixed = 'bottom', options = {} } = {}) {
    const form = meshForm(file, { units, build, fixed });
    form.append('options', JSON.stringify(options));
    return this.call('POST', '/api/rooms/upload', { form });
  }

  /** POST /api/rooms/upload/preview: what the upload would build (web/upload_preview.py), no room. */
  preview(file, { units = '', build = 'auto', fixed = 'bottom' } = {}) {
    return this.call('POST', '/api/rooms/upload/preview', { form: meshForm(file, { units, build, fixed }) });
  }

  /**
   * A file the server sends (a report): {ok, status, blob, filename, problem}; the name from
   * its Content-Disposition, else `fallback`. Fetched with the token (a link could not carry it).
   */
  async download(path, fallback) {
    let response;
    try {
      response = await this.fetch(path, { headers: bearer(this.token) });
    } catch (error) {
      return {
        ok: false,
        status: 0,
        blob: null,
        filename: fallback,
        problem: `no answer from the server: ${error.message}`,
      };
    }
    if (!response.ok) {
      const text = await response.text();
      let data = text;
      try {
        data = JSON.parse(text);
      } catch {
        // a text body: its status says it
      }
      return {
        ok: false,
        status: response.status,
        blob: null,
        filename: fallback,
        problem: problemText(response.status, data),
      };
    }
    const filename = dispositionName(response.headers.get('content-disposition'), fallback);
    return { ok: true, status: response.status, blob: await response.blob(), filename, problem: null };
  }
}
