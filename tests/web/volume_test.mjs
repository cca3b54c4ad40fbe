// The three.js module (web/dist/tempomesh-three.mjs) in hosts of its own, in headless Chromium
// (Debian's, driven by playwright-core), against `tempomesh serve` on a free loopback port, both
// started and stopped here. The hosts are examples/web/ (their own renderer, camera, animation
// loop; no player page code):
//   1. the module's size, gzipped, with its worker and WebAssembly (<= 120 KB);
//   2. two different packages (the sample, and the sample at another motion, rate and size)
//      play together: on every frame shown geometry frame = texture frame, for both; seeking
//      one leaves the other's frame and clock untouched; switching one's rendition leaves the
//      other's alone; they share one pool of workers and one network estimate;
//   3. nothing leaks: 20 create/play/dispose cycles and 10 loops of one volume bring the open
//      VideoFrames back to 0 and the JS heap back within 10 % of its baseline;
//   4. four volumes at once in real time: their decoding time per shown frame, all four
//      together, under the frame period;
//   5. the first frame from the call that loads it, with the host's renderer made; the module
//      from another origin (a CDN), its worker and WebAssembly beside it there;
//   6. the page and the module open on the performer's front (the sample's is +Z; Liam's -Z
//      where the data is there): a screenshot against renderings from its known front and back;
//   7. the WebXR example loads, and asks for an immersive session when its buttons are clicked.
// Skips (exit 77, with the reason) when Chromium, the npm packages or the built module are missing.
//   node volume_test.mjs TEMPOMESH_CLI [--figures FILE.json]
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { gzipSync } from 'node:zlib';
import { chromiumArgs, chromiumPath, startServe } from './serve.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const cli = process.argv[2];
const figuresAt = process.argv.indexOf('--figures');
const figuresFile = figuresAt > 0 ? process.argv[figuresAt + 1] : null;
const skip = (why) => { console.log(`skipped: ${why}`); process.exit(77); };
if (!existsSync(chromiumPath)) skip(`no Chromium at ${chromiumPath} (apt-get install chromium)`);
if (!existsSync(join(root, 'node_modules/playwright-core'))) skip('npm packages missing (npm ci)');
const dist = join(root, 'web/dist');
if (!existsSync(join(dist, 'tempomesh-three.mjs'))) skip('the module is not built (scripts/build_web.sh)');
const { chromium } = await import('playwright-core');
const { PNG } = await import('pngjs');
const pixelmatch = (await import('pixelmatch')).default;

let failures = 0;
const check = (ok, what) => { if (!ok) { console.error(`FAIL: ${what}`); failures += 1; } else console.log(`ok: ${what}`); };
const figures = {};

const work = mkdtempSync(join(tmpdir(), 'tempomesh-volume-'));
let server = null;
let browser = null;
process.on('exit', () => {
  if (server) server.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
});
const run = (command, args) => {
  const r = spawnSync(command, args, { encoding: 'utf8', timeout: 300000 });
  if (r.status !== 0) throw new Error(`${command} ${args.join(' ')}: ${r.stderr}`);
  return r.stdout;
};

