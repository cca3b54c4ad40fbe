// The player's sound in headless Chromium (Debian's, by playwright-core), against `tempomesh
// serve` on a free loopback port, both started and stopped here. The sample's sound clicks at
// known frames (each foot strike: `tempomesh sample`'s sample.json), the truth for sync:
//   1. played through at real time, then after three seeks, after a forced rendition switch and
//      round a loop:
//      at every frame shown, the frame is floor(t x fps) within one frame, t the sound's clock;
//      each click, found in what the AudioContext renders (an AudioWorklet tap), lands on its
//      frame within one frame, and the next frame shown is its frame within one;
//   2. a stall (a group's geometry held back by the network) pauses the sound, and the picture and
//      the sound go on in step after it; pause and play keep step;
//   3. a missing sound file is reported and its group plays in silence, the picture going on;
//   4. without a user's gesture (Chromium's own autoplay rule) the picture plays on the page's
//      clock and the mute button offers the sound; a click gives it;
//   5. `decode --webm`: the texture track and the sound as one WebM that Chromium's own <video>
//      plays to its end, every frame and the sound decoded.
// Skips (exit 77, with the reason) when Chromium, the npm packages or the built player are missing.
//   node sound_sync_test.mjs TEMPOMESH_CLI [PACKAGE_DIR]   (a package of your own: Liam's, say)
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromiumArgs, chromiumPath, startServe } from './serve.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const cli = process.argv[2];
const own = process.argv[3] || null;
const skip = (why) => { console.log(`skipped: ${why}`); process.exit(77); };
if (!existsSync(chromiumPath)) skip(`no Chromium at ${chromiumPath} (apt-get install chromium)`);
if (!existsSync(join(root, 'node_modules/playwright-core'))) skip('npm packages missing (npm ci)');
if (!existsSync(join(root, 'web/dist/main.js'))) skip('the player is not built (scripts/build_web.sh)');
const { chromium } = await import('playwright-core');

let failures = 0;
const check = (ok, what) => { if (!ok) { console.error(`FAIL: ${what}`); failures += 1; } else console.log(`ok: ${what}`); };

const work = mkdtempSync(join(tmpdir(), 'tempomesh-sound-'));
let server = null;
let browser = null;
process.on('exit', () => {
  if (server) server.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
});
const run = (args) => {
  const r = spawnSync(cli, args, { encoding: 'utf8', timeout: 300000 });
  if (r.status !== 0) throw new Error(`tempomesh ${args.join(' ')}: ${r.stderr}`);
};

// The sample with its sound: 150 frames (5 s at 30 fps, clicks at frames 15, 45, 75, 105, 135),
// groups of 15, two renditions.
let pkg = own;
let clicks = [];
if (!own) {
  run(['sample', '--frames', '150', '--faces', '3000', '--frame-textures', '--texture-size', '128', '-o',
    join(work, 's'), '-y']);
  clicks = JSON.parse(readFileSync(join(work, 's/sample.json'), 'utf8')).sound.click_frames;
  pkg = join(work, 'pkg');
  run(['package', join(work, 's/frames'), '-o', pkg, '--key-interval', '15', '--no-key-topology', '--max-error',
    '1e9', '--max-error-share', '1', '--audio', join(work, 's/audio.wav'),
    '--ladder', '1:2.5e-4:128:400,0.5:7.5e-4:64:100', '-y']);
}
const manifest = JSON.parse(readFileSync(join(pkg, 'manifest.json'), 'utf8'));
if (!manifest.sound) throw new Error(`${pkg}: no sound track`);
let base;
({ server, base } = await startServe(cli, [pkg, '--player', join(root, 'web')]));

/** Installs, on the player's output, a tap that records where clicks start (context seconds). */
async function tap(page) {
  await page.evaluate(async () => {
    const out = window.tempomesh.sound;
    const code = `registerProcessor('click-tap', class extends AudioWorkletProcessor {
      constructor() { super(); this.last = -1e9; }
      process(inputs) {
        const x = inputs[0] && inputs[0][0];
        if (x) for (let i = 0; i < x.length; i += 1)
          if (Math.abs(x[i]) > 0.25 && currentFrame + i - this.last > sampleRate / 5) {
            this.last = currentFrame + i;
            this.port.postMessage((currentFrame + i) / sampleRate);
          }
        return true;
      }
    });`;
    await out.context.audioWorklet.addModule(URL.createObjectURL(new Blob([code], { type: 'text/javascript' })));
    const node = new AudioWorkletNode(out.context, 'click-tap');
    const sink = out.context.createGain();
    sink.gain.value = 0;
    out.gain.connect(node).connect(sink).connect(out.context.destination);
    window.clicks = [];
    node.port.onmessage = (e) => window.clicks.push(e.data);
  });
}

