// A decoding worker of the volumes' pool (web/src/pool.mjs): decodes a group's geometry segment (a complete .tmv stream of
// one segment, docs/STREAMING.md) with the WebAssembly decoder (web/wasm) and reads its texture
// block's layout with the same module, posting the results back as transferables, so that
// decoding never blocks the page's frames. The page downloads the files (it times the
// downloads) and hands their bytes over.
//   in:  first {init: {wasmUrl}} (the .wasm's URL; null: beside tempomesh_decoder.mjs), then
//        {id, bytes, textureId?, texture?, soundId?, sound?, frames}   ArrayBuffers, transferred
//   out: first, with a texture: {id: textureId, ok: true, block: {codec, width, height, packets}, texture}
//        (the texture's buffer back, `packets` [offset, size] into it), with a sound block
//        {id: soundId, ok: true, block: {codec, channels, ..., packets}, sound} likewise, then
//        {id, ok: true, group, ms (the decoding's time)} | {id, ok: false, error}
import createTempomeshDecoder from './tempomesh_decoder.mjs';
import { StreamDecoder, soundBlock, textureBlock } from './decoder.mjs';

let ready = null;
/** The decoder's module, made once (its .wasm from `wasmUrl` where given). */
function decoderModule(wasmUrl) {
  if (!ready) ready = createTempomeshDecoder(wasmUrl ? { locateFile: (name) => (name.endsWith('.wasm') ? wasmUrl : name) } : {});
  return ready;
}

self.onmessage = async (event) => {
  if (event.data.init) {
    decoderModule(event.data.init.wasmUrl).catch(() => {}); // compiles meanwhile; a failure is answered per request
    return;
  }
  const { id, bytes, textureId, texture, soundId, sound, frames } = event.data;
  let module;
  try {
    module = await decoderModule(null);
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
    const t0 = performance.now();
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
      self.postMessage({ id, ok: true, group, ms: performance.now() - t0 }, [g.positions.buffer, g.uvs.buffer, g.indices.buffer]);
    } finally {
      decoder.close();
    }
  } catch (e) {
    self.postMessage({ id, ok: false, error: `${e.message || e}` });
  }
};
