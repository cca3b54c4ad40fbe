// The tempomesh web player: plays a packaged stream (docs/STREAMING.md) with
// three.js. Geometry is decoded by the WebAssembly decoder in a worker, the
// texture of each group by WebCodecs' VideoDecoder into VideoFrames; a frame is
// shown only when both its geometry and its picture are there, so the two
// never drift. Groups are fetched a few ahead, at a rendition chosen from the
// measured throughput and switched at group boundaries. With a sound track (manifest 1.2)
// each group's sound is decoded by WebCodecs' AudioDecoder and played through an
// AudioContext whose clock leads: the frame shown is the one the sound is at.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { SoundOutput, decodeSound } from './sound.mjs';

/** A performance mark, once per page: where the first frame's time goes (bench/web_playback.mjs). */
const marked = new Set();
function mark(name) {
  if (marked.has(name)) return;
  marked.add(name);
  performance.mark(`tempomesh:${name}`);
}

/**
 * Decodes one group's pictures with a fresh VideoDecoder into `entry.pictures`, in the order
 * they come out, as each comes out (the first can be shown before the last is decoded);
 * resolves when all are. Each picture's timestamp is its frame's in the sequence (`first`
 * on), so the player tells which frame a picture is from the picture itself. `fed()` is
 * called once every picture is with the decoder (it decodes off this thread). A group
 * released meanwhile (`entry.released`: its decoder closed) closes what still comes out and
 * resolves quietly.
 */
async function decodePictures(block, codecString, fps, first, what, entry, fed) {
  let failure = null;
  let count = 0;
  const decoder = new VideoDecoder({
    output: (frame) => {
      mark('first-picture');
      count += 1;
      if (entry.released || failure) frame.close();
      else entry.pictures.push(frame);
    },
    error: (e) => { failure = failure || e; },
  });
  entry.videoDecoder = decoder;
  decoder.configure({ codec: codecString, codedWidth: block.width, codedHeight: block.height });
  block.packets.forEach((data, i) => {
    const timestamp = Math.round(((first + i) * 1e6) / fps);
    decoder.decode(new EncodedVideoChunk({ type: i === 0 ? 'key' : 'delta', timestamp, data }));
  });
  fed();
  try {
    await decoder.flush();
  } catch (e) {
    failure = failure || e;
  }
  if (decoder.state !== 'closed') decoder.close();
  if (entry.released) return;
  if (failure || count !== block.packets.length)
    throw new Error(`${what}: ${failure ? failure.message : `${count} of ${block.packets.length} pictures`}`);
}

/** The download of a response: [start, end] in ms (the network's own times where the page has them). */
function downloadTimes(url, start, end) {
  const timing = performance.getEntriesByName(url, 'resource');
  const t = timing.length ? timing[timing.length - 1] : null;
  // Keep the page's timing buffer from filling (250 entries by default: new ones would be lost).
  if (performance.getEntriesByType('resource').length > 200) performance.clearResourceTimings();
  return t && t.responseEnd > 0 ? [t.startTime, t.responseEnd] : [start, end];
}

async function fetchBytes(url, signal) {
  const start = performance.now();
  const response = await fetch(url, { signal });
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  const buffer = await response.arrayBuffer();
  const [t0, t1] = downloadTimes(url, start, performance.now());
  return { buffer, start: t0, end: t1 };
}

