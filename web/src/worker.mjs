// The player's geometry worker: decodes a group's geometry segment (a complete
// .tmv stream of one segment, docs/STREAMING.md) with the WebAssembly decoder
// (web/wasm) and posts the group's buffers back as transferables, so that
// decoding never blocks the page's frames. The page downloads the segment (it
// times the downloads) and hands its bytes over.
//   in:  {id, bytes}                    an ArrayBuffer, transferred
//   out: {id, ok: true, group} | {id, ok: false, error}
import createTempomeshDecoder from './tempomesh_decoder.mjs';
import { StreamDecoder } from './decoder.mjs';

const ready = createTempomeshDecoder();

self.onmessage = async (event) => {
  const { id, bytes } = event.data;
  try {
    const module = await ready;
    const decoder = new StreamDecoder(module, new Uint8Array(bytes));
    try {
      const g = decoder.decodeSegment(0);
      const group = {
        frames: g.frames,
        renderVertices: g.renderVertices,
        faces: g.faces,
        positions: g.positions,
        uvs: g.uvs,
        indices: g.indices,
      };
      self.postMessage({ id, ok: true, group }, [g.positions.buffer, g.uvs.buffer, g.indices.buffer]);
    } finally {
      decoder.close();
    }
  } catch (e) {
    self.postMessage({ id, ok: false, error: `${e.message || e}` });
  }
};
