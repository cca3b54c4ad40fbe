// The player's geometry worker: fetches a group's geometry segment (a complete
// .tmv stream of one segment, docs/STREAMING.md), decodes it with the
// WebAssembly decoder (web/wasm) and posts the group's buffers back as
// transferables, so that decoding never blocks the page's frames.
//   in:  {id, url}                      fetch and decode
//   out: {id, ok: true, group} | {id, ok: false, error}
import createTempomeshDecoder from './tempomesh_decoder.mjs';
import { StreamDecoder } from './decoder.mjs';

const ready = createTempomeshDecoder();

self.onmessage = async (event) => {
  const { id, url } = event.data;
  try {
    const t0 = performance.now();
    const response = await fetch(url);
    if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
    const bytes = new Uint8Array(await response.arrayBuffer());
    const t1 = performance.now();
    const module = await ready;
    const decoder = new StreamDecoder(module, bytes);
    try {
      const g = decoder.decodeSegment(0);
      const t2 = performance.now();
      const group = {
        frames: g.frames,
        renderVertices: g.renderVertices,
        faces: g.faces,
        positions: g.positions,
        uvs: g.uvs,
        indices: g.indices,
        bytes: bytes.length,
        fetchMs: t1 - t0,
        decodeMs: t2 - t1,
      };
      self.postMessage({ id, ok: true, group }, [g.positions.buffer, g.uvs.buffer, g.indices.buffer]);
    } finally {
      decoder.close();
    }
  } catch (e) {
    self.postMessage({ id, ok: false, error: `${url}: ${e.message || e}` });
  }
};