export class Player {
  /**
   * @param {HTMLElement} container where the canvas goes
   * @param {string} manifestUrl
   * @param {object} options {workerUrl, ahead (groups fetched ahead, 3), rendition ('auto' or an index), loop,
   *   sound (play the sound track, true), muted (false), volume (1)}
   */
  constructor(container, manifestUrl, options = {}) {
    this.container = container;
    this.manifestUrl = new URL(manifestUrl, location.href);
    this.ahead = options.ahead ?? 3;
    this.loop = options.loop ?? true;
    this.auto = (options.rendition ?? 'auto') === 'auto';
    this.rendition = this.auto ? null : Number(options.rendition);
    // The rendition of the first groups under 'auto' (default: the middle one).
    this.start = options.start ?? null;
    // Step mode (tests, frame-exact captures): every frame shown once, none dropped, the clock
    // advancing one frame per rendered frame instead of by wall time.
    this.step = options.step ?? false;
    this.view = options.view ?? 'front';
    // The sound track (none in step mode: its clock is the rendered frames').
    this.soundWanted = (options.sound ?? true) && !this.step;
    this.sound = null;
    const early = window.tempomeshEarly;
    this.worker = early && early.worker
      ? early.worker
      : new Worker(options.workerUrl ?? new URL('./worker.js', import.meta.url), { type: 'module' });
    this.earlyManifest = early && early.manifest && early.manifest.url === this.manifestUrl.href
      ? early.manifest.response : null;
    this.pending = new Map(); // worker request id -> {resolve, reject}
    this.nextId = 1;
    this.worker.onmessage = (e) => {
      const p = this.pending.get(e.data.id);
      if (!p) return;
      this.pending.delete(e.data.id);
      if (e.data.ok) p.resolve(e.data);
      else p.reject(new Error(e.data.error));
    };
    this.groups = new Map(); // group -> {promise, value, error, rendition, group, pictures}
    // Groups are downloaded one after the other (each group's two files together), so that a
    // group's download time measures the connection alone; decoding overlaps the next download.
    this.downloads = Promise.resolve();
    this.listeners = new Set();
    this.throughput = null; // bits per second, smoothed
    this.state = {
      ready: false, playing: false, buffering: true, frame: -1, frameShown: -1, geometryFrame: -1,
      textureFrame: -1, rendition: null, renditionId: null, droppedFrames: 0, stalls: 0, stallMs: 0,
      longestStallMs: 0, stallLog: [], switches: 0, errors: [], firstFrameMs: null, throughputBps: null,
      // present: a sound track plays; blocked: the browser waits for a user's gesture (the
      // clock is the page's until then); running: sound and picture in step now.
      sound: { present: false, blocked: false, running: false, muted: options.muted ?? false,
        volume: options.volume ?? 1, errors: 0 },
    };
    this.history = []; // the last shown frames: {frame, geometryFrame, textureFrame, rendition}
  }

  on(f) { this.listeners.add(f); }
  emit() { for (const f of this.listeners) f(this.state); }

  error(message) {
    console.error(`tempomesh player: ${message}`);
    this.state.errors.push(message);
    if (this.state.errors.length > 50) this.state.errors.shift();
    this.emit();
  }

  async load() {
    const response = await (this.earlyManifest || fetch(this.manifestUrl));
    if (!response.ok) throw new Error(`${this.manifestUrl}: HTTP ${response.status}`);
    const m = await response.json();
    if (m.format !== 'tempomesh-package' || !/^1\./.test(m.version))
      throw new Error(`${this.manifestUrl}: not a tempomesh package of version 1.x`);
    this.manifest = m;
    mark('manifest');
    this.fps = m.fps;
    this.groupOf = new Int32Array(m.frames);
    m.groups.forEach((g, i) => this.groupOf.fill(i, g.first_frame, g.first_frame + g.frames));
    if (this.rendition === null) this.rendition = this.pickStart();
    if (m.sound && this.soundWanted && typeof AudioDecoder !== 'undefined') {
      this.sound = new SoundOutput(m.sound.rate);
      this.sound.setVolume(this.state.sound.volume, this.state.sound.muted);
      this.state.sound.present = true;
      const update = () => {
        this.state.sound.blocked = !this.sound.allowed;
        // Suspended (a background tab, an interruption): the sound's clock stops, so the picture
        // takes its own until the next tick that may start the sound again in step.
        if (!this.sound.allowed) this.stopSound();
        this.emit();
      };
      this.sound.context.onstatechange = update;
      update();
    }
    this.time = 0; // seconds into the sequence
    // At the start and after a seek the clock waits on the first frame until its group is all
    // decoded (pictures come out over a while; the clock would run ahead of them).
    this.holding = true;
    // The first groups' fetches first: their decoding (the worker, the VideoDecoder) goes on
    // while this thread makes the WebGL context and compiles the shaders, which holds it for a
    // while (hundreds of ms under a software renderer). The first group's pictures are given to
    // their VideoDecoder before that (their fetch is short on a fast connection; no longer than
    // 300 ms is waited for).
    this.prefetch(0);
    const first = this.entryOf(0);
    await Promise.race([first ? first.fed : null, new Promise((r) => setTimeout(r, 300))]);
    this.setupScene();
    this.renderer.compile(this.scene, this.camera);
    mark('scene');
    this.state.ready = true;
    this.state.rendition = this.rendition;
    this.state.renditionId = m.renditions[this.rendition].id;
    this.emit();
    this.lastTick = performance.now();
    requestAnimationFrame((t) => this.tick(t));
  }

