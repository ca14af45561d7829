// window.__softroom: what the page's tests read (and a person can inspect in the console):
// frame counts, apply times, vertex positions, the room. Read-only views of the live objects.
import { decodeBinary } from '../../../protocol/js/wire/index.js';

function countMeshes(object) {
  let count = 0;
  object.traverse((o) => {
    if (o.isMesh) count++;
  });
  return count;
}

export function installHooks({ session, viewport, controls = null, hud = null, rates = null }) {
  const hooks = {
    session,
    viewport,
    controls,
    hud,
    get state() {
      return session.connection.state;
    },
    get self() {
      return session.room.self;
    },
    figures() {
      return {
        state: session.connection.state,
        connects: session.connection.connects,
        rttMs: session.connection.rttMs,
        frames: viewport.frames,
        renders: viewport.renders,
        renderMs: viewport.renderMs,
        loopMs: viewport.loopMs,
        renderScale: viewport.renderScale,
        baseScale: viewport.baseScale,
        governedScale: viewport.governor?.scale ?? viewport.baseScale,
        scaleChanges: viewport.governor?.changes ?? 0,
        drawCalls: viewport.drawCalls,
        sharp: viewport.sharp,
        finalRenders: viewport.finalRenders,
        finalMs: viewport.finalMs,
        fps: rates?.fps ?? null,
        rendersPerS: rates?.renders ?? null,
        statesPerS: rates?.states ?? null,
        framesApplied: session.framesApplied,
        frameSeq: session.tissue?.frameSeq ?? 0,
        tick: session.tissue?.tick ?? 0,
        applyMs: session.applyMs.summary(),
        deltaTotalMs: session.deltaTotalMs.summary(),
        deltaNodes: session.deltaNodes,
        nodeTotal: session.tissue?.nodeTotal ?? 0,
        triangles: (session.tissue?.triangle.length ?? 0) / 3,
        maxDisplacementM: session.tissue?.maxDisplacement() ?? 0,
      };
    },
    /**
     * The look as drawn: the look and anti-aliasing chosen, the organ's kind and colour (sRGB
     * hex), and each tool in the scene graph ({user, kind, closure, tint}).
     */
    look() {
      const tools = [];
      viewport.marks.traverse((o) => {
        if (o.userData.user === undefined) return;
        const { user, closure = null, tint = null } = o.userData;
        tools.push({ user, kind: o.name || 'sphere', closure, tint, meshes: countMeshes(o) });
      });
      const material = viewport.mesh?.material;
      return {
        look: viewport.look,
        aa: viewport.aa,
        organKind: viewport.organKind ?? null,
        material: material?.type ?? null,
        colour: material ? material.color.getHex() : null,
        drape: viewport.scene.getObjectByName('drape') !== undefined,
        tools,
      };
    },
    /**
     * Render `frames` frames back to back at the current scale, each waited for (a pixel read
     * back), timed as a batch: {msPerFrame, drawCalls, pixels}. The render cost alone, for
     * comparing looks in one page (docs/performance/client.md).
     */
    benchmarkRender(frames = 20) {
      const { renderer, scene, camera, canvas } = viewport;
      const gl = renderer.getContext();
      const pixel = new Uint8Array(4);
      const one = () => {
        renderer.render(scene, camera);
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      };
      one(); // compiles what is new
      const start = performance.now();
      for (let i = 0; i < frames; i++) one();
      const msPerFrame = (performance.now() - start) / frames;
      return { msPerFrame, drawCalls: renderer.info.render.calls, pixels: canvas.width * canvas.height };
    },
    /** Node i's position in the array the mesh draws (the three.js attribute). */
    vertex(i) {
      const attribute = viewport.mesh?.geometry.getAttribute('position');
      return attribute ? [attribute.getX(i), attribute.getY(i), attribute.getZ(i)] : null;
    },
    /** Screen point (page CSS px) of node i, for tests that press on the organ. */
    screenOf(i) {
      const [x, y, z] = session.tissue.nodePosition(i);
      const at = viewport.project(x, y, z);
      const rect = viewport.canvas.getBoundingClientRect();
      return at && { x: rect.left + at.x, y: rect.top + at.y };
    },
    /**
     * The rendered colour [r, g, b, a] at a canvas CSS point (renders, then reads at once);
     * `final`: rendered as the frame at rest is, through FXAA where the view uses it.
     */
    pixelAt(x, y, final = false) {
      const { renderer, scene, camera, canvas } = viewport;
      if (final && viewport.fxaa) viewport.fxaa.render(scene, camera);
      else renderer.render(scene, camera);
      const gl = renderer.getContext();
      const scale = canvas.width / canvas.clientWidth;
      const out = new Uint8Array(4);
      gl.readPixels(Math.round(x * scale), Math.round(canvas.height - y * scale), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, out);
      return Array.from(out);
    },
    /** What is under a page point: {triangle, node, barycentric} or null. */
    pick(x, y) {
      const hit = viewport.pick(x, y);
      return hit && { triangle: hit.triangle, node: hit.node, barycentric: hit.barycentric };
    },
    users() {
      return [...session.room.users.values()].map((u) => ({ ...u }));
    },
    events() {
      return session.room.events.slice();
    },
    notice() {
      return hud?.fields.notice.textContent ?? '';
    },
    /**
     * Replay the largest delta applied so far `repeat` times, timed as a batch (the page's
     * clock is coarsened to 0.1 ms, so one delta cannot be timed alone): {nodes, decodeMs,
     * applyMs, totalMs} per delta. Re-applying a delta leaves the positions as they are.
     */
    benchmarkDelta(repeat = 200) {
      const frame = session.largestDelta;
      if (!frame) return null;
      const tissue = session.tissue;
      const t0 = performance.now();
      for (let r = 0; r < repeat; r++) decodeBinary(frame.bytes);
      const t1 = performance.now();
      for (let r = 0; r < repeat; r++) tissue.apply(frame);
      const t2 = performance.now();
      return {
        nodes: frame.nodeIndex.length,
        decodeMs: (t1 - t0) / repeat,
        applyMs: (t2 - t1) / repeat,
        totalMs: (t2 - t0) / repeat,
      };
    },
    /** Drop the socket as a network failure would; it reconnects and resumes by itself. */
    drop() {
      session.connection.drop();
    },
  };
  window.__softroom = hooks;
  return hooks;
}
