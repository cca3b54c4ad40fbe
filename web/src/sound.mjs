// The player's sound (manifest 1.2, docs/STREAMING.md "Sound"): each group's sound block decoded
// by WebCodecs' AudioDecoder (Opus, a fresh decoder per group, its `skip` samples dropped, as
// the native decoder does: audio/opus.h) into an AudioBuffer, and played through one
// AudioContext whose clock the picture follows. Sound plays while the picture plays: a pause, a
// stall or a seek stops it, and play resumes it from the picture's time.

/**
 * Decodes a group's sound block (`block`: its layout as the worker read it, `bytes`: the
 * block's buffer) into {start (seconds into the sequence), samples, channels: [Float32Array]}.
 * Throws an Error naming `what` on a packet the decoder refuses or too few samples.
 */
export async function decodeSound(block, bytes, what) {
  let failure = null;
  const parts = [];
  const decoder = new AudioDecoder({
    output: (data) => {
      try {
        const planes = [];
        for (let c = 0; c < block.channels; c += 1) {
          const plane = new Float32Array(data.numberOfFrames);
          data.copyTo(plane, { planeIndex: c, format: 'f32-planar' });
          planes.push(plane);
        }
        parts.push(planes);
      } catch (e) {
        failure = failure || e;
      } finally {
        data.close();
      }
    },
    error: (e) => { failure = failure || e; },
  });
  decoder.configure({ codec: 'opus', sampleRate: block.rate, numberOfChannels: block.channels });
  block.packets.forEach(([offset, size], k) => {
    decoder.decode(new EncodedAudioChunk({
      type: 'key', timestamp: Math.round((k * 20000)), data: new Uint8Array(bytes, offset, size),
    }));
  });
  try {
    await decoder.flush();
  } catch (e) {
    failure = failure || e;
  }
  if (decoder.state !== 'closed') decoder.close();
  if (failure) throw new Error(`${what}: ${failure.message}`);
  const total = parts.reduce((n, p) => n + p[0].length, 0);
  if (total < block.skip + block.samples)
    throw new Error(`${what}: its packets decode to ${total} samples, ${block.skip + block.samples} needed`);
  // The samples after `skip`, `samples` of them, per channel.
  const channels = [];
  for (let c = 0; c < block.channels; c += 1) {
    const out = new Float32Array(block.samples);
    let at = -block.skip;
    for (const p of parts) {
      const from = Math.max(0, -at);
      const to = Math.min(p[c].length, block.samples - at);
      if (to > from) out.set(p[c].subarray(from, to), at + from);
      at += p[c].length;
    }
    channels.push(out);
  }
  return { start: block.firstSample / block.rate, samples: block.samples, rate: block.rate, channels };
}

/**
 * The sound's output and clock: one AudioContext at the track's rate, a gain for volume and
 * mute, the groups' buffers scheduled at their times. `anchor` is the context time at which the
 * sequence's time 0 is rendered (while running); what is heard is the sequence's time of the
 * context's less its output latency.
 */
export class SoundOutput {
  /**
   * @param {number} rate the track's sample rate
   * @param {AudioContext} [context] one to share (several volumes: the page's, at `rate`); else
   *   one of its own, closed with it
   */
  constructor(rate, context = null) {
    this.owned = !context;
    this.context = context || new AudioContext({ sampleRate: rate, latencyHint: 'playback' });
    this.gain = this.context.createGain();
    this.gain.connect(this.context.destination);
    this.running = false; // scheduled and playing in step with the picture
    this.anchor = 0;
    this.sources = new Map(); // group -> AudioBufferSourceNode
    this.buffers = new Map(); // group -> {buffer, start}
    this.volume = 1;
    this.muted = false;
    // With a loop: the sequence's length, so that its first groups are scheduled for the next
    // time round before the end comes (no gap at the seam); 0 without.
    this.loopDuration = 0;
  }

  /** Seconds from a sample's render to its being heard: the context's and the output's. */
  latency() {
    return (this.context.baseLatency || 0) + (this.context.outputLatency || 0);
  }

  /** Whether the browser lets the context run (its autoplay rule: a user's gesture first). */
  get allowed() { return this.context.state === 'running'; }

  /** Resumes the context (call from a user's gesture); resolves once it runs. */
  unlock() { return this.context.resume(); }

  setVolume(volume, muted) {
    this.volume = volume;
    this.muted = muted;
    this.gain.gain.value = muted ? 0 : volume;
  }

  /** The sequence's time now: what is heard (the output's latency taken off). */
  now() {
    return this.context.currentTime - this.latency() - this.anchor;
  }

  /** Keeps group `g`'s sound (null: none, silence) for when it is due. */
  add(g, sound) {
    if (!sound) return;
    const buffer = this.context.createBuffer(sound.channels.length, sound.samples, sound.rate);
    sound.channels.forEach((data, c) => buffer.copyToChannel(data, c));
    this.buffers.set(g, { buffer, start: sound.start });
    if (this.running) this.schedule(g);
  }

  /** Drops group `g`'s sound (released). */
  remove(g) {
    this.unschedule(g);
    this.buffers.delete(g);
  }

  /**
   * Plays from sequence time `time` on: every group's sound held scheduled at its time, the
   * first sample rendered 20 ms from now (heard the output's latency after that: `now()` says
   * what is heard, so the picture waits for it).
   */
  start(time) {
    this.stop();
    this.anchor = this.context.currentTime - time + 0.02;
    this.running = true;
    for (const g of this.buffers.keys()) this.schedule(g);
  }

  /** Stops every sound (pause, stall, seek); the clock is the picture's until `start`. */
  stop() {
    this.running = false;
    for (const g of [...this.sources.keys()]) this.unschedule(g);
  }

  /**
   * Moves the clock on by a loop's `duration` (the sequence starts again). What was scheduled
   * for the next time round (`loopDuration`) plays on; the end's sound finishes.
   */
  wrap(duration) {
    this.anchor += duration;
    for (const g of this.buffers.keys()) this.schedule(g);
  }

  schedule(g) {
    const b = this.buffers.get(g);
    if (!b || this.sources.has(g)) return;
    let when = this.anchor + b.start;
    // Over this time round: with a loop, due the next time round.
    if (this.context.currentTime - when >= b.buffer.duration && this.loopDuration > 0) when += this.loopDuration;
    const late = this.context.currentTime - when;
    if (late >= b.buffer.duration) return; // already over
    const source = this.context.createBufferSource();
    source.buffer = b.buffer;
    source.connect(this.gain);
    if (late > 0) source.start(this.context.currentTime, late);
    else source.start(when);
    source.onended = () => { if (this.sources.get(g) === source) this.sources.delete(g); };
    this.sources.set(g, source);
  }

  unschedule(g) {
    const s = this.sources.get(g);
    if (!s) return;
    this.sources.delete(g);
    s.onended = null;
    try { s.stop(); } catch { /* not started */ }
    s.disconnect();
  }

  close() {
    this.stop();
    this.buffers.clear();
    this.gain.disconnect();
    return this.owned ? this.context.close() : Promise.resolve();
  }
}
