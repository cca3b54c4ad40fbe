// A packaged stream (docs/STREAMING.md) as a three.js object: `TempomeshVolume` is an Object3D
// that a host adds to its own scene and renders with its own renderer, advanced once per host
// frame by `update()`. Geometry is decoded by the WebAssembly decoder in the page's shared
// pool of workers (web/src/pool.mjs), the texture of each group by WebCodecs' VideoDecoder into
// VideoFrames; a frame is shown only when both its geometry and its picture are there, so the
// two never drift. Groups are fetched a few ahead, at a rendition chosen from the volume's share
// of the page's measured throughput and switched at group boundaries. With a sound track
// (manifest 1.2) the sound's clock leads: the frame shown is the one the sound is at.
//
// The volume stands in its own frame: the performer's front (manifest 1.3) along +Z, as three's
// models face, its feet's centre at the origin, in metres (from the package's units), so a host
// places and turns it like any model.
import * as THREE from 'three';
import { acquireShared, fetchBytes, releaseShared, sharedAudioContext } from './pool.mjs';
import { SoundOutput, decodeSound } from './sound.mjs';

/** A performance mark, once per page: where the first frame's time goes (bench/web_playback.mjs). */
const marked = new Set();
function mark(name) {
  if (marked.has(name)) return;
  marked.add(name);
  performance.mark(`tempomesh:${name}`);
}

/** Metres per unit of a package's `units`. */
const kMetres = { mm: 0.001, cm: 0.01, dm: 0.1, m: 1, in: 0.0254, ft: 0.3048 };

/**
 * Decodes one group's pictures with a fresh VideoDecoder into `entry.pictures`, in the order
 * they come out, as each comes out (the first can be shown before the last is decoded);
 * resolves when all are. Each picture's timestamp is its frame's in the sequence (`first`
 * on), so the volume tells which frame a picture is from the picture itself. `fed()` is
 * called once every picture is with the decoder (it decodes off this thread). A group
 * released meanwhile (`entry.released`: its decoder closed) closes what still comes out and
 * resolves quietly.
 */
async function decodePictures(block, codecString, fps, first, what, entry, fed) {
  let failure = null;
  let count = 0;
  const t0 = performance.now();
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
  entry.pictureSpan = [t0, performance.now()];
  if (entry.released) return;
  if (failure || count !== block.packets.length)
    throw new Error(`${what}: ${failure ? failure.message : `${count} of ${block.packets.length} pictures`}`);
}

/**
 * A volumetric video in a three.js scene.
 *
 * Events (three's EventDispatcher): `ready` (the first frame can be shown), `frame` ({frame,
 * textureFrame} each new frame shown), `waiting` (playing, the next frame not there yet),
 * `playing` (playback starts or goes on after a wait), `pause`, `seeking`, `ended` (the last
 * frame shown, without loop), `rendition` ({rendition} the rendition shown changed), `error`
 * ({message}: a group that could not be played; playback goes on with the next).
 */
