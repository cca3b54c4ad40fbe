// The WebAssembly stream decoder (web/wasm) behind a small JavaScript class,
// the same in a page, a Web Worker and Node. One segment (a key-frame group)
// at a time; the arrays returned are copies that may be transferred.
export class StreamDecoder {
  /** @param {object} module the instance createTempomeshDecoder() resolved to */
  constructor(module, bytes) {
    this.m = module;
    const p = module._malloc(bytes.length);
    if (!p) throw new Error(`no memory for a stream of ${bytes.length} bytes`);
    module.HEAPU8.set(bytes, p);
    this.handle = module._tm_open(p, bytes.length);
    module._free(p);
    if (!this.handle) throw new Error(module.UTF8ToString(module._tm_error()));
    const info = this._doubles(13, (q) => module._tm_info(this.handle, q));
    this.info = {
      frames: info[0], segments: info[1], fps: info[2], tolerance: info[3],
      bboxMin: [info[4], info[5], info[6]], bboxMax: [info[7], info[8], info[9]],
      hasUvs: info[10] !== 0, textureCodec: info[11], textureWidth: info[12],
    };
  }

  _doubles(n, fill) {
    const q = this.m._malloc(8 * n);
    if (!q) throw new Error('out of memory');
    fill(q);
    const out = Array.from(this.m.HEAPF64.subarray(q / 8, q / 8 + n));
    this.m._free(q);
    return out;
  }

  _u32(n, fill) {
    const q = this.m._malloc(4 * n);
    if (!q) throw new Error('out of memory');
    const rc = fill(q);
    const out = Array.from(this.m.HEAPU32.subarray(q / 4, q / 4 + n));
    this.m._free(q);
    return [rc, out];
  }

  /** Segment s: {firstFrame, frames, vertices, faces} */
  segment(s) {
    const [rc, v] = this._u32(4, (q) => this.m._tm_segment_info(this.handle, s, q));
    if (rc < 0) throw new Error(`no segment ${s}`);
    return { firstFrame: v[0], frames: v[1], vertices: v[2], faces: v[3] };
  }

  /**
   * Decodes segment s: {frames, vertices, renderVertices, faces, grid (Int32Array, frames x
   * vertices x 3), positions (Float32Array, frames x renderVertices x 3), uvs (Float32Array),
   * indices (Uint32Array)}. Throws an Error naming the segment on damage.
   */
  decodeSegment(s, { grid = false } = {}) {
    const m = this.m;
    if (m._tm_decode_segment(this.handle, s) !== 0) throw new Error(m.UTF8ToString(m._tm_error()));
    const [, c] = this._u32(4, (q) => m._tm_counts(this.handle, q));
    const [frames, vertices, renderVertices, faces] = c;
    const view = (heap, ptr, n) => heap.slice(ptr / heap.BYTES_PER_ELEMENT, ptr / heap.BYTES_PER_ELEMENT + n);
    return {
      frames, vertices, renderVertices, faces,
      grid: grid ? view(m.HEAP32, m._tm_grid(this.handle), frames * vertices * 3) : null,
      positions: view(m.HEAPF32, m._tm_positions(this.handle), frames * renderVertices * 3),
      uvs: view(m.HEAPF32, m._tm_uvs(this.handle), this.info.hasUvs ? renderVertices * 2 : 0),
      indices: view(m.HEAPU32, m._tm_indices(this.handle), faces * 3),
    };
  }

  close() {
    if (this.handle) this.m._tm_close(this.handle);
    this.handle = 0;
  }
}

/**
 * A group's texture block (a package's .tmt file) of `frames` frames, read by the C++ decoder's
 * own layout (codec/detail/container): {codec, width, height, packets: [[offset, size], ...]},
 * offsets into `bytes`. Throws an Error naming the damage.
 */
export function textureBlock(module, bytes, frames) {
  const m = module;
  const p = m._malloc(Math.max(1, bytes.length));
  const q = m._malloc(4 * (3 + 2 * frames));
  if (!p || !q) throw new Error(`no memory for a texture block of ${bytes.length} bytes`);
  try {
    m.HEAPU8.set(bytes, p);
    if (m._tm_texture_block(p, bytes.length, frames, q) !== 0) throw new Error(m.UTF8ToString(m._tm_error()));
    const v = m.HEAPU32.subarray(q / 4, q / 4 + 3 + 2 * frames);
    const packets = [];
    for (let k = 0; k < frames; k += 1) packets.push([v[3 + 2 * k], v[4 + 2 * k]]);
    return { codec: v[0], width: v[1], height: v[2], packets };
  } finally {
    m._free(p);
    m._free(q);
  }
}

/**
 * A group's sound block (a package's .tma file), read by the C++ decoder's own layout
 * (codec/detail/container): {codec, channels, rate, firstSample, samples, skip, firstFrame,
 * frames, packets: [[offset, size], ...]}, offsets into `bytes`. Throws an Error naming the damage.
 */
export function soundBlock(module, bytes) {
  const m = module;
  const capacity = 10 + 2 * Math.floor(bytes.length / 3);
  const p = m._malloc(Math.max(1, bytes.length));
  const q = m._malloc(4 * capacity);
  if (!p || !q) throw new Error(`no memory for a sound block of ${bytes.length} bytes`);
  try {
    m.HEAPU8.set(bytes, p);
    const n = m._tm_sound_block(p, bytes.length, q, capacity);
    if (n < 0) throw new Error(m.UTF8ToString(m._tm_error()));
    const v = m.HEAPU32.subarray(q / 4, q / 4 + 10 + 2 * n);
    const packets = [];
    for (let k = 0; k < n; k += 1) packets.push([v[10 + 2 * k], v[11 + 2 * k]]);
    return {
      codec: v[0], channels: v[1], rate: v[2], firstSample: v[3] + v[4] * 4294967296, samples: v[5],
      skip: v[6], firstFrame: v[7], frames: v[8], packets,
    };
  } finally {
    m._free(p);
    m._free(q);
  }
}

/** The name of texture codec `id` in the format's table ("av1", "vp9"; "" for another). */
export function textureCodecName(module, id) {
  return module.UTF8ToString(module._tm_texture_codec_name(id));
}