/** Plays for `ms` from where the player is; returns the frames shown meanwhile. */
async function playFor(page, ms) {
  const from = await page.evaluate(() => window.tempomesh.history.length);
  await page.evaluate(() => window.tempomesh.play());
  await page.waitForTimeout(ms);
  return page.evaluate((n) => window.tempomesh.history.slice(n), from);
}

/** Plays from where the player is to the last frame (at most 120 s); returns the frames shown. */
async function playToEnd(page) {
  const from = await page.evaluate(() => window.tempomesh.history.length);
  await page.evaluate(() => window.tempomesh.play());
  await page.waitForFunction(() => window.tempomesh.state.frameShown >= window.tempomesh.manifest.frames - 1, null,
    { timeout: 120000 });
  await page.waitForTimeout(300);
  return page.evaluate((n) => window.tempomesh.history.slice(n), from);
}

/** Every shown frame against the sound's clock: the largest gap, in frames. */
function worstLag(history, fps) {
  let worst = 0;
  for (const h of history) if (h.soundTime !== null) worst = Math.max(worst, Math.abs(h.frame - Math.floor(h.soundTime * fps)));
  return worst;
}

/**
 * Each click (context seconds) as the sequence's time, by the history's clock, and the first
 * frame shown once it is heard (the picture on screen next).
 */
function clickFrames(history, times, latency, fps) {
  const out = [];
  for (const c of times) {
    let h = null;
    for (const x of history) if (x.contextTime !== null && x.contextTime <= c + latency) h = x;
    const next = history.find((x) => x.contextTime !== null && x.contextTime >= c + latency);
    if (!h || !next) continue;
    const t = h.soundTime + (c + latency - h.contextTime);
    out.push({ frame: Math.floor(t * fps + 1e-9), shown: next.frame });
  }
  return out;
}

