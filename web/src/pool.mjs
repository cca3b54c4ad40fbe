// What every volume on a page shares (web/src/volume.mjs): one pool of decoding workers (each
// runs the WebAssembly decoder, web/src/worker.mjs) and one network budget (downloads one after
// the other, one throughput estimate, each volume's rendition chosen from its share of it), so
// that two volumes neither start two sets of workers nor each assume the whole link.
//
// Where the worker and the WebAssembly module are: beside this module unless `configure` says
// otherwise (a CDN: a worker of another origin is started through a same-origin shim).

const settings = {
  workerUrl: null, // default: worker.js beside this module
  wasmUrl: null, // default: tempomesh_decoder.wasm beside the worker
  workers: null, // default: the cores less one, 1 to 4
};

/**
 * Sets where the decoder is loaded from and how many workers decode, before the first volume
 * loads (a pool already running keeps its own).
 * @param {{workerUrl?: string|URL, wasmUrl?: string|URL, workers?: number}} options
 */
export function configure(options = {}) {
  if (options.workerUrl !== undefined) settings.workerUrl = options.workerUrl ? String(options.workerUrl) : null;
  if (options.wasmUrl !== undefined) settings.wasmUrl = options.wasmUrl ? String(options.wasmUrl) : null;
  if (options.workers !== undefined) settings.workers = options.workers ? Math.max(1, Math.floor(options.workers)) : null;
}

/** The worker script's URL: the setting, else worker.js beside this module. */
function workerUrl() {
  return settings.workerUrl ? new URL(settings.workerUrl, location.href) : new URL('./worker.js', import.meta.url);
}

/**
 * Starts a module worker from `url`; one on another origin (a CDN) through a same-origin blob
 * that imports it (browsers start workers from their page's origin only).
 */
function startWorker(url) {
  if (url.origin === location.origin || url.protocol === 'blob:') return new Worker(url, { type: 'module' });
  const shim = URL.createObjectURL(new Blob([`import ${JSON.stringify(url.href)};`], { type: 'text/javascript' }));
  const worker = new Worker(shim, { type: 'module' });
  URL.revokeObjectURL(shim);
  return worker;
}

/** One worker and the requests it has not answered yet. */
class PooledWorker {
  constructor(worker) {
    this.worker = worker;
    this.pending = new Map(); // id -> {resolve, reject}
    this.worker.onmessage = (e) => {
      const p = this.pending.get(e.data.id);
      if (!p) return;
      this.pending.delete(e.data.id);
      if (e.data.ok) p.resolve(e.data);
      else p.reject(new Error(e.data.error));
    };
    this.worker.onerror = (e) => {
      const error = new Error(`the decoding worker failed: ${e.message || 'it did not start'}`);
      for (const p of this.pending.values()) p.reject(error);
      this.pending.clear();
    };
  }

  answer(id) {
    return new Promise((resolve, reject) => this.pending.set(id, { resolve, reject }));
  }

  terminate() {
    const error = new Error('the decoder was disposed');
    for (const p of this.pending.values()) p.reject(error);
    this.pending.clear();
    this.worker.terminate();
  }
}

/** The workers, shared by every volume; started with the first volume, ended with the last. */
class DecoderPool {
  constructor(adopted) {
    const cores = (typeof navigator !== 'undefined' && navigator.hardwareConcurrency) || 2;
    const size = settings.workers ?? Math.max(1, Math.min(4, cores - 1));
    const url = workerUrl();
    const wasm = settings.wasmUrl ? new URL(settings.wasmUrl, location.href).href : null;
    this.workers = [];
    for (let k = 0; k < size; k += 1) {
      const w = k === 0 && adopted ? adopted : startWorker(url);
      // The module's .wasm: where the host said, else beside the worker's decoder module.
      w.postMessage({ init: { wasmUrl: wasm } });
      this.workers.push(new PooledWorker(w));
    }
    this.nextId = 1;
    // Decoding time per request (ms, the workers' own measure), for the page's figures.
    this.decodeMs = 0;
    this.decoded = 0;
  }