export class TempomeshVolume extends THREE.Object3D {
  /**
   * @param {string|URL} manifestUrl the package's manifest.json
   * @param {object} [options]
   * @param {boolean} [options.loop=true] start again after the last frame
   * @param {'auto'|number} [options.rendition='auto'] by throughput, or a fixed rendition index
   * @param {boolean} [options.autoplay=false] play once loaded
   * @param {number} [options.ahead=3] groups fetched ahead
   * @param {number} [options.start] under 'auto': the first groups' rendition (default the middle one)
   * @param {boolean} [options.sound=true] play the sound track (where the package has one)
   * @param {boolean} [options.muted=false]
   * @param {number} [options.volume=1] 0..1
   * @param {number} [options.playbackRate=1] speed of the picture's clock (sound plays at 1 only)
   * @param {boolean} [options.face=true] turn the performer's front (manifest `front`) to +Z
   * @param {'floor'|'centre'|'none'} [options.anchor='floor'] where the origin is: the feet's
   *   centre (the bounding box's bottom), its centre, or the stream's own origin
   * @param {'auto'|number} [options.scale='auto'] metres per unit ('auto': from the package's units)
   * @param {boolean} [options.step=false] every frame shown once, one per update (tests, captures)
   * @param {THREE.Material} [options.material] the mesh's material (default: unlit, the texture
   *   as is, both sides); its `map` is set to the volume's texture
   */
  constructor(manifestUrl, options = {}) {
    super();
    this.type = 'TempomeshVolume';
    this.manifestUrl = new URL(manifestUrl, typeof location !== 'undefined' ? location.href : undefined);
    this.ahead = options.ahead ?? 3;
    this.loop = options.loop ?? true;
    this.autoplay = options.autoplay ?? false;
    this.auto = (options.rendition ?? 'auto') === 'auto';
    this.fixedRendition = this.auto ? null : Number(options.rendition);
    this.start = options.start ?? null;
    this.step = options.step ?? false;
    this.face = options.face ?? true;
    this.anchor = options.anchor ?? 'floor';
    this.scaleOption = options.scale ?? 'auto';
    this.playbackRate = options.playbackRate ?? 1;
    this.soundWanted = options.sound ?? true;
    this.earlyManifest = options.manifestResponse ?? null; // the page's early fetch
    this.adoptWorker = options.worker ?? null; // the page's early worker
    this.sound = null;
    this.manifest = null;
    this.state = {
      ready: false, playing: false, buffering: true, frame: -1, frameShown: -1, geometryFrame: -1,
      textureFrame: -1, rendition: null, renditionId: null, droppedFrames: 0, stalls: 0, stallMs: 0,
      longestStallMs: 0, stallLog: [], switches: 0, errors: [], firstFrameMs: null, throughputBps: null,
      // Frames shown; the groups decoded: their frames, and the time their geometry took in the
      // worker and their pictures in the VideoDecoder (ms).
      // decodeSpans: when they were decoding ([start, end] ms of performance.now(), the last 200
      // or more), for a page's measure of how busy its decoders are.
      loops: 0, shownFrames: 0, decodedFrames: 0, decodeMs: 0, pictureMs: 0, decodeSpans: [],
      // present: a sound track plays; blocked: the browser waits for a user's gesture (the
      // clock is the picture's until then); running: sound and picture in step now.
      sound: { present: false, blocked: false, running: false, muted: options.muted ?? false,
        volume: options.volume ?? 1, errors: 0 },
    };
    this.history = []; // the last shown frames: {frame, geometryFrame, textureFrame, rendition}
    this.groups = new Map(); // group -> entry
    this.lastUpdate = null;
    this.disposed = false;
    // The picture and the mesh: one texture (each volume its own: several never share one).
    this.texture = new THREE.VideoFrameTexture();
    this.texture.colorSpace = THREE.SRGBColorSpace;
    this.material = options.material ?? new THREE.MeshBasicMaterial({ side: THREE.DoubleSide });
    this.material.map = this.texture;
    this.mesh = new THREE.Mesh(new THREE.BufferGeometry(), this.material);
    this.mesh.frustumCulled = false; // the bounds change every frame
    this.mesh.name = 'tempomesh-mesh';
    // content: the stream turned and scaled into the volume's frame; mesh: the stream's own.
    this.content = new THREE.Group();
    this.content.add(this.mesh);
    this.add(this.content);
    this.loading = null;
  }

  /** Seconds: the frames over the rate (NaN before `load`). */
  get duration() { return this.manifest ? this.manifest.frames / this.fps : NaN; }
  /** The clock, seconds into the sequence; set it to seek. */
  get currentTime() { return this.manifest ? this.time : 0; }
  set currentTime(t) { this.seek(t); }
  /** The frame shown (-1 before the first). */
  get frame() { return this.state.frameShown; }
  /** The frame the picture shown belongs to (its own timestamp; -1 before the first). */
  get textureFrame() { return this.state.textureFrame; }
  get playing() { return this.state.playing; }
  get paused() { return !this.state.playing; }
  /** The rendition shown (its index), or null before the first frame. */
  get rendition() { return this.state.rendition; }
  /** 'auto' (by the volume's share of the throughput) or a rendition's index. */
  set rendition(choice) { this.setRendition(choice); }
  /** The manifest's renditions: {id, bandwidth_bps, average_bandwidth_bps, texture}. */
  get renditions() { return this.manifest ? this.manifest.renditions : []; }
  /** The performer's front in the stream's coordinates ([0, 0, 1] where the package has none). */
  get front() { return this.manifest && this.manifest.front ? this.manifest.front.direction : [0, 0, 1]; }
  get muted() { return this.state.sound.muted; }
  set muted(v) { this.state.sound.muted = !!v; this.applyVolume(); }
  get volume() { return this.state.sound.volume; }
  set volume(v) { this.state.sound.volume = Math.max(0, Math.min(1, Number(v))); this.applyVolume(); }

