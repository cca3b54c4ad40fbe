// The WebAssembly decoder against the native one, bit for bit: decodes every
// segment of each stream in WASM (under Node) and compares every frame's grid
// positions with what tests/web/grid_dump writes from the native decoder; then
// a damaged copy must fail with an error naming its segment, not crash. The
// streams: the golden streams of tests/codec/streams and a 40-frame sample
// encoded here (with a texture track, whose blocks the decoder must step over).
// Skips (exit 77) when the module is not built (scripts/build_web.sh).
//   node wasm_decoder_test.mjs TEMPOMESH_CLI GRID_DUMP
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { StreamDecoder, soundBlock, textureBlock, textureCodecName } from '../../web/src/decoder.mjs';
import { loadDecoder } from './node_decoder.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const [cli, gridDump] = process.argv.slice(2);
const module = await loadDecoder();
if (!module) {
  console.log('skipped: the WebAssembly decoder is not built (scripts/build_web.sh)');
  process.exit(77);
}

const work = mkdtempSync(join(tmpdir(), 'tempomesh-wasm-'));
process.on('exit', () => rmSync(work, { recursive: true, force: true }));
const run = (cmd, args) => {
  const r = spawnSync(cmd, args, { encoding: 'utf8', timeout: 300000 });
  if (r.status !== 0) throw new Error(`${cmd} ${args.join(' ')}: ${r.stderr}`);
};
run(cli, ['sample', '--frames', '40', '--faces', '6000', '--frame-textures', '--texture-size', '128', '-o', join(work, 's'), '-y']);
run(cli, ['encode', join(work, 's/frames'), '-o', join(work, 's.tmv'), '--texture-bitrate', '300', '--audio',
  join(work, 's/audio.wav'), '-y']);
const streams = [join(root, 'tests/codec/streams/v1.0/golden_sample.tmv'),
  join(root, 'tests/codec/streams/v1.0/golden_sphere.tmv'), join(work, 's.tmv')];

let failures = 0;
const fail = (what) => {
  console.error(`FAIL: ${what}`);
  failures += 1;
};

for (const streamPath of streams) {
  const bytes = readFileSync(streamPath);
  run(gridDump, [streamPath, join(work, 'grid.bin')]);
  const file = readFileSync(join(work, 'grid.bin')); // may be a view into a larger pooled buffer
  const native = new Int32Array(file.buffer.slice(file.byteOffset, file.byteOffset + file.length));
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
  // Each texture block's layout as the WASM module reads it (the player's only reader of it)
  // against the native reader's; the codec's name from the format's table; a cut block refused.
  const layouts = JSON.parse(readFileSync(join(work, 'grid.bin.json'), 'utf8'));
  layouts.forEach((native, s) => {
    const block = readFileSync(join(work, `grid.bin.${s}.tmt`));
    const t = textureBlock(module, new Uint8Array(block), native.frames);
    if (t.codec !== native.codec || t.width !== native.width || t.height !== native.height
        || JSON.stringify(t.packets) !== JSON.stringify(native.packets))
      fail(`segment ${s}: texture block layout ${JSON.stringify(t)} differs from the native ${JSON.stringify(native)}`);
    if (textureCodecName(module, t.codec) !== native.name) fail(`codec ${t.codec}: named ${textureCodecName(module, t.codec)}`);
    let refused = false;
    try {
      textureBlock(module, new Uint8Array(block.subarray(0, block.length - 1)), native.frames);
    } catch (e) {
      refused = /texture block/.test(e.message);
    }
    if (!refused) fail(`segment ${s}: a texture block one byte short was not refused by name`);
  });
  if (d.info.textureCodec && !layouts.length) fail('a texture track without texture blocks');
  // Each sound block's layout as the WASM module reads it (the player's reader) against the
  // native one's; a cut block refused by name.
  const sounds = JSON.parse(readFileSync(join(work, 'grid.bin.sound.json'), 'utf8'));
  sounds.forEach((native, s) => {
    const block = readFileSync(join(work, `grid.bin.${s}.tma`));
    const b = soundBlock(module, new Uint8Array(block));
    const fields = ['codec', 'channels', 'rate', 'firstSample', 'samples', 'skip', 'firstFrame', 'frames'];
    if (fields.some((f) => b[f] !== native[f]) || JSON.stringify(b.packets) !== JSON.stringify(native.packets))
      fail(`segment ${s}: sound block layout ${JSON.stringify(b)} differs from the native ${JSON.stringify(native)}`);
    let refused = false;
    try {
      soundBlock(module, new Uint8Array(block.subarray(0, block.length - 1)));
    } catch (e) {
      refused = /sound block/.test(e.message);
    }
    if (!refused) fail(`segment ${s}: a sound block one byte short was not refused by name`);
  });
  if (streamPath.endsWith('s.tmv') && sounds.length !== d.info.segments) fail(`${sounds.length} sound blocks for ${d.info.segments} segments`);
  if (frames !== d.info.frames) fail(`${frames} frames decoded of ${d.info.frames}`);
  d.close();

  // A damaged copy (geometry-only streams: the middle byte lies in a segment's checked
  // payload): refused with a reason, or one segment fails naming itself; never a crash.
  if (d.info.textureCodec === 0 && d.info.segments > 1) {
    const damaged = new Uint8Array(bytes);
    damaged[Math.floor(damaged.length / 2)] ^= 0x5a;
    let reported = false;
    try {
      const again = new StreamDecoder(module, damaged);
      for (let s = 0; s < again.info.segments && !reported; s += 1) {
        try {
          again.decodeSegment(s);
        } catch (e) {
          reported = true;
          if (!/segment \d+/.test(e.message)) fail(`damage reported without its segment: ${e.message}`);
        }
      }
      again.close();
    } catch (e) {
      reported = true;
      if (!e.message) fail('a damaged stream refused without a reason');
    }
    if (!reported) fail('a damaged stream decoded without an error');
  }
  console.log(`${streamPath}: ${d.info.segments} segments, ${frames} frames, grid identical to the native decoder's`
    + (layouts.length ? `; ${layouts.length} texture blocks laid out as the native reader finds them` : '')
    + (sounds.length ? `; ${sounds.length} sound blocks likewise` : ''));
}

if (failures) process.exit(1);
console.log('wasm decoder: every stream identical to the native decoder');
