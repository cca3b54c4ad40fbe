#!/usr/bin/env node
// ktx2png: KTX2 textures with Basis Universal payloads (BasisLZ/ETC1S or
// UASTC), as in the Liam capture's array textures, to one PNG per layer.
//
//   node tools/ktx2png/ktx2png.mjs INPUT... -o DIR [--first N] [--json]
//
// INPUT is a .ktx2 file or a folder of them (sorted by the numbers in their
// names). Layers are numbered on across the files: with 5 layers per file,
// 00000.ktx2 gives frames 0-4, 00001.ktx2 frames 5-9 (--first N starts at N).
// Each frame is written as DIR/%05d.png (8-bit RGB; alpha dropped), staged as
// a temporary beside it and renamed when complete; nothing is written for a
// file that cannot be decoded. The transcoder is the one in the `three` npm
// package (examples/jsm/libs/basis), run under Node: no Debian package decodes
// Basis Universal.
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);

function fail(message) {
  process.stderr.write(`ktx2png: ${message}\n`);
  process.exit(1);
}

function usage() {
  process.stdout.write(
    'Usage: ktx2png INPUT... -o DIR [--first N] [--json]\n' +
      '  INPUT      .ktx2 file(s) or folder(s) of them (Basis Universal payloads)\n' +
      '  -o DIR     output folder for %05d.png, one per layer (created if missing)\n' +
      '  --first N  number of the first frame (default 0)\n' +
      '  --json     a report on stdout\n');
}

const args = process.argv.slice(2);
const inputs = [];
let outDir = null, first = 0, json = false;
for (let i = 0; i < args.length; ++i) {
  const a = args[i];
  if (a === '-h' || a === '--help') { usage(); process.exit(0); }
  else if (a === '-o' || a === '--output') outDir = args[++i];
  else if (a === '--first') {
    first = Number(args[++i]);
    if (!Number.isInteger(first) || first < 0) fail(`--first: not a frame number: ${args[i]}`);
  } else if (a === '--json') json = true;
  else if (a.startsWith('-')) fail(`unknown option ${a} (see --help)`);
  else inputs.push(a);
}
if (inputs.length === 0) fail('no input (see --help)');
if (!outDir) fail('no output folder: -o DIR');

const naturalKey = (s) => s.split(/(\d+)/).map((t, k) => (k % 2 ? t.padStart(20, '0') : t)).join('');
const files = [];
for (const input of inputs) {
  let st;
  try { st = fs.statSync(input); } catch { fail(`${input}: no such file or folder`); }
  if (st.isDirectory()) {
    const names = fs.readdirSync(input).filter((n) => n.toLowerCase().endsWith('.ktx2'));
    if (names.length === 0) fail(`${input}: no .ktx2 file in this folder`);
    names.sort((x, y) => (naturalKey(x) < naturalKey(y) ? -1 : 1));
    for (const n of names) files.push(path.join(input, n));
  } else if (st.isFile()) files.push(input);
  else fail(`${input}: not a regular file or folder`);
}