  emit(type, extra = {}) { this.dispatchEvent({ type, ...extra }); }

  error(message) {
    console.error(`tempomesh: ${message}`);
    this.state.errors.push(message);
    if (this.state.errors.length > 50) this.state.errors.shift();
    this.emit('error', { message });
  }

  /**
   * Loads the manifest and the first group; resolves once the first frame is shown on the
   * volume's mesh (the host's next render draws it). Rejects (and emits `error`) on a manifest
   * that cannot be read or a first group that cannot be played.
   */
  load() {
    if (!this.loading) this.loading = this.loadNow().catch((e) => {
      if (!this.disposed) this.error(e.message);
      throw e;
    });
    return this.loading;
  }

  async loadNow() {
    this.loadStart = performance.now();
    // The shared pool first: its workers compile the WebAssembly while the manifest comes.
    this.shared = acquireShared(this.adoptWorker);
    const response = await (this.earlyManifest || fetch(this.manifestUrl));
    if (!response.ok) throw new Error(`${this.manifestUrl}: HTTP ${response.status}`);
    const m = await response.json();
    if (m.format !== 'tempomesh-package' || !/^1\./.test(m.version))
      throw new Error(`${this.manifestUrl}: not a tempomesh package of version 1.x`);
    if (this.disposed) throw new Error(`${this.manifestUrl}: disposed while loading`);
    this.manifest = m;
    mark('manifest');
    this.fps = m.fps;
    this.groupOf = new Int32Array(m.frames);
    m.groups.forEach((g, i) => this.groupOf.fill(i, g.first_frame, g.first_frame + g.frames));
    this.rendition_ = this.auto ? this.pickStart() : Math.max(0, Math.min(m.renditions.length - 1, this.fixedRendition));
    this.placeContent();
    if (m.sound && this.soundWanted && !this.step && typeof AudioDecoder !== 'undefined') {
      this.sound = new SoundOutput(m.sound.rate, sharedAudioContext(this.shared, m.sound.rate));
      this.sound.setVolume(this.state.sound.volume, this.state.sound.muted);
      this.state.sound.present = true;
      this.onSoundState = () => {
        this.state.sound.blocked = !this.sound.allowed;
        // Suspended (a background tab, an interruption): the sound's clock stops, so the
        // picture takes its own until an update may start the sound again in step.
        if (!this.sound.allowed) this.stopSound();
      };
      this.sound.context.addEventListener('statechange', this.onSoundState);
      this.onSoundState();
    }
    this.shared.network.streams.add(this);
    this.time = 0; // seconds into the sequence
    // At the start and after a seek the clock waits on the first frame until its group is all
    // decoded (pictures come out over a while; the clock would run ahead of them).
    this.holding = true;
    this.prefetch(0);
    await this.firstFrameReady(0);
    this.state.ready = true;
    this.show(0, this.entryOf(this.groupOf[0]));
    this.state.buffering = false;
    this.emit('ready');
    if (this.autoplay) this.play();
  }

  /** Resolves when frame `frame`'s geometry and picture are there; rejects if its group fails. */
  firstFrameReady(frame) {
    return new Promise((resolve, reject) => {
      const poll = () => {
        if (this.disposed) { reject(new Error(`${this.manifestUrl}: disposed while loading`)); return; }
        const entry = this.entryOf(this.groupOf[frame]);
        if (entry && entry.error) { reject(entry.error); return; }
        if (entry && this.frameAvailable(entry, frame)) { resolve(); return; }
        // Pictures come out of the VideoDecoder's callback: looked for each time one may have.
        setTimeout(poll, 4);
      };
      poll();
    });
  }

