// Joining: the room, role, credentials and name come from the page's link
// (`/#room=demo&credentials=…&name=Ana`; the fragment never reaches the server's logs) or from
// the form. A class link (`&class=…`) asks for a name and enrols it for a personal token. "New
// room" creates one over REST with an instructor's (or the operator's) token and shows the links
// to hand out: a class link for the trainees, an invitation for the instructor.

/** `Authorization: Bearer` headers for a token (none without one). */
export function bearer(token) {
  return token ? { Authorization: `Bearer ${token}` } : {};
}

/** Join parameters from a URL fragment or query ("room", "role", "credentials", "class", "name", "phantom"). */
export function joinParams(location = globalThis.location) {
  const params = new URLSearchParams(location.hash.replace(/^#/, ''));
  const query = new URLSearchParams(location.search);
  const get = (key) => params.get(key) ?? query.get(key);
  return {
    room: get('room'),
    role: get('role'),
    credentials: get('credentials') ?? get('token'),
    classToken: get('class'),
    name: get('name'),
    phantom: get('phantom'),
  };
}

/** A link to a page of this server with join parameters in its fragment. */
export function joinLink(origin, path, params) {
  const fragment = new URLSearchParams(Object.entries(params).filter(([, v]) => v != null && v !== ''));
  return `${origin}${path}#${fragment}`;
}

async function postJson(url, body, token, fetchImpl) {
  const response = await fetchImpl(url, {
    method: 'POST',
    headers: { 'content-type': 'application/json', ...bearer(token) },
    body: JSON.stringify(body),
  });
  const data = await response.json();
  if (!response.ok) throw new Error(data?.detail?.message ?? `HTTP ${response.status}`);
  return data;
}

/** POST /api/rooms with an instructor's or the operator's `token`: {room, owner, websocket, info}. */
export function createRoom(body, fetchImpl = globalThis.fetch, token = '') {
  return postJson('/api/rooms', body, token, fetchImpl);
}

/** POST /api/rooms/{room}/invitations: {id, role, kind, name, token, link} (the token shown once). */
export function invite(room, body, token, fetchImpl = globalThis.fetch) {
  return postJson(`/api/rooms/${encodeURIComponent(room)}/invitations`, body, token, fetchImpl);
}

/** POST /api/rooms/{room}/enrol with a class link's token: this person's own invitation. */
export function enrol(room, classToken, name, fetchImpl = globalThis.fetch) {
  return postJson(`/api/rooms/${encodeURIComponent(room)}/enrol`, { name }, classToken, fetchImpl);
}

/**
 * POST /api/rooms/upload: a room on a mesh file the user brings (multipart: the file, its
 * units, how it is attached). Answers like createRoom; the loader's message on a bad file.
 * @param {Blob & {name?: string}} file
 * @param {{units?: string, fixed?: string, build?: string, token?: string}} options units ""
 *   reads the file's header; build "auto" (tetrahedra: solid, a surface: hollow), "solid" or
 *   "hollow"; token an instructor's or the operator's.
 */
export async function uploadRoom(
  file,
  { units = '', fixed = 'bottom', build = 'auto', token = '' } = {},
  fetchImpl = globalThis.fetch,
) {
  const body = new FormData();
  body.append('file', file, file.name ?? 'mesh');
  if (units) body.append('units', units);
  body.append('fixed', fixed);
  body.append('build', build);
  const response = await fetchImpl('/api/rooms/upload', { method: 'POST', body, headers: bearer(token) });
  const data = await response.json();
  if (!response.ok) throw new Error(data?.detail?.message ?? `HTTP ${response.status}`);
  return data;
}

export function randomName(prefix = 'trainee') {
  return `${prefix}-${Math.random().toString(36).slice(2, 6)}`;
}

/**
 * Show the join form in `element`; resolves with {room, credentials, name, classToken} when
 * submitted (classToken: the class link of a room made here, or the defaults').
 * @param {HTMLElement} element
 * @param {{room?: string, name?: string, credentials?: string, classToken?: string}} defaults
 */
export function joinForm(element, defaults) {
  element.hidden = false;
  element.innerHTML = `
    <form class="join-form">
      <h1>softroom</h1>
      <p>Join a room to grab and pull the organ with the others in it.</p>
      <label>Room <input name="room" required pattern="[A-Za-z0-9_.\\-]{1,64}"></label>
      <label>Trainee credentials <input name="credentials" autocomplete="off"></label>
      <label>Your name <input name="name" required maxlength="64"></label>
      <div class="row"><button type="submit">Join</button></div>
      <hr>
      <p>Or start a new room (an instructor's token):</p>
      <label>Instructor token <input name="owner" type="password" autocomplete="off"></label>
      <div class="row">
        <select name="phantom"><option>paper-box</option><option>liver</option><option>stomach</option></select>
        <button type="button" data-action="create">New room</button>
      </div>
      <p>Or on a mesh of your own (.msh .vtk .vtu .mesh .inp .obj .stl .ply .off):</p>
      <input type="file" name="mesh" accept=".msh,.vtk,.vtu,.mesh,.inp,.obj,.stl,.ply,.off">
      <div class="row">
        <select name="units" title="the file's unit">
          <option value="">units from the file</option><option>m</option><option>cm</option><option>mm</option>
        </select>
        <select name="build" title="what the mesh is: tetrahedra are solid; a surface is a hollow wall unless filled">
          <option value="auto">solid if tetrahedra, else hollow</option><option value="solid">solid (fill a surface)</option><option value="hollow">hollow wall</option>
        </select>
        <select name="fixed" title="where the organ is attached">
          <option value="bottom">attached at its bottom</option><option value="none">attached nowhere</option>
        </select>
      </div>
      <div class="row"><button type="button" data-action="upload">New room on file</button></div>
      <p class="links"></p>
      <p class="error" role="alert"></p>
    </form>`;
  const form = element.querySelector('form');
  form.room.value = defaults.room ?? 'demo';
  form.name.value = defaults.name ?? randomName();
  if (defaults.credentials) form.credentials.value = defaults.credentials;
  let classToken = defaults.classToken ?? null;
  const links = form.querySelector('.links');
  const error = form.querySelector('.error');
  return new Promise((resolve) => {
    form.addEventListener('submit', (event) => {
      event.preventDefault();
      element.hidden = true;
      const credentials = form.credentials.value || null;
      resolve({ room: form.room.value, credentials, name: form.name.value, classToken });
    });
    const create = async (make) => {
      error.textContent = '';
      links.textContent = '';
      try {
        const created = await make();
        form.room.value = created.room;
        const owner = form.owner.value;
        const trainees = await invite(created.room, { role: 'trainee', kind: 'class' }, owner);
        classToken = trainees.token; // joining from this form enrols the name given
        const teacher = await invite(created.room, { role: 'instructor', name: 'Instructor' }, owner);
        const origin = globalThis.location.origin;
        const trainee = joinLink(origin, '/', { room: created.room, class: trainees.token });
        const dash = joinLink(origin, '/dashboard/', {
          room: created.room,
          credentials: teacher.token,
          name: teacher.name,
        });
        links.innerHTML = `Room <b>${created.room}</b> created. Trainees (a class link: each gives a name): <a href="${trainee}">${trainee}</a><br>
          Instructor: <a href="${dash}">${dash}</a>`;
      } catch (e) {
        error.textContent = `could not create a room: ${e.message}`;
      }
    };
    form
      .querySelector('[data-action=create]')
      .addEventListener('click', () =>
        create(() => createRoom({ phantom: form.phantom.value }, undefined, form.owner.value)),
      );
    form.querySelector('[data-action=upload]').addEventListener('click', () => {
      const file = form.mesh.files[0];
      if (!file) {
        error.textContent = 'choose a mesh file first';
        return;
      }
      const options = {
        units: form.units.value,
        fixed: form.fixed.value,
        build: form.build.value,
        token: form.owner.value,
      };
      create(() => uploadRoom(file, options));
    });
  });
}
