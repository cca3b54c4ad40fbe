// The WebAssembly side of bench/wasm_vs_native.sh: web/wasm/decoder.cpp as
// emscripten built it (web/dist), under Node, on the same stream and loop as
// bench/decode_speed.cpp.
//   node bench/wasm_speed.mjs STREAM.tmv [REPEATS]
import { readFileSync } from 'node:fs';
import { StreamDecoder } from '../web/src/decoder.mjs';
import { loadDecoder, modulePath } from '../tests/web/node_decoder.mjs';

const m = await loadDecoder();
if (!m) throw new Error(`${modulePath}: not built (scripts/build_web.sh)`);
const bytes = new Uint8Array(readFileSync(process.argv[2]));
const repeats = Number(process.argv[3] || 5);
const d = new StreamDecoder(m, bytes);
let best = Infinity;
let frames = 0;
for (let r = 0; r < repeats; r += 1) {
  const t0 = performance.now();
  frames = 0;
  // The decoding itself, as decode_speed times it (the copies out to JavaScript are the worker's).
  for (let s = 0; s < d.info.segments; s += 1) {
    if (m._tm_decode_segment(d.handle, s) !== 0) throw new Error(m.UTF8ToString(m._tm_error()));
    frames += d.segment(s).frames;
  }
  best = Math.min(best, (performance.now() - t0) / 1000);
}
console.log(`wasm frames ${frames} best_s ${best.toFixed(4)} ms_per_frame ${((1000 * best) / frames).toFixed(3)}`);