  /** Whether `frame` of `entry` can be shown: its geometry decoded and its picture out. */
  frameAvailable(entry, frame) {
    if (!entry || !entry.value) return false;
    const k = frame - this.manifest.groups[entry.group].first_frame;
    return !entry.value.pictures || !!entry.value.pictures[k];
  }

  /** Starts at the middle rendition until a throughput is measured (or the coarsest). */
  pickStart() {
    const n = this.manifest.renditions.length;
    if (this.start !== null) return Math.max(0, Math.min(n - 1, this.start));
    return Math.min(n - 1, Math.floor(n / 2));
  }

  /** The stream into the volume's frame: its front along +Z, the anchor at the origin, metres. */
  placeContent() {
    const m = this.manifest;
    const min = new THREE.Vector3(...m.bbox.min);
    const max = new THREE.Vector3(...m.bbox.max);
    const anchor = min.clone().add(max).multiplyScalar(0.5);
    if (this.anchor === 'floor') anchor.y = min.y;
    if (this.anchor === 'none') anchor.set(0, 0, 0);
    this.mesh.position.copy(anchor).negate();
    const [fx, , fz] = this.front;
    this.content.rotation.set(0, this.face ? -Math.atan2(fx, fz) : 0, 0);
    const s = this.scaleOption === 'auto' ? (kMetres[m.units] ?? 1) : Number(this.scaleOption);
    this.content.scale.setScalar(s);
    this.content.updateMatrixWorld(true);
  }

