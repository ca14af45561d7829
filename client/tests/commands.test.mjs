// Commands and join links: plain objects the codec accepts (SPEC §6).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { encodeControl } from '../../protocol/js/wire/index.js';
import { checkMaterial } from '../src/dashboard/validate.js';
import { dragCommand, grabCommand, normaliseBarycentric, releaseCommand } from '../src/input/commands.js';
import { enrol, joinLink, joinParams, uploadRoom } from '../src/ui/join.js';

test('barycentric coordinates are clamped and sum to one', () => {
  const b = normaliseBarycentric([1.2, -0.1, 0.0]);
  assert.deepEqual(b, [1, 0, 0]);
  const c = normaliseBarycentric([0.2, 0.3, 0.6]);
  assert.ok(Math.abs(c[0] + c[1] + c[2] - 1) < 1e-12);
  assert.deepEqual(normaliseBarycentric([NaN, 0, 0]), [1, 0, 0]);
});

test('commands encode with the codec', () => {
  const grab = encodeControl({ ...grabCommand(12, [0.1, 0.2, 0.7000001]), seq: 1 });
  assert.match(grab, /^\{"type":"grab","seq":1,"triangle":12,"barycentric":\[/);
  assert.equal(
    encodeControl({ ...dragCommand([0.1, 99, -99]), seq: 2 }),
    '{"type":"drag","seq":2,"target_m":[0.1,10,-10]}',
  );
  assert.equal(encodeControl({ ...releaseCommand(), seq: 3 }), '{"type":"release","seq":3}');
  const { command: material } = checkMaterial({
    kx: '10',
    ky: '1',
    kz: '10',
    retardation: '0',
    ratio: '0',
    relaxation: '0.1',
    stiffening: '0',
  });
  assert.match(encodeControl({ ...material, seq: 4 }), /"stiffness_n_per_m":\[10,1,10\]/);
});

test('join links carry the parameters in the fragment', () => {
  const link = joinLink('http://h:1', '/', { room: 'demo', credentials: 'a b', name: null });
  assert.equal(link, 'http://h:1/#room=demo&credentials=a+b');
  const url = new URL(link);
  assert.deepEqual(joinParams(url), {
    room: 'demo',
    role: null,
    credentials: 'a b',
    classToken: null,
    name: null,
    phantom: null,
  });
});

test('a mesh upload posts the file, its units and its attachment as a form', async () => {
  const calls = [];
  const fetchImpl = async (url, init) => {
    calls.push({ url, init });
    return { ok: true, json: async () => ({ room: 'r1', credentials: { trainee: 't' } }) };
  };
  const file = new File(['v 0 0 0\n'], 'liver.obj');
  const created = await uploadRoom(file, { units: 'cm', fixed: 'none', build: 'solid' }, fetchImpl);
  assert.equal(created.room, 'r1');
  assert.equal(calls[0].url, '/api/rooms/upload');
  assert.equal(calls[0].init.method, 'POST');
  const body = calls[0].init.body;
  assert.equal(body.get('file').name, 'liver.obj');
  assert.equal(await body.get('file').text(), 'v 0 0 0\n');
  assert.equal(body.get('units'), 'cm');
  assert.equal(body.get('fixed'), 'none');
  assert.equal(body.get('build'), 'solid');
  // No units: the server reads the file's header (the field is left out, not sent empty).
  await uploadRoom(file, {}, fetchImpl);
  assert.equal(calls[1].init.body.get('units'), null);
  assert.equal(calls[1].init.body.get('fixed'), 'bottom');
  assert.equal(calls[1].init.body.get('build'), 'auto');
});

test('a refused upload raises the loader’s message', async () => {
  const fetchImpl = async () => ({
    ok: false,
    status: 422,
    json: async () => ({ detail: { code: 'bad_value', message: 'MeshFileError: x.vtk: corrupt' } }),
  });
  await assert.rejects(uploadRoom(new File(['x'], 'x.vtk'), {}, fetchImpl), /x\.vtk: corrupt/);
});

test('a class link enrols a name with its token as Bearer and answers the personal token', async () => {
  const calls = [];
  const fetchImpl = async (url, init) => {
    calls.push({ url, init });
    return { ok: true, json: async () => ({ token: 'mine', name: 'Ana' }) };
  };
  const own = await enrol('ward 1', 'class-token', 'Ana', fetchImpl);
  assert.equal(own.token, 'mine');
  assert.equal(calls[0].url, '/api/rooms/ward%201/enrol');
  assert.equal(calls[0].init.headers.Authorization, 'Bearer class-token');
  assert.deepEqual(JSON.parse(calls[0].init.body), { name: 'Ana' });
  assert.equal(joinParams(new URL('http://h/#room=r&class=K')).classToken, 'K');
});
