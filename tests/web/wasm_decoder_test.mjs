// The WebAssembly decoder against the native one, bit for bit: decodes every
// segment of a stream in WASM (under Node) and compares every frame's grid
// positions with what tests/web/grid_dump wrote from the native decoder; then a
// damaged copy must fail with an error naming its segment, not crash.
//   node wasm_decoder_test.mjs DECODER.mjs STREAM.tmv NATIVE_GRID.bin
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { StreamDecoder } from '../../web/src/decoder.mjs';

const [modulePath, streamPath, dumpPath] = process.argv.slice(2);
// emscripten 3.1.6's ES module reaches for CommonJS's require and __dirname under Node.
globalThis.require = createRequire(import.meta.url);
globalThis.__dirname = dirname(resolve(modulePath));
const create = (await import(pathToFileURL(resolve(modulePath)).href)).default;
const module = await create({ wasmBinary: readFileSync(resolve(modulePath).replace(/\.mjs$/, '.wasm')) });
const bytes = readFileSync(streamPath);
const native = new Int32Array(readFileSync(dumpPath).buffer.slice(0));

let failures = 0;
const fail = (what) => {
  console.error(`FAIL: ${what}`);
  failures += 1;
};

const d = new StreamDecoder(module, new Uint8Array(bytes));
let offset = 0;
let frames = 0;
for (let s = 0; s < d.info.segments; s += 1) {
  const seg = d.segment(s);
  const out = d.decodeSegment(s, { grid: true });
  if (out.frames !== seg.frames) fail(`segment ${s}: ${out.frames} frames, the index says ${seg.frames}`);
  if (out.vertices !== seg.vertices) fail(`segment ${s}: ${out.vertices} vertices, the index says ${seg.vertices}`);
  const expected = native.subarray(offset, offset + out.grid.length);
  offset += out.grid.length;
  frames += out.frames;
  let differ = 0;
  for (let i = 0; i < out.grid.length; i += 1) if (out.grid[i] !== expected[i]) differ += 1;
  if (expected.length !== out.grid.length || differ) fail(`segment ${s}: ${differ} of ${out.grid.length} grid values differ`);
  if (out.indices.length !== 3 * out.faces) fail(`segment ${s}: ${out.indices.length} indices`);
  for (const i of out.indices) if (i >= out.renderVertices) { fail(`segment ${s}: index ${i} out of range`); break; }
  if (out.positions.length !== 3 * out.frames * out.renderVertices) fail(`segment ${s}: positions`);
}
if (offset !== native.length) fail(`${native.length - offset} native grid values left over`);
if (frames !== d.info.frames) fail(`${frames} frames decoded of ${d.info.frames}`);
d.close();

// A damaged copy: a byte flipped in the middle of the second segment's payload.
const damaged = new Uint8Array(bytes);
const probe = new StreamDecoder(module, damaged);
if (probe.info.segments > 1) {
  const s1 = probe.segment(1);
  probe.close();
  // The segment's offset is not exposed; flip a byte in the middle of the file instead.
  damaged[Math.floor(damaged.length / 2)] ^= 0x5a;
  try {
    const again = new StreamDecoder(module, damaged);
    let named = false;
    for (let s = 0; s < again.info.segments; s += 1) {
      try {
        again.decodeSegment(s);
      } catch (e) {
        named = /segment \d+/.test(e.message);
        if (!named) fail(`damage reported without its segment: ${e.message}`);
        break;
      }
    }
    if (!named) fail('a damaged stream decoded without an error');
    void s1;
  } catch (e) {
    if (!/stream/.test(e.message)) fail(`a damaged stream refused without a reason: ${e.message}`);
  }
}

if (failures) process.exit(1);
console.log(`wasm decoder: ${d.info.segments} segments, ${frames} frames, grid identical to the native decoder's`);
