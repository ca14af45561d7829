// dashboard/rooms-api.js against a real HTTP server: the Bearer token and JSON body go out, a
// refusal answers its detail as `problem`, and nothing throws (a text body, no server at all).
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { after, before, test } from 'node:test';
import { RoomsApi } from '../src/dashboard/rooms-api.js';

let server;
let base;
const seen = [];

before(async () => {
  server = createServer((request, response) => {
    let body = '';
    request.on('data', (d) => {
      body += d;
    });
    request.on('end', () => {
      seen.push({ method: request.method, url: request.url, auth: request.headers.authorization, body });
      if (request.url === '/api/rooms/taken/close') {
        response.writeHead(403, { 'content-type': 'application/json' });
        response.end(JSON.stringify({ detail: { code: 'forbidden', message: "room 'taken' is not yours" } }));
      } else if (request.url === '/api/rooms/broken') {
        response.writeHead(500, { 'content-type': 'text/plain' });
        response.end('Internal Server Error');
      } else if (request.url === '/api/sessions/s-1/report.csv') {
        response.writeHead(200, {
          'content-type': 'text/csv',
          'content-disposition': 'attachment; filename="s-1.csv"',
        });
        response.end('user,peak\r\n2,1.5\r\n');
      } else if (request.url === '/api/sessions/s-gone/report') {
        response.writeHead(404, { 'content-type': 'application/json' });
        response.end(JSON.stringify({ detail: { code: 'not_found', message: "no session 's-gone'" } }));
      } else if (request.method === 'DELETE') {
        response.writeHead(204);
        response.end();
      } else {
        response.writeHead(201, { 'content-type': 'application/json' });
        response.end(JSON.stringify({ ok: true }));
      }
    });
  });
  await new Promise((done) => server.listen(0, '127.0.0.1', done));
  base = `http://127.0.0.1:${server.address().port}`;
});

after(() => server.close());

const api = (token = 'T') => new RoomsApi(token, (path, init) => fetch(`${base}${path}`, init));

test('a batch goes out as JSON with the Bearer token; a 204 answers no data', async () => {
  const answer = await api().batch('r 1', { role: 'trainee', names: ['Ana', 'Bo'] });
  assert.deepEqual(answer, { ok: true, status: 201, data: { ok: true }, problem: null });
  assert.deepEqual(seen.at(-1), {
    method: 'POST',
    url: '/api/rooms/r%201/invitations/batch',
    auth: 'Bearer T',
    body: '{"role":"trainee","names":["Ana","Bo"]}',
  });
  const gone = await api().revoke('r1', 'inv/1');
  assert.deepEqual(gone, { ok: true, status: 204, data: null, problem: null });
  assert.equal(seen.at(-1).url, '/api/rooms/r1/invitations/inv%2F1');
});

test("a refusal answers the server's detail; a text body its status", async () => {
  const refused = await api().close('taken');
  assert.equal(refused.ok, false);
  assert.equal(refused.problem, "room 'taken' is not yours (forbidden)");
  const broken = await api().one('broken');
  assert.equal(broken.problem, 'the server answered HTTP 500');
  assert.equal(broken.data, 'Internal Server Error');
});

test('no token sends no Authorization; no server answers a problem, not an exception', async () => {
  await api('').list();
  assert.equal(seen.at(-1).auth, undefined);
  const nowhere = new RoomsApi('T', (path, init) => fetch(`http://127.0.0.1:1${path}`, init));
  const answer = await nowhere.list();
  assert.equal(answer.ok, false);
  assert.equal(answer.status, 0);
  assert.match(answer.problem, /^no answer from the server: /);
});

test("sessions, a replay and a report's download go to their routes with the token", async () => {
  await api().sessions('r 1');
  assert.equal(seen.at(-1).url, '/api/rooms/r%201/sessions');
  await api().openReplay('s-1');
  assert.deepEqual([seen.at(-1).method, seen.at(-1).url], ['POST', '/api/sessions/s-1/replay']);
  const file = await api().download('/api/sessions/s-1/report.csv', 'fallback.csv');
  assert.equal(seen.at(-1).auth, 'Bearer T');
  assert.deepEqual([file.ok, file.filename, await file.blob.text()], [true, 's-1.csv', 'user,peak\r\n2,1.5\r\n']);
  const gone = await api().download('/api/sessions/s-gone/report', 's-gone.html');
  assert.deepEqual([gone.ok, gone.status, gone.problem], [false, 404, "no session 's-gone' (not_found)"]);
});

test("a mesh's preview goes to its route as multipart: the file, the unit when chosen, build, fixed", async () => {
  const file = new File(['v 0 0 0\n'], 'liver.obj');
  await api().preview(file, { units: '', build: 'solid', fixed: 'none' });
  const sent = seen.at(-1);
  assert.deepEqual([sent.method, sent.url, sent.auth], ['POST', '/api/rooms/upload/preview', 'Bearer T']);
  assert.match(sent.body, /name="file"; filename="liver.obj"/);
  assert.match(sent.body, /name="build"\r\n\r\nsolid\r\n/);
  assert.match(sent.body, /name="fixed"\r\n\r\nnone\r\n/);
  assert.doesNotMatch(sent.body, /name="units"/); // "" reads the file
  await api().upload(file, { units: 'cm', build: 'hollow' });
  assert.match(seen.at(-1).body, /name="units"\r\n\r\ncm\r\n/);
  assert.match(seen.at(-1).body, /name="options"\r\n\r\n\{\}\r\n/);
});