// --- PNG writer (8-bit RGB, filter 0 on every row, zlib from Node) --------
const crcTable = new Uint32Array(256).map((_, n) => {
  let c = n;
  for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(buf) {
  let c = 0xffffffff;
  for (let i = 0; i < buf.length; ++i) c = crcTable[(c ^ buf[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
function chunk(type, data) {
  const out = Buffer.alloc(12 + data.length);
  out.writeUInt32BE(data.length, 0);
  out.write(type, 4, 'ascii');
  data.copy(out, 8);
  out.writeUInt32BE(crc32(out.subarray(4, 8 + data.length)), 8 + data.length);
  return out;
}
function encodePng(width, height, rgba) {
  const raw = Buffer.alloc((width * 3 + 1) * height);
  for (let y = 0; y < height; ++y) {
    const row = y * (width * 3 + 1);
    for (let x = 0; x < width; ++x) {
      const s = (y * width + x) * 4, d = row + 1 + x * 3;
      raw[d] = rgba[s]; raw[d + 1] = rgba[s + 1]; raw[d + 2] = rgba[s + 2];
    }
  }
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8; ihdr[9] = 2; // 8-bit, RGB
  const signature = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  return Buffer.concat([signature, chunk('IHDR', ihdr), chunk('IDAT', zlib.deflateSync(raw, { level: 6 })),
                        chunk('IEND', Buffer.alloc(0))]);
}

// --- KTX2 header checks before the transcoder sees the bytes --------------
const KTX2_ID = Buffer.from([0xab, 0x4b, 0x54, 0x58, 0x20, 0x32, 0x30, 0xbb, 0x0d, 0x0a, 0x1a, 0x0a]);
const MAX_SIDE = 16384;
function checkHeader(name, bytes) {
  if (bytes.length < 80 || !bytes.subarray(0, 12).equals(KTX2_ID)) fail(`${name}: not a KTX2 file`);
  const vkFormat = bytes.readUInt32LE(12), width = bytes.readUInt32LE(20), height = bytes.readUInt32LE(24);
  const supercompression = bytes.readUInt32LE(44);
  if (vkFormat !== 0)
    fail(`${name}: KTX2 of Vulkan format ${vkFormat}, not Basis Universal (ktx2png transcodes Basis payloads only)`);
  if (supercompression !== 0 && supercompression !== 1)
    fail(`${name}: KTX2 supercompression ${supercompression}, not BasisLZ (1) or none (UASTC, 0)`);
  if (width === 0 || height === 0 || width > MAX_SIDE || height > MAX_SIDE)
    fail(`${name}: ${width} x ${height} pixels is beyond the limit (${MAX_SIDE} per side)`);
}

// --- transcoding -----------------------------------------------------------
let basisDir;
try {
  basisDir = path.dirname(require.resolve('three/examples/jsm/libs/basis/basis_transcoder.js'));
} catch {
  fail('the `three` npm package is missing: run `npm ci` in the repository (scripts/setup.sh does)');
}
// The transcoder is a classic script (a global BASIS factory) inside an ES-module package: evaluate it as one.
let basis;
try {
  const script = path.join(basisDir, 'basis_transcoder.js');
  const source = fs.readFileSync(script, 'utf8') + '\nreturn BASIS;';
  const BASIS = new Function('require', '__filename', '__dirname', source)(require, script, basisDir);
  basis = await BASIS({ wasmBinary: fs.readFileSync(path.join(basisDir, 'basis_transcoder.wasm')) });
  basis.initializeBasis();
} catch (e) {
  fail(`the Basis transcoder in ${basisDir} did not load (${String(e.message || e).slice(0, 200)})`);
}
const RGBA32 = 13; // basisu transcoder_texture_format::cTFRGBA32

fs.mkdirSync(outDir, { recursive: true });
const written = [];
let frame = first;
for (const file of files) {
  let bytes;
  try { bytes = fs.readFileSync(file); } catch (e) { fail(`${file}: cannot read (${e.code || e.message})`); }
  checkHeader(file, bytes);
  const ktx2 = new basis.KTX2File(new Uint8Array(bytes));
  try {
    if (!ktx2.isValid()) fail(`${file}: damaged KTX2 (the transcoder refused its header)`);
    const width = ktx2.getWidth(), height = ktx2.getHeight();
    const layers = Math.max(1, ktx2.getLayers()), faces = ktx2.getFaces();
    if (faces !== 1) fail(`${file}: a cube map (${faces} faces), not a 2D texture`);
    if (!ktx2.startTranscoding()) fail(`${file}: damaged KTX2 (transcoding could not start)`);
    const images = [];
    for (let layer = 0; layer < layers; ++layer) {
      const rgba = new Uint8Array(ktx2.getImageTranscodedSizeInBytes(0, layer, 0, RGBA32));
      if (!ktx2.transcodeImage(rgba, 0, layer, 0, RGBA32, 0, -1, -1))
        fail(`${file}: damaged KTX2 (layer ${layer} did not transcode)`);
      images.push(encodePng(width, height, rgba));
    }
    // Every layer decoded: only now is anything written.
    for (const png of images) {
      const target = path.join(outDir, `${String(frame).padStart(5, '0')}.png`);
      const temp = path.join(outDir, `.${path.basename(target)}.tmp-${process.pid}`);
      fs.writeFileSync(temp, png);
      fs.renameSync(temp, target);
      written.push({ frame, file: target, source: file, width, height });
      ++frame;
    }
  } finally {
    ktx2.close();
    ktx2.delete();
  }
}
if (json) process.stdout.write(JSON.stringify({ frames: written.length, first, files: written }, null, 2) + '\n');
else process.stderr.write(`ktx2png: ${written.length} frames from ${files.length} files -> ${outDir}\n`);