  /**
   * The volume's bounds over the whole sequence, in its own frame (the manifest's box, turned
   * and scaled as the content is): for a host's camera or layout.
   */
  get boundingBox() {
    const box = new THREE.Box3();
    if (!this.manifest) return box;
    const m = this.manifest;
    box.set(new THREE.Vector3(...m.bbox.min), new THREE.Vector3(...m.bbox.max));
    this.content.updateMatrix();
    this.mesh.updateMatrix();
    return box.applyMatrix4(new THREE.Matrix4().multiplyMatrices(this.content.matrix, this.mesh.matrix));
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
   * to download comes (the throughput measured on the groups before it, this volume's and the
   * page's others').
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
    let fed;
    entry.fed = new Promise((resolve) => { fed = resolve; });
    let what = `group ${g}`;
    const download = this.shared.network.enqueue(() => {
      if (entry.released) return null;
      entry.rendition = this.rendition_;
      const seg = m.renditions[entry.rendition].segments[g];
      what = `rendition ${m.renditions[entry.rendition].id}, group ${g}`;
      entry.pictures = seg.texture ? [] : null;
      // The sound with the group's files: a failure is the sound's alone (reported, silence).
      const sound = this.sound ? fetchBytes(url(m.sound.segments[g].url), entry.abort.signal)
        .catch((e) => ({ failed: e })) : null;
      return Promise.all([fetchBytes(url(seg.geometry.url), entry.abort.signal),
        seg.texture ? fetchBytes(url(seg.texture.url), entry.abort.signal) : null, sound]);
    });
    entry.promise = download.then(async (files) => {
      if (!files || entry.released) return null; // released before or while it came
      const rendition = m.renditions[entry.rendition];
      const seg = rendition.segments[g];
      const [geometryFile, textureFile, soundResult] = files;
      const soundFile = soundResult && !soundResult.failed ? soundResult : null;
      const timed = [geometryFile, textureFile, soundFile].filter((f) => f);
      const bytes = timed.reduce((n, f) => n + f.buffer.byteLength, 0);
      const seconds = (Math.max(...timed.map((f) => f.end)) - Math.min(...timed.map((f) => f.start))) / 1000;
      this.measure(bytes, seconds, group.duration_s);
      const decoded = this.shared.pool.decode(geometryFile.buffer, textureFile ? textureFile.buffer : null,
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
        entry.geometrySpan = [performance.now() - geo.ms, performance.now()];
        entry.value = { geometry: geo, pictures: entry.pictures };
      });
      if (textureFile) {
        const pictures = decoded.texture.catch((e) => {
          throw new Error(`${seg.texture.url}: ${e.message}`);
        }).then(({ block, texture }) => {
          if (entry.released) return null;
          const packets = block.packets.map(([offset, size]) => new Uint8Array(texture, offset, size));
          return decodePictures({ width: block.width, height: block.height, packets },
            rendition.texture.webcodecs_codec, m.fps, group.first_frame, seg.texture.url, entry, fed);
        });
        await Promise.all([geometry, pictures]);
      } else {
        await geometry;
      }
      entry.complete = true;
      // The group's decoding (its geometry in the worker, its pictures in the VideoDecoder).
      const ms = (span) => (span ? span[1] - span[0] : 0);
      this.state.decodeMs += ms(entry.geometrySpan);
      this.state.pictureMs += ms(entry.pictureSpan);
      this.state.decodedFrames += group.frames;
      for (const span of [entry.geometrySpan, entry.pictureSpan]) if (span) this.state.decodeSpans.push(span);
      if (this.state.decodeSpans.length > 400) this.state.decodeSpans.splice(0, 200);
      return entry.value;
    }).catch((e) => {
      entry.error = e;
      if (entry.pictures) for (const f of entry.pictures.splice(0)) f.close();
      if (!entry.released && !this.disposed) this.error(`${what}: ${e.message}`);
      throw e;
    }).finally(fed);
    entry.promise.catch(() => {});
    this.groups.set(g, entry);
    return entry;
  }

  /**
   * Throughput from one group's download (`bytes` in `seconds`), into the page's estimate; the
   * rendition for this volume's groups after it, from its share of the link: down a step when
   * the group took longer than the share of its duration, up while a finer rendition's peak
   * fits in the share with headroom.
   */
  measure(bytes, seconds, duration) {
    const network = this.shared.network;
    const throughput = network.measure(bytes, seconds);
    this.state.throughputBps = Math.round(throughput);
    if (!this.auto) return;
    const share = throughput / network.sharing;
    const rs = this.manifest.renditions;
    let next = this.rendition_;
    if (seconds * network.sharing > duration && next < rs.length - 1) {
      next += 1;
    } else {
      while (next > 0 && rs[next - 1].bandwidth_bps * 1.3 < share) next -= 1;
    }
    if (next !== this.rendition_) {
      this.rendition_ = next;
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
    for (const g of wanted) this.fetchGroup(g); // a group already fetched (at any rendition) is kept
    // The group on screen stays until another's frame is shown (its picture is the texture's).
    for (const e of [...this.groups.values()])
      if (!wanted.includes(e.group) && e !== this.shownEntry) this.release(e);
  }

  /** Drops a group: its download stopped, its decoder closed, its pictures (they hold memory) closed. */
  release(e) {
    e.released = true;
    e.abort.abort();
    if (e.videoDecoder && e.videoDecoder.state !== 'closed') e.videoDecoder.close();
    if (e.pictures) for (const f of e.pictures.splice(0)) f.close();
    if (this.sound) this.sound.remove(e.group);
    this.groups.delete(e.group);
  }

  entryOf(g) {
    return this.groups.get(g) ?? null;
  }

  play() {
    if (!this.manifest) {
      this.autoplay = true; // once loaded
      return;
    }
    if (this.atEnd) this.seek(0); // at the end (loop off): from the start again
    this.atEnd = false;
    const was = this.state.playing;
    this.state.playing = true;
    this.lastUpdate = null;
    if (!was) this.emit('playing');
  }

  pause() {
    this.autoplay = false;
    if (!this.manifest) return;
    const was = this.state.playing;
    this.state.playing = false;
    this.stopSound();
    // Stay on the frame on screen (the clock may already have moved past it).
    if (this.state.frameShown >= 0) this.time = this.state.frameShown / this.fps;
    if (was) this.emit('pause');
  }

  /**
   * Jumps to `seconds` into the sequence (clamped): its group is fetched (if it is not
   * already) and the frame at that time shown once decoded; playing goes on from there.
   */
  seek(seconds) {
    if (!this.manifest) return;
    const m = this.manifest;
    const t = Math.max(0, Math.min(Number(seconds) || 0, (m.frames - 1) / this.fps));
    const frame = Math.min(Math.floor(t * this.fps + 1e-6), m.frames - 1);
    this.time = t;
    this.state.frame = -1;
    this.atEnd = false;
    this.seeking = true; // the wait for the frame sought is not a stall
    this.holding = true;
    this.stopSound();
    this.prefetch(frame);
    this.windowGroup = this.groupOf[frame];
    this.emit('seeking');
  }

  /** Seeks to the first frame of the group holding `frame` (where a seek is quickest). */
  seekToGroupOf(frame) {
    if (!this.manifest) return;
    const m = this.manifest;
    this.seek(m.groups[this.groupOf[Math.max(0, Math.min(frame, m.frames - 1))]].start_s);
  }

  /** 'auto' or a rendition index (from the next group fetched on). */
  setRendition(choice) {
    this.auto = choice === 'auto';
    if (this.auto) return;
    const n = this.manifest ? this.manifest.renditions.length : Infinity;
    this.fixedRendition = Math.max(0, Math.min(n - 1, Number(choice)));
    this.rendition_ = this.fixedRendition;
  }

  applyVolume() {
    if (this.sound) this.sound.setVolume(this.state.sound.volume, this.state.sound.muted);
  }

  /**
   * Lets the sound play where the browser waits for a user's gesture (call it from one: a
   * click, a key); the clock goes over to the sound's.
   */
  unlockSound() {
    if (!this.sound || this.sound.allowed) return Promise.resolve();
    return this.sound.unlock().then(() => { this.state.sound.blocked = !this.sound.allowed; });
  }

  /** Stops the sound (pause, stall, seek): the picture's time stands until it starts again. */
  stopSound() {
    if (this.sound && this.sound.running) this.sound.stop();
    this.state.sound.running = false;
  }

  /**
   * Advances the volume: call once per host frame, before rendering. `time` is the host's
   * clock in seconds (a THREE.Clock's elapsed time, or requestAnimationFrame's time / 1000);
   * the volume moves on by how far it moved since the last call (times `playbackRate`).
   * Without it, the page's clock (performance.now()). While its sound plays, the sound's
   * clock leads instead. Shows the frame due now when it is there.
   */
  update(time) {
    if (!this.manifest || !this.state.ready || this.disposed) return;
    const now = time === undefined ? performance.now() / 1000 : Number(time);
    const dt = this.lastUpdate === null ? 0 : Math.min(Math.max(now - this.lastUpdate, 0), 0.25);
    this.lastUpdate = now;
    const m = this.manifest;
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
      this.skipFailed(entry, g);
      return;
    }
    if (!this.frameAvailable(entry, wanted)) {
      this.wait(wanted);
      return;
    }
    this.resume();
    this.seeking = false;
    if (wanted !== this.state.frame) this.show(wanted, entry);
    if (this.holding && entry.complete) this.holding = false;
    if (this.state.playing && !this.holding) this.advance(wanted, g, dt);
  }

  /** A group that cannot be played: skipped, playback goes on with the next one (a last group without loop is the end). */
  skipFailed(entry, g) {
    const m = this.manifest;
    if (g + 1 < m.groups.length || this.loop) {
      this.release(entry);
      this.stopSound(); // the sound starts again at the next group, with the picture
      this.time = g + 1 < m.groups.length ? m.groups[g + 1].start_s : 0;
    } else if (this.state.playing) {
      this.state.playing = false;
      this.atEnd = true;
      this.emit('ended');
    }
  }

  /** The frame due is not there: a stall (playing, after a first frame, not a seek's wait). */
  wait(wanted) {
    // The sound pauses, to go on from the start of the frame that is not there yet.
    if (this.sound && this.sound.running) this.time = Math.min(this.time, wanted / this.fps);
    this.stopSound();
    if (this.state.buffering) return;
    this.state.buffering = true;
    this.stallStart = this.state.playing && this.state.frameShown >= 0 && !this.seeking ? performance.now() : null;
    if (this.stallStart !== null) this.state.stalls += 1;
    if (this.state.playing) this.emit('waiting');
  }

  resume() {
    if (!this.state.buffering) return;
    this.state.buffering = false;
    if (this.stallStart !== null && this.stallStart !== undefined) {
      const ms = performance.now() - this.stallStart;
      this.state.stallMs += ms;
      this.state.longestStallMs = Math.max(this.state.longestStallMs, ms);
      this.state.stallLog.push({ frame: this.state.frameShown, ms: Math.round(ms) });
      if (this.state.stallLog.length > 50) this.state.stallLog.shift();
      if (this.state.playing) this.emit('playing');
    }
    this.stallStart = null;
  }

  /** The clock moves on from frame `before` (of group g) by `dt` seconds, or by the sound's. */
  advance(before, g, dt) {
    const m = this.manifest;
    if (this.sound && this.sound.allowed && this.playbackRate === 1) {
      this.sound.loopDuration = this.loop ? m.frames / this.fps : 0;
      // The sound's clock leads: started at the picture's time, then followed (never back).
      if (!this.sound.running) {
        this.sound.start(this.time);
        this.state.sound.running = true;
      }
      this.time = Math.max(this.time, this.sound.now());
    } else {
      this.stopSound();
      this.time = this.step ? (before + 1) / this.fps : this.time + dt * this.playbackRate;
    }
    const after = Math.floor(this.time * this.fps + 1e-6);
    // Frames the clock passed over unshown (none past the end; without loop the last is shown next).
    const passed = Math.min(after, this.loop ? m.frames : m.frames - 1) - before - 1;
    if (passed > 0) this.state.droppedFrames += passed;
    if (after >= m.frames) {
      if (this.loop) {
        const duration = m.frames / this.fps;
        this.time = Math.max(0, this.time - duration);
        this.state.loops += 1;
        if (this.sound && this.sound.running) this.sound.wrap(duration);
      } else if (before === m.frames - 1) {
        this.stopSound();
        this.state.playing = false; // the last frame was shown: the end
        this.atEnd = true;
        this.emit('ended');
      } else {
        this.time = (m.frames - 1) / this.fps;
      }
    }
    if (this.groupOf[Math.min(after, m.frames - 1)] !== g) this.prefetch(Math.min(after, m.frames - 1));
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
      const before = this.shownEntry;
      this.shownEntry = entry;
      // The group shown before, out of the window now: released once its picture is off screen.
      if (before && !before.released && this.groups.get(before.group) === before
        && !this.windowFrom(this.windowGroup ?? entry.group).includes(before.group)) this.release(before);
      const changed = this.state.rendition !== entry.rendition;
      this.state.rendition = entry.rendition;
      this.state.renditionId = m.renditions[entry.rendition].id;
      if (changed) this.emit('rendition', { rendition: entry.rendition });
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
    this.state.shownFrames += 1;
    if (this.state.firstFrameMs === null) {
      this.state.firstFrameMs = performance.now();
      this.state.firstFrameSinceLoadMs = this.state.firstFrameMs - this.loadStart;
      mark('first-frame');
    }
    // With the sound leading, the time it was at (and its context's) when the frame was shown.
    const heard = this.sound && this.sound.running ? this.sound.now() : null;
    this.state.soundTime = heard;
    this.history.push({ frame, geometryFrame: this.state.geometryFrame, textureFrame, rendition: entry.rendition,
      soundTime: heard, contextTime: heard === null ? null : this.sound.context.currentTime });
    if (this.history.length > 2000) this.history.shift();
    this.emit('frame', { frame, textureFrame });
  }

  /**
   * Frees everything the volume holds: its downloads, decoders, VideoFrames, sound, GPU
   * geometry and texture; the page's workers when it is the last volume. It leaves its parent.
   */
  dispose() {
    if (this.disposed) return;
    this.disposed = true;
    this.state.playing = false;
    for (const e of [...this.groups.values()]) this.release(e);
    if (this.sound) {
      this.sound.context.removeEventListener('statechange', this.onSoundState);
      this.sound.close();
      this.sound = null;
    }
    this.mesh.geometry.dispose();
    this.texture.dispose();
    this.material.dispose();
    this.removeFromParent();
    if (this.shared) {
      this.shared.network.streams.delete(this);
      releaseShared(this.shared);
      this.shared = null;
    }
    this.emit('dispose');
  }
}