// 1. The module's size: what a host downloads besides three.js.
{
  const files = ['tempomesh-three.mjs', 'worker.js', 'tempomesh_decoder.mjs', 'tempomesh_decoder.wasm'];
  const bytes = files.map((f) => gzipSync(readFileSync(join(dist, f)), { level: 9 }).length);
  const total = bytes.reduce((a, b) => a + b, 0);
  figures.gzip_bytes = Object.fromEntries(files.map((f, i) => [f, bytes[i]]));
  check(total <= 120 * 1024, `the module, its worker and WebAssembly: ${(total / 1024).toFixed(1)} KB gzipped (<= 120)`);
  // It imports three.js by its bare name and nothing else from outside.
  const text = readFileSync(join(dist, 'tempomesh-three.mjs'), 'utf8');
  const imports = [...text.matchAll(/\bimport\s*(?:[^'"()]*?from\s*)?["']([^"']+)["']/g)].map((m) => m[1]);
  check(imports.length > 0 && imports.every((i) => i === 'three'), `it imports only 'three' (${[...new Set(imports)].join(', ')})`);
  const pkg = JSON.parse(readFileSync(join(root, 'web/package.json'), 'utf8'));
  check(pkg.peerDependencies && pkg.peerDependencies.three && pkg.exports['.'].import === './dist/tempomesh-three.mjs'
    && pkg.types === './dist/tempomesh-three.d.ts' && existsSync(join(dist, 'tempomesh-three.d.ts')),
  'web/package.json: exports, types, three.js as a peer');
}

// Two packages of different motions, rates and sizes (groups of 15 and 10 frames, two renditions).
const packages = join(work, 'site');
mkdirSync(packages);
const ladder = '1:2.5e-4:256:1500,0.5:7.5e-4:128:250';
const schedule = ['--no-key-topology', '--max-error', '1e9', '--max-error-share', '1', '--ladder', ladder, '-q', '-y'];
run(cli, ['sample', '--frames', '60', '--faces', '6000', '--frame-textures', '--texture-size', '256', '--no-sound',
  '-o', join(work, 'sa'), '-y', '-q']);
run(cli, ['package', join(work, 'sa/frames'), '-o', join(packages, 'a'), '--key-interval', '15', ...schedule]);
run(cli, ['sample', '--frames', '50', '--faces', '4000', '--fps', '25', '--motion', '1.6', '--frame-textures',
  '--texture-size', '256', '--no-sound', '-o', join(work, 'sb'), '-y', '-q']);
run(cli, ['package', join(work, 'sb/frames'), '-o', join(packages, 'b'), '--fps', '25', '--key-interval', '10', ...schedule]);
const manifestA = JSON.parse(readFileSync(join(packages, 'a/manifest.json'), 'utf8'));
const manifestB = JSON.parse(readFileSync(join(packages, 'b/manifest.json'), 'utf8'));
// Liam's first 10 frames with their textures, where the data is (his front: -Z).
const liamData = process.env.TEMPOMESH_DATA || join(root, '../shared/data');
const liam = join(liamData, 'liam_volumetric_uvol');
let haveLiam = false;
if (existsSync(join(liam, 'geometry_draco')) && existsSync(join(liam, 'texture_ktx2-fps30-1k_baseColor_default'))) {
  const k = join(liam, 'texture_ktx2-fps30-1k_baseColor_default');
  run('node', [join(root, 'tools/ktx2png/ktx2png.mjs'), join(k, '00000.ktx2'), join(k, '00001.ktx2'), '-o', join(work, 'liam_png')]);
  mkdirSync(join(work, 'liam'));
  for (let f = 0; f < 10; f += 1) {
    const name = `${String(f).padStart(5, '0')}.drc`;
    symlinkSync(join(liam, 'geometry_draco', name), join(work, 'liam', name));
  }
  run(cli, ['package', join(work, 'liam'), '--uv-from-top', '--textures', join(work, 'liam_png'),
    '--fps', '25', '--key-interval', '10', '--no-key-topology', '--max-error', '1e9', '--max-error-share', '1',
    '--ladder', '1:5e-4:512:3000', '-o', join(packages, 'liam'), '-q', '-y']);
  haveLiam = true;
} else {
  console.log(`(Liam's check skipped: no data at ${liam})`);
}

let base;
({ server, base } = await startServe(cli, [packages, '--player', root]));
const host = (query) => `${base}examples/web/host.html?a=/a/manifest.json&b=/b/manifest.json&${query}`;

// Counts the VideoFrames the page's decoders put out and has not closed (the page's own count,
// not the module's), and lets the test force a garbage collection.
const countFrames = () => {
  const live = new Set();
  const close = VideoFrame.prototype.close;
  VideoFrame.prototype.close = function closeCounted() { live.delete(this); return close.call(this); };
  const Decoder = window.VideoDecoder;
  window.VideoDecoder = class extends Decoder {
    constructor(init) { super({ ...init, output: (f) => { live.add(f); init.output(f); } }); }
  };
  window.openVideoFrames = () => live.size;
};

const waitFor = (page, fn, arg, ms = 60000) => page.waitForFunction(fn, arg, { timeout: ms, polling: 50 });

try {
  browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: chromiumArgs });
  const newPage = async (viewport = { width: 640, height: 480 }) => {
    const page = await browser.newPage({ viewport });
    page.errors = [];
    page.on('pageerror', (e) => page.errors.push(e.message));
    page.on('console', (m) => { if (m.type() === 'error') page.errors.push(m.text()); });
    await page.addInitScript(countFrames);
    return page;
  };

  // 2. Two packages in one host scene.
  {
    const page = await newPage();
    await page.goto(host('step=1&rendition=0'));
    await waitFor(page, () => window.host && window.host.ready && window.host.frames.length > 60);
    const noPlayer = await page.evaluate(() => typeof window.tempomesh === 'undefined');
    check(noPlayer, 'the host page has no player page code (window.tempomesh undefined)');
    // B paused: seeking A leaves B's frame and clock as they were.
    const before = await page.evaluate(() => {
      const [, b] = window.host.volumes;
      b.pause();
      return { frame: b.frame, time: b.currentTime };
    });
    const target = manifestA.groups[3].first_frame + 4; // a group outside the window fetched
    const seek = await page.evaluate(async (frame) => {
      const [a, b] = window.host.volumes;
      const t0 = performance.now();
      a.seek(frame / 30 + 1e-4);
      const seen = [];
      while (a.frame !== frame && performance.now() - t0 < 10000) {
        seen.push({ frame: b.frame, time: b.currentTime });
        await new Promise((r) => requestAnimationFrame(r));
      }
      seen.push({ frame: b.frame, time: b.currentTime });
      return { ms: performance.now() - t0, reached: a.frame, seen };
    }, target);
    check(seek.reached === target, `A sought to frame ${target} shows it (${seek.reached}, ${seek.ms.toFixed(0)} ms)`);
    check(seek.seen.every((s) => s.frame === before.frame && s.time === before.time),
      `B's frame and clock untouched meanwhile (frame ${before.frame}, ${before.time.toFixed(3)} s, ${seek.seen.length} host frames)`);
    // Both playing; A switched to rendition 1, B stays on 0.
    const switched = await page.evaluate(async () => {
      const [a, b] = window.host.volumes;
      b.play();
      const from = window.host.frames.length;
      a.rendition = 1;
      const t0 = performance.now();
      while (a.rendition !== 1 && performance.now() - t0 < 15000) await new Promise((r) => requestAnimationFrame(r));
      for (let k = 0; k < 40; k += 1) await new Promise((r) => requestAnimationFrame(r));
      return { a: a.rendition, log: window.host.frames.slice(from) };
    });
    check(switched.a === 1, `A switched to rendition 1 (${switched.a})`);
    check(switched.log.length > 0 && switched.log.every((f) => f[1].rendition === 0), 'B stayed on rendition 0 all along');
    const log = await page.evaluate(() => window.host.frames);
    const histories = await page.evaluate(() => window.host.volumes.map((v) => v.history));
    for (const [k, name, m] of [[0, 'A', manifestA], [1, 'B', manifestB]]) {
      const shown = histories[k];
      check(shown.length > 40 && shown.every((h) => h.geometryFrame === h.frame && h.textureFrame === h.frame),
        `${name}: geometry frame = texture frame on every one of ${shown.length} frames shown (${m.frames} frames at ${m.fps} fps)`);
      check(log.every((f) => f[k].frame === f[k].textureFrame), `${name}: so on every host frame drawn (${log.length})`);
    }
    // B runs its own clock: played on while A waited (step: one frame per host frame).
    // (After its first frame, shown at load, and the seek to its start a quarter in.)
    const bFrames = histories[1].slice(1).map((h) => h.frame);
    check(bFrames.length > 40 && bFrames.every((f, i) => i === 0 || f === (bFrames[i - 1] + 1) % manifestB.frames),
      `B shows its frames one after the other, round its loop (${bFrames.length} from frame ${bFrames[0]})`);
    // The front: each volume turns its performer's to +Z, the host's camera side.
    const fronts = await page.evaluate(() => window.host.volumes.map((v) => {
      const [x, y, z] = v.front;
      const d = new window.host.THREE.Vector3(x, y, z).normalize().applyEuler(v.content.rotation);
      return [d.x, d.z];
    }));
    check(fronts.every(([x, z]) => Math.abs(x) < 1e-6 && z > 0.999999), `both fronts turned to +Z (${JSON.stringify(fronts)})`);
    check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
    await page.close();
  }

  // 2b. Two volumes share one pool of workers and one network estimate.
  {
    const page = await newPage({ width: 320, height: 240 });
    await page.goto(host('n=2&b=/a/manifest.json&shadows=0'));
    await waitFor(page, () => window.host && window.host.ready && window.host.frames.length > 20);
    const shared = await page.evaluate(async () => (await import('tempomesh-three')).sharedState());
    check(shared.users === 2 && shared.streams === 2 && shared.workers >= 1 && shared.throughputBps > 0,
      `two volumes share one pool (${shared.workers} worker(s)) and one estimate (${shared.streams} streams, ${(shared.throughputBps / 1e6).toFixed(1)} Mbit/s)`);
    check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
    await page.close();
  }

  // 3. Nothing leaks: 20 create/play/dispose cycles, then 10 loops of one volume.
  {
    const page = await newPage({ width: 320, height: 240 });
    const cdp = await page.context().newCDPSession(page);
    // The JS heap's objects, from a heap snapshot after a collection: all but compiled code
    // (V8 compiles more as the page runs; it settles), DevTools' copies of the responses (the
    // test's instrumentation) and the browser's performance timeline (bounded buffers).
    const heap = async () => {
      for (let k = 0; k < 3; k += 1) await cdp.send('HeapProfiler.collectGarbage');
      const chunks = [];
      const add = (c) => chunks.push(c.chunk);
      cdp.on('HeapProfiler.addHeapSnapshotChunk', add);
      await cdp.send('HeapProfiler.takeHeapSnapshot', { reportProgress: false });
      cdp.off('HeapProfiler.addHeapSnapshotChunk', add);
      const snap = JSON.parse(chunks.join(''));
      const fields = snap.snapshot.meta.node_fields;
      const types = snap.snapshot.meta.node_types[0];
      const [type, name, size] = ['type', 'name', 'self_size'].map((f) => fields.indexOf(f));
      let objects = 0;
      let all = 0;
      for (let i = 0; i < snap.nodes.length; i += fields.length) {
        const bytes = snap.nodes[i + size];
        all += bytes;
        const n = snap.strings[snap.nodes[i + name]];
        if (types[snap.nodes[i + type]] === 'code' || n.startsWith('blink::NetworkResourcesData')
          || /^Performance\w*Timing$|^blink::ScriptTimingInfo$/.test(n)) continue;
        objects += bytes;
      }
      return { objects, all };
    };
    await page.goto(host('n=1&step=1&rendition=0'));
    await waitFor(page, () => window.host && window.host.ready && window.host.frames.length > 10);
    // The page's own volume out, and its log of frames stopped. The cycles and loops run in
    // the page (one script each, compiled once); a first run of each warms what stays (three's
    // programs, the module, the scripts).
    await page.evaluate(() => {
      window.host.log = false;
      window.host.frames.length = 0;
      window.host.volumes.pop().dispose();
      const frame = () => new Promise((r) => requestAnimationFrame(r));
      const make = async (url, loop) => {
        const { TempomeshVolume } = await import('tempomesh-three');
        const v = new TempomeshVolume(url, { step: true, rendition: 0, loop });
        window.host.scene.add(v);
        window.host.volumes.push(v); // the host's loop drives it
        await v.load();
        v.play();
        return v;
      };
      const drop = (v) => {
        window.host.volumes.splice(window.host.volumes.indexOf(v), 1);
        v.dispose();
        return v.parent === null;
      };
      window.cycles = async (n) => {
        let detached = true;
        for (let k = 0; k < n; k += 1) {
          const v = await make(k % 2 ? '/a/manifest.json' : '/b/manifest.json', true);
          while (v.frame < 20) await frame();
          detached = drop(v) && detached;
        }
        return detached;
      };
      window.loops = async (n) => {
        const v = await make('/b/manifest.json', true);
        const open = [];
        let loops = 0;
        while (v.state.loops < n) {
          await frame();
          if (v.state.loops !== loops) { loops = v.state.loops; open.push(window.openVideoFrames()); }
        }
        const out = { open, frames: v.manifest.frames, group: v.manifest.groups[0].frames, ahead: v.ahead };
        drop(v);
        return out;
      };
    });
    const settle = () => page.evaluate(() => new Promise((r) => setTimeout(r, 300)));
    await page.evaluate(() => window.cycles(1));
    await page.evaluate(() => window.loops(1));
    await settle();
    const baseline = await heap();
    const frames0 = await page.evaluate(() => window.openVideoFrames());
    const detached = await page.evaluate(() => window.cycles(20));
    await settle();
    const afterCycles = await heap();
    const framesCycles = await page.evaluate(() => window.openVideoFrames());
    const shared = await page.evaluate(async () => (await import('tempomesh-three')).sharedState());
    check(frames0 === 0 && framesCycles === 0, `20 cycles: open VideoFrames ${framesCycles} (0; ${frames0} before)`);
    check(detached && shared === null, 'each volume left the scene, and the last took the workers with it');
    const mb = (h) => `${(h.objects / 1e6).toFixed(2)} MB (${(h.all / 1e6).toFixed(2)} with code and buffers)`;
    const cycleShare = afterCycles.objects / baseline.objects - 1;
    check(Math.abs(cycleShare) <= 0.10, `20 cycles: JS heap ${mb(baseline)} -> ${mb(afterCycles)}: ${(100 * cycleShare).toFixed(1)} % (within 10 %)`);
    // 10 loops of one volume (step: every frame shown): open frames bounded by its window, 0 after.
    const loops = await page.evaluate(() => window.loops(10));
    await settle();
    const afterLoops = await heap();
    const framesLoops = await page.evaluate(() => window.openVideoFrames());
    const bound = (loops.ahead + 1) * loops.group; // its window, and the group on screen
    check(loops.open.length === 10 && loops.open.every((n) => n <= bound),
      `10 loops: open VideoFrames at each loop's end ${loops.open.join(',')} (<= the ${bound} of its window)`);
    check(framesLoops === 0, `10 loops, disposed: open VideoFrames ${framesLoops} (0)`);
    const loopShare = afterLoops.objects / baseline.objects - 1;
    check(Math.abs(loopShare) <= 0.10, `10 loops: JS heap ${mb(baseline)} -> ${mb(afterLoops)}: ${(100 * loopShare).toFixed(1)} % (within 10 %)`);
    figures.heap = { baseline, after_20_cycles: afterCycles, after_10_loops: afterLoops };
    check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
    await page.close();
  }

  // 4. Four volumes decoding at once, in real time (a small view: the software renderer shares
  // the two cores).
  {
    const page = await newPage({ width: 320, height: 240 });
    await page.goto(host('n=4&rendition=0&shadows=0'));
    await waitFor(page, () => window.host && window.host.ready);
    const t0 = await page.evaluate(() => performance.now());
    await page.evaluate(() => new Promise((r) => setTimeout(r, 6000)));
    const s = await page.evaluate(() => window.host.volumes.map((v) => ({
      fps: v.manifest.fps, shown: v.state.shownFrames, decoded: v.state.decodedFrames, decodeMs: v.state.decodeMs,
      pictureMs: v.state.pictureMs, dropped: v.state.droppedFrames, stalls: v.state.stalls, spans: v.state.decodeSpans,
    })));
    const t1 = await page.evaluate(() => performance.now());
    // How busy the decoders were: the time within [t0, t1] in which any of the four volumes
    // was decoding (geometry in a worker, pictures in a VideoDecoder; wall time, so a busy
    // machine's waits count), per frame period. Under the period, all four keep up.
    const spans = s.flatMap((v) => v.spans).map(([a, b]) => [Math.max(a, t0), Math.min(b, t1)])
      .filter(([a, b]) => b > a).sort((x, y) => x[0] - y[0]);
    let busy = 0;
    let end = -Infinity;
    for (const [a, b] of spans) {
      if (a > end) { busy += b - a; end = b; } else if (b > end) { busy += b - end; end = b; }
    }
    const period = 1000 / Math.max(...s.map((v) => v.fps));
    const perPeriod = (busy / (t1 - t0)) * period;
    // And each volume's own decoding per frame (the sum of its groups' times over their frames).
    const perFrame = s.map((v) => (v.decodeMs + v.pictureMs) / Math.max(1, v.decoded));
    figures.four = { busy_ms_per_period: perPeriod, period_ms: period, per_volume_ms_per_frame: perFrame,
      volumes: s.map(({ spans: _, ...v }) => v) };
    check(s.every((v) => v.shown > 30 && v.stalls === 0), `four volumes played without a stall (${s.map((v) => v.shown).join(', ')} frames shown in 6 s)`);
    check(perPeriod < period, `four volumes: the decoders busy ${perPeriod.toFixed(1)} ms of every ${period.toFixed(1)} ms frame period, all four together (each alone ${perFrame.map((x) => x.toFixed(1)).join(', ')} ms a frame)`);
    console.log(`  dropped ${s.map((v) => v.dropped).join(', ')}, stalls ${s.map((v) => v.stalls).join(', ')}`);
    check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
    await page.close();
  }

  // 5. The first frame from load() to drawn, the host's renderer made and its scene drawn: a
  // first volume (the page's pool of workers starting) and another (a package not seen).
  {
    const page = await newPage();
    await page.goto(host('n=0'));
    await waitFor(page, () => window.host && window.host.ready && window.host.frames.length > 10);
    const first = (url) => page.evaluate(async (u) => {
      const { TempomeshVolume } = await import('tempomesh-three');
      const t0 = performance.now();
      const v = new TempomeshVolume(u, { rendition: 0 });
      window.host.scene.add(v);
      window.host.volumes.push(v);
      await v.load();
      await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))); // drawn
      return performance.now() - t0;
    }, url);
    const cold = await first('/b/manifest.json');
    const warm = await first('/a/manifest.json');
    figures.first_frame_ms = { first_volume: cold, another_volume: warm };
    // Drawn, and not waiting on anything that hangs; how fast is the benchmark's to say
    // (bench/web_playback.mjs --module, docs/BENCHMARKS.md: the 0.8 s target), not a timed test's
    // on a machine the other tests share (833 ms once in a full CI run, 416 ms alone).
    check(cold <= 10000, `first frame ${cold.toFixed(0)} ms after load() of the page's first volume, drawn`);
    check(warm <= 10000, `first frame of another volume ${warm.toFixed(0)} ms after its load(), drawn`);
    check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
    await page.close();
  }

  // 5b. From another origin (a CDN): the module imported from a second server's URL (with
  // CORS), its worker and WebAssembly found beside it there (the worker started through a
  // same-origin blob), three.js the host's through its import map.
  {
    const { server: cdn, base: cdnBase } = await startServe(cli, [root, '--no-player', '--cors']);
    try {
      const page = await newPage();
      await page.goto(host('n=0'));
      await waitFor(page, () => window.host && window.host.ready);
      const r = await page.evaluate(async (from) => {
        const mod = await import(`${from}web/dist/tempomesh-three.mjs`);
        const v = new mod.TempomeshVolume('/a/manifest.json', { rendition: 0 });
        window.host.scene.add(v);
        window.host.volumes.push(v);
        await v.load();
        const fetched = performance.getEntriesByType('resource').map((e) => e.name).filter((n) => n.startsWith(from));
        return { frame: v.frame, isObject3D: v instanceof window.host.THREE.Object3D, fetched };
      }, cdnBase);
      const names = r.fetched.map((n) => n.slice(cdnBase.length));
      check(r.frame === 0 && r.isObject3D, `the module from another origin plays in the host's scene (frame ${r.frame}, one three.js)`);
      // (The .wasm is fetched inside the worker, beside its decoder module: not in the page's timeline.)
      check(['web/dist/worker.js', 'web/dist/tempomesh_decoder.mjs'].every((f) => names.includes(f)),
        `its worker and decoder came from there too (${names.join(', ')})`);
      check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
      await page.close();
    } finally {
      cdn.kill('SIGTERM');
    }
  }

  // 6. The page opens on the performer's front: its first frame against renderings of the stream
  // from its known front and back (the stream's own axes, `face=0`).
  const shot = async (pkg, query) => {
    const page = await newPage({ width: 400, height: 400 });
    await page.goto(`${base}web/index.html?manifest=/${pkg}/manifest.json&autoplay=0&rendition=0&sound=0&${query}`);
    await waitFor(page, () => window.tempomesh && window.tempomesh.state.frameShown === 0);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const png = PNG.sync.read(await page.locator('#view canvas').screenshot());
    await page.close();
    return png;
  };
  const differ = (a, b) => pixelmatch(a.data, b.data, null, a.width, a.height, { threshold: 0.1 }) / (a.width * a.height);
  const faces = [['a', 'the sample', 'front']];
  if (haveLiam) faces.push(['liam', 'Liam', 'back']);
  for (const [pkg, name, truth] of faces) {
    const opened = await shot(pkg, '');
    const front = await shot(pkg, `face=0&view=${truth}`);
    const back = await shot(pkg, `face=0&view=${truth === 'front' ? 'back' : 'front'}`);
    const dFront = differ(opened, front);
    const dBack = differ(opened, back);
    figures[`facing_${pkg}`] = { against_front: dFront, against_back: dBack };
    check(dFront < 0.5 * dBack, `${name} opens on its front: ${(100 * dFront).toFixed(2)} % of pixels differ from its known front, ${(100 * dBack).toFixed(2)} % from its back`);
  }

  // 7. The WebXR example: loads without WebXR (its buttons say so), and with a WebXR stand-in
  // asks for the immersive sessions its buttons name.
  {
    const page = await newPage();
    await page.goto(`${base}examples/web/xr.html?manifest=/a/manifest.json`);
    await waitFor(page, () => window.xrPage && window.xrPage.volume.frame >= 0);
    const text = await page.evaluate(() => [window.xrPage.buttons.vr.textContent, window.xrPage.buttons.ar.textContent]);
    check(text.every((t) => /NOT|SECURE|AVAILABLE/i.test(t)), `without WebXR the buttons say so (${text.join(' | ')})`);
    check(page.errors.length === 0, `no errors (${page.errors.join('; ')})`);
    await page.close();
    const xr = await newPage();
    await xr.addInitScript(() => {
      window.xrRequests = [];
      const xrStub = new EventTarget();
      xrStub.isSessionSupported = () => Promise.resolve(true);
      xrStub.requestSession = (mode, init) => { window.xrRequests.push({ mode, init }); return new Promise(() => {}); };
      Object.defineProperty(navigator, 'xr', { value: xrStub, configurable: true });
    });
    await xr.goto(`${base}examples/web/xr.html?manifest=/a/manifest.json`);
    await waitFor(xr, () => window.xrPage && window.xrPage.volume.frame >= 0
      && /ENTER VR/i.test(window.xrPage.buttons.vr.textContent) && /START AR/i.test(window.xrPage.buttons.ar.textContent));
    await xr.evaluate(() => { window.xrPage.buttons.vr.click(); window.xrPage.buttons.ar.click(); });
    const requests = await xr.evaluate(() => window.xrRequests);
    const modes = requests.map((r) => r.mode);
    check(modes.includes('immersive-vr') && modes.includes('immersive-ar'), `the buttons request ${modes.join(', ')}`);
    check(requests.every((r) => JSON.stringify(r.init).includes('local-floor')), 'on the floor (local-floor)');
    check(xr.errors.length === 0, `no errors (${xr.errors.join('; ')})`);
    await xr.close();
  }
} finally {
  if (browser) await browser.close();
}
if (figuresFile) writeFileSync(figuresFile, JSON.stringify(figures, null, 1));
console.log(JSON.stringify(figures));
if (failures) {
  console.error(`${failures} check(s) failed`);
  process.exit(1);
}
console.log('all checks passed');
process.exit(0); // the server's pipe would hold the event loop open
