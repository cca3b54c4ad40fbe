// Draco's own WebAssembly decoder (npm draco3d, what three.js' DRACOLoader runs)
// on a folder of .drc frames under Node: positions, UVs and indices as typed
// arrays per frame, as a player needs them. The peer of bench/wasm_speed.mjs.
//   node bench/draco_wasm_speed.cjs FOLDER [REPEATS]
const fs = require('fs');
const path = require('path');
const draco3d = require('draco3d');

(async () => {
  const dir = process.argv[2];
  const repeats = Number(process.argv[3] || 3);
  const files = fs.readdirSync(dir).filter((f) => f.endsWith('.drc')).sort().map((f) => fs.readFileSync(path.join(dir, f)));
  const m = await draco3d.createDecoderModule({});
  let best = Infinity;
  let vertices = 0;
  for (let r = 0; r < repeats; r += 1) {
    const t0 = performance.now();
    vertices = 0;
    for (const bytes of files) {
      const decoder = new m.Decoder();
      const buffer = new m.DecoderBuffer();
      buffer.Init(new Int8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength), bytes.byteLength);
      const mesh = new m.Mesh();
      const status = decoder.DecodeBufferToMesh(buffer, mesh);
      if (!status.ok()) throw new Error(status.error_msg());
      const n = mesh.num_points();
      const faces = mesh.num_faces();
      const indexPtr = m._malloc(faces * 12);
      decoder.GetTrianglesUInt32Array(mesh, faces * 12, indexPtr);
      const indices = new Uint32Array(m.HEAPU32.buffer, indexPtr, faces * 3).slice();
      m._free(indexPtr);
      for (const [type, comps] of [[m.POSITION, 3], [m.TEX_COORD, 2]]) {
        const id = decoder.GetAttributeId(mesh, type);
        if (id < 0) continue;
        const attr = decoder.GetAttribute(mesh, id);
        const bytesLen = n * comps * 4;
        const p = m._malloc(bytesLen);
        decoder.GetAttributeDataArrayForAllPoints(mesh, attr, m.DT_FLOAT32, bytesLen, p);
        const data = new Float32Array(m.HEAPF32.buffer, p, n * comps).slice();
        m._free(p);
        void data;
      }
      vertices += n;
      void indices;
      m.destroy(mesh);
      m.destroy(buffer);
      m.destroy(decoder);
    }
    best = Math.min(best, (performance.now() - t0) / 1000);
  }
  console.log(`draco3d frames ${files.length} best_s ${best.toFixed(4)} ms_per_frame ${((1000 * best) / files.length).toFixed(3)} mean_points ${Math.round(vertices / files.length)}`);
})();