  /**
   * Hands a group's files to the least busy worker (their buffers handed over): the geometry
   * decoded, the texture and sound blocks' layouts read by the decoder's own code (the
   * pictures' answer comes first). Returns {geometry, texture, sound}: promises of the decoded
   * group and of {block, texture} / {block, sound} (null without that file).
   */
  decode(geometry, texture, sound, frames) {
    const w = this.workers.reduce((a, b) => (b.pending.size < a.pending.size ? b : a));
    const id = this.nextId;
    this.nextId += 3;
    const answers = {
      geometry: w.answer(id).then((a) => {
        this.decodeMs += a.ms || 0;
        this.decoded += 1;
        return { ...a.group, ms: a.ms || 0 };
      }),
      texture: texture ? w.answer(id + 1) : null,
      sound: sound ? w.answer(id + 2) : null,
    };
    w.worker.postMessage({ id, bytes: geometry, textureId: id + 1, texture, soundId: id + 2, sound, frames },
      [geometry, texture, sound].filter((b) => b));
    return answers;
  }

  terminate() {
    for (const w of this.workers) w.terminate();
    this.workers = [];
  }
}

/**
 * Fetches `url` whole: {buffer, start, end} (ms, from the request to the last byte as this
 * thread saw them: a library leaves the page's resource timing buffer to the page). Throws an
 * Error naming it on an HTTP error.
 */
export async function fetchBytes(url, signal) {
  const start = performance.now();
  const response = await fetch(url, { signal });
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  const buffer = await response.arrayBuffer();
  return { buffer, start, end: performance.now() };
}

/**
 * The page's network budget: groups are downloaded one after the other, whichever volume asks
 * (a group's download then measures the link alone), into one throughput estimate; each
 * volume that streams gets an equal share of it.
 */
class Network {
  constructor() {
    this.queue = Promise.resolve();
    this.throughput = null; // bits per second, smoothed
    this.streams = new Set(); // the volumes streaming now
  }

  /** Runs `job` (returns a promise) after every download queued before it. */
  enqueue(job) {
    const run = this.queue.then(job);
    this.queue = run.catch(() => {});
    return run;
  }

  /** One download of `bytes` in `seconds`, into the estimate. */
  measure(bytes, seconds) {
    const bps = (8 * bytes) / Math.max(seconds, 1e-3);
    this.throughput = this.throughput === null ? bps : 0.6 * this.throughput + 0.4 * bps;
    return this.throughput;
  }

  /** How many volumes share the link now (at least 1). */
  get sharing() { return Math.max(1, this.streams.size); }
}

let shared = null; // {pool, network, users}

/**
 * The page's pool and network, started for the first user (`adopted`: a worker the page
 * started early, which the pool takes over); `release` ends them with the last.
 */
export function acquireShared(adopted = null) {
  if (!shared) shared = { pool: new DecoderPool(adopted), network: new Network(), users: 0, audio: null };
  shared.users += 1;
  return shared;
}

export function releaseShared(s) {
  if (!shared || s !== shared) return;
  shared.users -= 1;
  if (shared.users > 0) return;
  shared.pool.terminate();
  if (shared.audio) shared.audio.close();
  shared = null;
}

/**
 * The page's one AudioContext for the volumes' sound (at `rate`: every track's is 48 kHz),
 * made with the first that has sound; null where the page has no Web Audio.
 */
export function sharedAudioContext(s, rate) {
  if (typeof AudioContext === 'undefined') return null;
  if (!s.audio || s.audio.sampleRate !== rate) {
    if (s.audio) return null; // another rate: the volume's own
    s.audio = new AudioContext({ sampleRate: rate, latencyHint: 'playback' });
  }
  return s.audio;
}

/** The page's shared state now (null when no volume holds it): for figures and tests. */
export function sharedState() {
  if (!shared) return null;
  return {
    workers: shared.pool.workers.length,
    users: shared.users,
    throughputBps: shared.network.throughput,
    streams: shared.network.streams.size,
    decodeMs: shared.pool.decodeMs,
    decodedGroups: shared.pool.decoded,
  };
}
