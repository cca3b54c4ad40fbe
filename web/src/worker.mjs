// The player's decoding worker: decodes a group's geometry segment (a complete .tmv stream of
// one segment, docs/STREAMING.md) with the WebAssembly decoder (web/wasm) and reads its texture
// block's layout with the same module, posting the results back as transferables, so that
// decoding never blocks the page's frames. The page downloads the files (it times the
// downloads) and hands their bytes over.
//   in:  {id, bytes, textureId?, texture?, soundId?, sound?, frames}   ArrayBuffers, transferred
//   out: first, with a texture: {id: textureId, ok: true, block: {codec, width, height, packets}, texture}
//        (the texture's buffer back, `packets` [offset, size] into it), with a sound block
//        {id: soundId, ok: true, block: {codec, channels, ..., packets}, sound} likewise, then
//        {id, ok: true, group} | {id, ok: false, error}
import createTempomeshDecoder from './tempomesh_decoder.mjs';
import { StreamDecoder, soundBlock, textureBlock } from './decoder.mjs';

const ready = createTempomeshDecoder();

self.onmessage = async (event) => {
  const { id, bytes, textureId, texture, soundId, sound, frames } = event.data;
  let module;
  try {
    module = await ready;
  } catch (e) {
    if (texture) self.postMessage({ id: textureId, ok: false, error: `${e.message || e}` });
    if (sound) self.postMessage({ id: soundId, ok: false, error: `${e.message || e}` });
    self.postMessage({ id, ok: false, error: `${e.message || e}` });
    return;
  }
  if (texture) {
    // The pictures first: their VideoDecoder starts while the geometry decodes.
    try {
      const block = textureBlock(module, new Uint8Array(texture), frames);
      self.postMessage({ id: textureId, ok: true, block, texture }, [texture]);
    } catch (e) {
      self.postMessage({ id: textureId, ok: false, error: `${e.message || e}` });
    }
  }
  if (sound) {
    try {
      const block = soundBlock(module, new Uint8Array(sound));
      self.postMessage({ id: soundId, ok: true, block, sound }, [sound]);
    } catch (e) {
      self.postMessage({ id: soundId, ok: false, error: `${e.message || e}` });
    }
  }
  try {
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