try {
  browser = await chromium.launch({ executablePath: chromiumPath, headless: true,
    args: [...chromiumArgs, '--autoplay-policy=no-user-gesture-required'] });
  const fps = manifest.fps;
  // 1. Sync over a whole play, three seeks and a forced rendition switch.
  {
    const page = await browser.newPage({ viewport: { width: 480, height: 360 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`${base}?autoplay=0&loop=0`);
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown === 0 &&
      !window.tempomesh.state.sound.blocked, null, { timeout: 60000 });
    check(await page.evaluate(() => window.tempomesh.state.sound.present), 'the player has the sound track');
    await tap(page);
    const whole = await playToEnd(page);
    const latency = await page.evaluate(() => window.tempomesh.sound.latency());
    const heard = whole.filter((h) => h.soundTime !== null);
    check(whole.length > 0 && heard.length >= 0.9 * whole.length && whole[whole.length - 1].frame >= manifest.frames - 2,
      `a whole play to the end on the sound's clock: ${heard.length} of the ${whole.length} frames shown (of ${manifest.frames}; a slow renderer drops some), ${(await page.evaluate(() => window.tempomesh.state.stalls))} stalls`);
    check(worstLag(whole, fps) <= 1, `every frame shown is floor(t x ${fps}) within one frame (worst ${worstLag(whole, fps)})`);
    const times = await page.evaluate(() => window.clicks.splice(0));
    if (clicks.length) {
      const found = clickFrames(whole, times, latency, fps);
      check(found.length === clicks.length, `${found.length} clicks heard, ${clicks.length} made`);
      const off = found.map((f, i) => Math.max(Math.abs(f.frame - clicks[i]), Math.abs(f.shown - clicks[i])));
      check(off.length > 0 && off.every((d) => d <= 1),
        `each click on its frame within one (frames ${clicks.join(',')}: heard at ${found.map((f) => f.frame).join(',')}, shown ${found.map((f) => f.shown).join(',')})`);
    }
    // Three seeks, each played a while; then a forced switch to the coarser rendition.
    const parts = [];
    for (const target of [Math.floor(0.4 * manifest.frames), Math.floor(0.1 * manifest.frames), Math.floor(0.7 * manifest.frames)]) {
      await page.evaluate((f) => { window.tempomesh.pause(); window.tempomesh.seek(f); }, target);
      parts.push(...await playFor(page, 1200));
    }
    await page.evaluate(() => { window.tempomesh.seek(0); window.tempomesh.setRendition(String(window.tempomesh.manifest.renditions.length - 1)); });
    const switched = await playToEnd(page);
    parts.push(...switched);
    check(worstLag(parts, fps) <= 1, `after three seeks and a switch, every frame within one of the sound's (worst ${worstLag(parts, fps)})`);
    check(switched.some((h) => h.rendition === manifest.renditions.length - 1), 'the switch took effect');
    const after = await page.evaluate(() => window.clicks.splice(0));
    if (clicks.length) {
      const found = clickFrames(switched, after, latency, fps);
      check(found.length === clicks.length && found.every((f, i) => Math.abs(f.frame - clicks[i]) <= 1 && Math.abs(f.shown - clicks[i]) <= 1),
        `after the switch the clicks still land on their frames (${found.map((f) => f.shown).join(',')})`);
    }
    const s = await page.evaluate(() => window.tempomesh.state);
    check(s.errors.length === 0 && errors.length === 0, `no errors (${[...s.errors, ...errors].join('; ')})`);
    // A loop: from the last group round to the start, in step across the end.
    await page.evaluate(() => { const p = window.tempomesh; p.pause(); p.loop = true; p.seek(p.manifest.frames - 1); });
    const looped = await playFor(page, 1000 * manifest.groups[manifest.groups.length - 1].duration_s + 1500);
    const wrapped = looped.findIndex((h, i) => i > 0 && h.frame < looped[i - 1].frame);
    check(wrapped > 0 && worstLag(looped.slice(wrapped), fps) <= 1 && worstLag(looped.slice(0, wrapped), fps) <= 1,
      `a loop goes round in step (frame ${wrapped > 0 ? looped[wrapped - 1].frame : '?'} to ${wrapped > 0 ? looped[wrapped].frame : '?'}, worst ${worstLag(looped, fps)})`);
    await page.evaluate(() => { window.tempomesh.loop = false; });
    // Pause keeps the sound's time; play goes on from it.
    await page.evaluate(() => { window.tempomesh.seek(0); });
    await playFor(page, 800);
    const paused = await page.evaluate(async () => {
      const p = window.tempomesh;
      p.pause();
      const at = p.state.frameShown;
      await new Promise((r) => setTimeout(r, 500));
      return { at, now: p.state.frameShown, running: p.sound.running };
    });
    check(paused.at === paused.now && !paused.running, `a pause stops the sound and holds frame ${paused.at}`);
    const resumed = await playFor(page, 600);
    check(resumed.length > 0 && resumed[0].frame >= paused.at && resumed[0].frame <= paused.at + 2 && worstLag(resumed, fps) <= 1,
      `play resumes from frame ${paused.at} in step (${resumed.length ? resumed[0].frame : 'none'})`);
    await page.close();
  }
  // 2. A stall: group 6's geometry held back 2.5 s by the network; the sound stops while the
  //    picture waits, and both go on in step.
  if (!own) {
    const page = await browser.newPage({ viewport: { width: 320, height: 240 } });
    const held = manifest.renditions[0].segments[6].geometry.url;
    await page.route(`**/${held}`, async (route) => {
      await new Promise((r) => setTimeout(r, 2500));
      await route.continue();
    });
    await page.goto(`${base}?loop=0&rendition=0`);
    const g6 = manifest.groups[6].first_frame;
    await page.waitForFunction((f) => window.tempomesh && window.tempomesh.state.frameShown === f - 1 &&
      window.tempomesh.state.buffering, g6, { timeout: 60000 });
    const during = await page.evaluate(() => ({ running: window.tempomesh.state.sound.running,
      playing: window.tempomesh.sound.running }));
    await page.waitForFunction(() => window.tempomesh.state.frameShown >= window.tempomesh.manifest.frames - 1, null,
      { timeout: 60000 });
    const s = await page.evaluate(() => window.tempomesh.state);
    const history = await page.evaluate(() => window.tempomesh.history);
    const after = history.filter((h) => h.frame >= g6);
    check(!during.running && !during.playing && s.stalls >= 1,
      `a stall at frame ${g6} stops the sound (${s.stalls} stalls, ${Math.round(s.longestStallMs)} ms)`);
    check(after.length > 0 && worstLag(after, fps) <= 1, `after the stall, every frame within one of the sound's (worst ${worstLag(after, fps)})`);
    await page.close();
  }
  // 3. A missing sound file: reported, its group silent, the picture on to the end.
  if (!own) {
    rmSync(join(pkg, manifest.sound.segments[3].url));
    const page = await browser.newPage({ viewport: { width: 320, height: 240 } });
    await page.goto(`${base}?loop=0`);
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown >= window.tempomesh.manifest.frames - 1,
      null, { timeout: 60000 });
    const s = await page.evaluate(() => window.tempomesh.state);
    check(s.sound.errors >= 1 && s.errors.some((e) => /00003\.tma/.test(e) && /silence/.test(e)),
      `the missing sound is reported (${s.errors.join(' | ')})`);
    const history = await page.evaluate(() => window.tempomesh.history);
    const g3 = manifest.groups[3];
    check(history.some((h) => h.frame >= g3.first_frame && h.frame < g3.first_frame + g3.frames),
      'its group\'s frames are shown');
    await page.close();
  }
  // 4. Chromium's autoplay rule: no sound before a gesture, the picture plays; a click gives sound.
  {
    const strict = await chromium.launch({ executablePath: chromiumPath, headless: true, args: chromiumArgs });
    try {
      const page = await strict.newPage({ viewport: { width: 480, height: 360 } });
      await page.goto(`${base}?loop=1`);
      await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown >= 10, null, { timeout: 60000 });
      const before = await page.evaluate(() => ({ s: window.tempomesh.state.sound, label: document.getElementById('mute').textContent }));
      check(before.s.blocked && !before.s.running && /click/.test(before.label),
        `without a gesture: no sound, the picture plays, the button says "${before.label}"`);
      await page.click('#mute');
      await page.waitForFunction(() => window.tempomesh.state.sound.running, null, { timeout: 10000 });
      const label = await page.evaluate(() => document.getElementById('mute').textContent);
      check(label === '🔊', `after a click the sound plays (button "${label}")`);
      await page.click('#mute');
      check(await page.evaluate(() => window.tempomesh.muted), 'the button mutes');
    } finally {
      await strict.close();
    }
  }
  // 5. The WebM that decode writes, in Chromium's <video>.
  if (!own) {
    // (its group 3's sound file is gone, section 2: --skip-damaged gives silence there)
    run(['decode', pkg, '--rendition', '0', '--no-audio', '--skip-damaged', '-o', join(work, 'dec'), '--webm', join(pkg, 'sample.webm'), '-y']);
    const page = await browser.newPage();
    await page.goto(`${base}manifest.json`);
    const v = await page.evaluate(async () => {
      const video = document.createElement('video');
      video.src = 'sample.webm';
      document.body.appendChild(video);
      const error = await new Promise((r) => { video.onloadedmetadata = () => r(null); video.onerror = () => r(video.error ? video.error.message : 'error'); });
      if (error) return { error };
      const meta = { duration: video.duration, width: video.videoWidth };
      await video.play();
      await new Promise((r) => { video.onended = r; setTimeout(r, 20000); });
      const q = video.getVideoPlaybackQuality();
      return { ...meta, ended: video.ended, frames: q.totalVideoFrames, sound: video.webkitAudioDecodedByteCount };
    });
    const seconds = manifest.frames / fps;
    check(!v.error && Math.abs(v.duration - seconds) < 0.05 && v.ended && v.frames === manifest.frames && v.sound > 0,
      `the WebM plays in <video>: ${v.error || `${v.duration} s (${seconds}), ${v.frames} frames of ${manifest.frames}, ${v.sound} bytes of sound decoded`}`);
    await page.close();
  }
} finally {
  if (browser) await browser.close();
}
if (!failures) console.log('web player sound: all checks passed');
process.exit(failures ? 1 : 0);