  /** Starts at the middle rendition until a throughput is measured (or the coarsest). */
  pickStart() {
    if (this.start !== null) return Math.max(0, Math.min(this.manifest.renditions.length - 1, this.start));
    return Math.min(this.manifest.renditions.length - 1, Math.floor(this.manifest.renditions.length / 2));
  }

  setupScene() {
    const m = this.manifest;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(this.container.clientWidth, this.container.clientHeight);
    this.container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x202428);
    const min = new THREE.Vector3(...m.bbox.min);
    const max = new THREE.Vector3(...m.bbox.max);
    const centre = min.clone().add(max).multiplyScalar(0.5);
    const size = max.clone().sub(min);
    const diagonal = size.length();
    this.camera = new THREE.PerspectiveCamera(35, this.container.clientWidth / this.container.clientHeight,
      diagonal / 100, diagonal * 20);
    // y up, as captures are; the camera on +z ('front', glTF's convention), or another side.
    const side = { front: [0, 0, 1], back: [0, 0, -1], left: [-1, 0, 0], right: [1, 0, 0] }[this.view] || [0, 0, 1];
    this.camera.position.set(centre.x + 1.6 * diagonal * side[0], centre.y, centre.z + 1.6 * diagonal * side[2]);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.copy(centre);
    this.controls.update();
    this.texture = new THREE.VideoFrameTexture();
    this.texture.colorSpace = THREE.SRGBColorSpace;
    this.material = new THREE.MeshBasicMaterial({ map: this.texture, side: THREE.DoubleSide });
    this.mesh = new THREE.Mesh(new THREE.BufferGeometry(), this.material);
    this.mesh.frustumCulled = false;
    this.scene.add(this.mesh);
    window.addEventListener('resize', () => {
      this.camera.aspect = this.container.clientWidth / this.container.clientHeight;
      this.camera.updateProjectionMatrix();
      this.renderer.setSize(this.container.clientWidth, this.container.clientHeight);
    });
  }

  /** A promise of the worker's answer to request `id`. */
  answer(id) {
    return new Promise((resolve, reject) => this.pending.set(id, { resolve, reject }));
  }

  /**
   * Hands a group's files to the worker (their buffers handed over): the geometry decoded, the
   * texture block's layout read by the decoder's own code (the pictures' answer comes first).
   * Returns {geometry, texture}: promises of the decoded group and of {block, texture} (null
   * without a texture file).
   */
  decodeGroupFiles(geometry, texture, sound, frames) {
    const id = this.nextId;
    const textureId = id + 1;
    const soundId = id + 2;
    this.nextId += 3;
    const decoded = { geometry: this.answer(id).then((a) => a.group), texture: null, sound: null };
    if (texture) decoded.texture = this.answer(textureId);
    if (sound) decoded.sound = this.answer(soundId);
    this.worker.postMessage({ id, bytes: geometry, textureId, texture, soundId, sound, frames },
      [geometry, texture, sound].filter((b) => b));
    return decoded;
  }

  /**
   * Group g's sound, decoded, to the output; a file missing or damaged is reported and the
   * group plays in silence.
   */
  playSound(g, decoded, url, entry) {
    decoded.catch((e) => { throw new Error(`${url}: ${e.message}`); })
      .then(({ block, sound }) => {
        if (block.firstFrame !== this.manifest.groups[g].first_frame)
          throw new Error(`${url}: the sound of frame ${block.firstFrame}, the group's first is ${this.manifest.groups[g].first_frame}`);
        return decodeSound(block, sound, url);
      })
      .then((sound) => { if (!entry.released && this.sound) this.sound.add(g, sound); })
      .catch((e) => {
        if (entry.released) return;
        this.state.sound.errors += 1;
        this.error(`${e.message} (its group plays in silence)`);
      });
  }

  /**
   * Group g: geometry and pictures, downloaded once, at the rendition chosen when its turn
   * to download comes (the throughput measured on the groups before it).
   */
  fetchGroup(g) {
    if (this.groups.has(g)) return this.groups.get(g);
    const m = this.manifest;
    const group = m.groups[g];
    const url = (u) => new URL(u, this.manifestUrl).href;
    // `value` is there once the geometry is decoded; `pictures` fill as they are decoded (a
    // frame is shown once its picture is there too).
    const entry = { rendition: null, group: g, value: null, error: null, pictures: null,
      abort: new AbortController() };
    // `fed` settles once the pictures are with their VideoDecoder, or the download failed.
    let fed;
    entry.fed = new Promise((resolve) => { fed = resolve; });
    let what = `group ${g}`;
    const download = this.downloads.then(() => {
      if (entry.released) return null;
      entry.rendition = this.rendition;
      const seg = m.renditions[entry.rendition].segments[g];
      what = `rendition ${m.renditions[entry.rendition].id}, group ${g}`;
      entry.pictures = seg.texture ? [] : null;
      // The sound with the group's files: a failure is the sound's alone (reported, silence).
      const sound = this.sound ? fetchBytes(url(m.sound.segments[g].url), entry.abort.signal)
        .catch((e) => ({ failed: e })) : null;
      return Promise.all([fetchBytes(url(seg.geometry.url), entry.abort.signal),
        seg.texture ? fetchBytes(url(seg.texture.url), entry.abort.signal) : null, sound]);
    });
    this.downloads = download.catch(() => {});
    entry.promise = download.then(async (files) => {
      if (!files) return null; // released before its turn
      const rendition = m.renditions[entry.rendition];
      const seg = rendition.segments[g];
      const [geometryFile, textureFile, soundResult] = files;
      const soundFile = soundResult && !soundResult.failed ? soundResult : null;
      const timed = [geometryFile, textureFile, soundFile].filter((f) => f);
      const bytes = timed.reduce((n, f) => n + f.buffer.byteLength, 0);
      const seconds = (Math.max(...timed.map((f) => f.end)) - Math.min(...timed.map((f) => f.start))) / 1000;
      this.measure(bytes, seconds, group.duration_s);
      const decoded = this.decodeGroupFiles(geometryFile.buffer, textureFile ? textureFile.buffer : null,
        soundFile ? soundFile.buffer : null, group.frames);
      const soundUrl = this.sound ? m.sound.segments[g].url : null;
      if (soundResult && soundResult.failed && !entry.released) {
        this.state.sound.errors += 1;
        this.error(`${soundUrl}: ${soundResult.failed.message} (its group plays in silence)`);
      }
      if (decoded.sound) this.playSound(g, decoded.sound, soundUrl, entry);
      const geometry = decoded.geometry.then((geo) => {
        if (geo.frames !== group.frames) throw new Error(`${seg.geometry.url}: ${geo.frames} frames, the manifest says ${group.frames}`);
        mark('first-geometry');
        entry.value = { geometry: geo, pictures: entry.pictures };
      });
      if (textureFile) {
        const pictures = decoded.texture.catch((e) => {
          throw new Error(`${seg.texture.url}: ${e.message}`);
        }).then(({ block, texture }) => {
          const packets = block.packets.map(([offset, size]) => new Uint8Array(texture, offset, size));
          return decodePictures({ width: block.width, height: block.height, packets },
            rendition.texture.webcodecs_codec, m.fps, group.first_frame, seg.texture.url, entry, fed);
        });
        await Promise.all([geometry, pictures]);
      } else {
        await geometry;
      }
      entry.complete = true;
      return entry.value;
    }).catch((e) => {
      entry.error = e;
      if (entry.pictures) for (const f of entry.pictures.splice(0)) f.close();
      if (!entry.released) this.error(`${what}: ${e.message}`);
      throw e;
    }).finally(fed);
    entry.promise.catch(() => {});
    this.groups.set(g, entry);
    return entry;
  }

  /**
   * Throughput from one group's download (`bytes` in `seconds`); the rendition for the groups
   * after it: down a step when the group downloaded slower than it plays, up while a finer
   * rendition's peak fits in the smoothed throughput with headroom.
   */
  measure(bytes, seconds, duration) {
    const bps = (8 * bytes) / Math.max(seconds, 1e-3);
    this.throughput = this.throughput === null ? bps : 0.6 * this.throughput + 0.4 * bps;
    this.state.throughputBps = Math.round(this.throughput);
    if (!this.auto) return;
    const rs = this.manifest.renditions;
    let next = this.rendition;
    if (seconds > duration && next < rs.length - 1) {
      next += 1;
    } else {
      while (next > 0 && rs[next - 1].bandwidth_bps * 1.3 < this.throughput) next -= 1;
    }
    if (next !== this.rendition) {
      this.rendition = next;
      this.state.switches += 1;
    }
  }

  /** The groups from the one holding group g0 to `ahead` groups on (round the end when looping). */
  windowFrom(g0) {
    const n = this.manifest.groups.length;
    const out = [];
    for (let k = 0; k < Math.min(this.ahead, n); k += 1) {
      if (g0 + k >= n && !this.loop) break;
      out.push((g0 + k) % n);
    }
    return out;
  }

  /** Fetches the groups of the window from the one holding `frame`; drops every other group. */
  prefetch(frame) {
    const m = this.manifest;
    const wanted = this.windowFrom(this.groupOf[Math.min(frame, m.frames - 1)]);
    // A group already fetched (at whichever rendition) is kept.
    for (const g of wanted) this.fetchGroup(g);
    for (const e of [...this.groups.values()]) if (!wanted.includes(e.group)) this.release(e);
  }

  /** Drops a group: its decoder stopped, its pictures (they hold memory) closed. */
  release(e) {
    e.released = true;
    e.abort.abort(); // a download still going (the next group's waits for it)
    if (e.videoDecoder && e.videoDecoder.state !== 'closed') e.videoDecoder.close();
    if (e.pictures) for (const f of e.pictures.splice(0)) f.close();
    if (this.sound) this.sound.remove(e.group);
    this.groups.delete(e.group);
  }

  /** The ready entry holding group g, at whichever rendition it was fetched. */
  entryOf(g) {
    return this.groups.get(g) ?? null;
  }

  play() {
    // At the end (loop off): from the start again.
    if (this.atEnd) this.seek(0);
    this.atEnd = false;
    this.state.playing = true;
    this.lastTick = performance.now();
    this.emit();
  }
  pause() {
    this.state.playing = false;
    this.stopSound();
    // Stay on the frame on screen (the clock may already have moved past it).
    if (this.state.frameShown >= 0) this.time = this.state.frameShown / this.fps;
    this.emit();
  }

  /** Jumps to the start of the group holding `frame`. */
  seek(frame) {
    const m = this.manifest;
    const g = this.groupOf[Math.max(0, Math.min(frame, m.frames - 1))];
    this.time = m.groups[g].start_s;
    this.state.frame = -1;
    this.atEnd = false;
    this.seeking = true; // the wait for the group sought is not a stall
    this.holding = true;
    this.stopSound();
    this.prefetch(m.groups[g].first_frame);
    this.emit();
  }

  /** The sound's volume (0..1) and mute. */
  get muted() { return this.state.sound.muted; }
  set muted(v) { this.state.sound.muted = !!v; this.applyVolume(); }
  get volume() { return this.state.sound.volume; }
  set volume(v) { this.state.sound.volume = Math.max(0, Math.min(1, Number(v))); this.applyVolume(); }
  applyVolume() {
    if (this.sound) this.sound.setVolume(this.state.sound.volume, this.state.sound.muted);
    this.emit();
  }

  /**
   * Lets the sound play where the browser waits for a user's gesture (call it from one: a
   * click, a key); the clock goes over to the sound's.
   */
  unlockSound() {
    if (!this.sound || this.sound.allowed) return Promise.resolve();
    return this.sound.unlock().then(() => {
      this.state.sound.blocked = !this.sound.allowed;
      this.emit();
    });
  }

  /** Stops the sound (pause, stall, seek): the picture's time stands until it starts again. */
  stopSound() {
    if (this.sound && this.sound.running) this.sound.stop();
    this.state.sound.running = false;
  }

  setRendition(choice) {
    this.auto = choice === 'auto';
    if (!this.auto) this.rendition = Number(choice);
  }

  tick(now) {
    requestAnimationFrame((t) => this.tick(t));
    const m = this.manifest;
    const dt = Math.min((now - this.lastTick) / 1000, 0.25);
    this.lastTick = now;
    // While the sound plays, the frame wanted is the one it is at now (not at the last tick: a
    // slow renderer's ticks come far apart).
    if (this.sound && this.sound.running) this.time = Math.max(this.time, this.sound.now());
    const wanted = Math.min(Math.floor(this.time * this.fps + 1e-6), m.frames - 1);
    const g = this.groupOf[wanted];
    // The window moves on with the clock (whichever clock moved it into this group).
    if (g !== this.windowGroup) {
      this.windowGroup = g;
      this.prefetch(wanted);
    }
    const entry = this.entryOf(g);
    if (!entry) this.prefetch(wanted);
    if (entry && entry.error) {
      // A group that cannot be played: skipped, playback goes on with the next one (a last
      // group that fails without loop is the end).
      if (g + 1 < m.groups.length || this.loop) {
        this.release(entry);
        this.stopSound(); // the sound starts again at the next group, with the picture
        this.time = g + 1 < m.groups.length ? m.groups[g + 1].start_s : 0;
      } else if (this.state.playing) {
        this.state.playing = false;
        this.atEnd = true;
        this.emit();
      }
      return;
    }
    const k = entry && entry.value ? wanted - m.groups[g].first_frame : -1;
    const pictureMissing = entry && entry.value && entry.value.pictures && !entry.value.pictures[k];
    if (!entry || !entry.value || pictureMissing) {
      // A stall pauses the sound, to go on from the start of the frame that is not there yet
      // (not from where the clock had got to: its first sound would be lost).
      if (this.sound && this.sound.running) this.time = Math.min(this.time, wanted / this.fps);
      this.stopSound();
      if (!this.state.buffering) {
        this.state.buffering = true;
        // A stall: playing, after a first frame, not waiting for a group sought.
        this.stallStart = this.state.playing && this.state.frameShown >= 0 && !this.seeking ? now : null;
        if (this.stallStart !== null) this.state.stalls += 1;
      }
      this.emit();
      return;
    }
    if (this.state.buffering) {
      this.state.buffering = false;
      if (this.stallStart !== null && this.stallStart !== undefined) {
        const ms = now - this.stallStart;
        this.state.stallMs += ms;
        this.state.longestStallMs = Math.max(this.state.longestStallMs, ms);
        this.state.stallLog.push({ frame: wanted, ms: Math.round(ms) });
        if (this.state.stallLog.length > 50) this.state.stallLog.shift();
      }
      this.stallStart = null;
    }
    this.seeking = false;
    if (wanted !== this.state.frame) this.show(wanted, entry);
    this.renderer.render(this.scene, this.camera);
    // On screen once drawn: from the page's navigation start (performance's time origin).
    if (this.state.firstFrameMs === null) {
      this.state.firstFrameMs = performance.now();
      mark('first-frame');
    }
    if (this.holding && entry.complete) this.holding = false;
    if (this.state.playing && !this.holding) {
      const before = wanted;
      if (this.sound && this.sound.allowed) {
        this.sound.loopDuration = this.loop ? m.frames / this.fps : 0;
        // The sound's clock leads: started at the picture's time, then followed (never back).
        if (!this.sound.running) {
          this.sound.start(this.time);
          this.state.sound.running = true;
        }
        this.time = Math.max(this.time, this.sound.now());
      } else {
        this.time = this.step ? (wanted + 1) / this.fps : this.time + dt;
      }
      const after = Math.floor(this.time * this.fps + 1e-6);
      // Frames the clock passed over unshown (none past the end; without loop the last
      // frame is shown next).
      const passed = Math.min(after, this.loop ? m.frames : m.frames - 1) - before - 1;
      if (passed > 0) this.state.droppedFrames += passed;
      if (after >= m.frames) {
        if (this.loop) {
          const duration = m.frames / this.fps;
          this.time = Math.max(0, this.time - duration);
          if (this.sound && this.sound.running) this.sound.wrap(duration);
        } else if (before === m.frames - 1) {
          this.stopSound();
          this.state.playing = false; // the last frame was shown: the end
          this.atEnd = true;
          this.emit();
        } else {
          this.time = (m.frames - 1) / this.fps; // the last frame is the next shown
        }
      }
      if (this.groupOf[Math.min(after, m.frames - 1)] !== g) this.prefetch(Math.min(after, m.frames - 1));
    }
  }

  show(frame, entry) {
    const m = this.manifest;
    const group = m.groups[entry.group];
    const k = frame - group.first_frame;
    const geo = entry.value.geometry;
    if (this.shownEntry !== entry) {
      const geometry = new THREE.BufferGeometry();
      geometry.setIndex(new THREE.BufferAttribute(geo.indices, 1));
      const position = new THREE.BufferAttribute(new Float32Array(geo.renderVertices * 3), 3);
      position.setUsage(THREE.DynamicDrawUsage);
      geometry.setAttribute('position', position);
      if (geo.uvs.length) geometry.setAttribute('uv', new THREE.BufferAttribute(geo.uvs, 2));
      this.mesh.geometry.dispose();
      this.mesh.geometry = geometry;
      this.shownEntry = entry;
      this.state.rendition = entry.rendition;
      this.state.renditionId = m.renditions[entry.rendition].id;
    }
    const n = geo.renderVertices * 3;
    const position = this.mesh.geometry.getAttribute('position');
    position.array.set(geo.positions.subarray(k * n, (k + 1) * n));
    position.needsUpdate = true;
    // The texture frame is the picture's own (its timestamp), so a picture out of step with
    // the positions shows.
    let textureFrame = -1;
    if (entry.value.pictures) {
      const picture = entry.value.pictures[k];
      this.texture.setFrame(picture);
      textureFrame = Math.round((picture.timestamp * this.fps) / 1e6);
    }
    this.state.frame = frame;
    this.state.frameShown = frame;
    this.state.geometryFrame = group.first_frame + k;
    this.state.textureFrame = textureFrame;
    // With the sound leading, the time it was at (and its context's) when the frame was shown.
    const heard = this.sound && this.sound.running ? this.sound.now() : null;
    this.state.soundTime = heard;
    this.history.push({ frame, geometryFrame: this.state.geometryFrame, textureFrame, rendition: entry.rendition,
      soundTime: heard, contextTime: heard === null ? null : this.sound.context.currentTime });
    if (this.history.length > 2000) this.history.shift();
    this.emit();
  }
}
