// The web player in headless Chromium (Debian's, driven by playwright-core; no
// browser download), against `tempomesh serve` on a free loopback port, both
// started and stopped here:
//   1. the sample package plays: 90 frames one after the other, geometry and
//      texture frame equal on every one (step mode: none dropped);
//   2. a seek to a later group shows that group's first frame within 1 s;
//   3. a known frame's screenshot matches the reference image (pixelmatch);
//   4. under a throttled connection (DevTools network emulation) the player
//      steps down from the finest rendition and stalls no longer than a group.
// Skips (exit 77, with the reason) when Chromium, the npm packages or the
// built player are missing.
//   node player_test.mjs TEMPOMESH_CLI [--update-reference]
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromiumArgs, chromiumPath, startServe } from './serve.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const cli = process.argv[2];
const update = process.argv.includes('--update-reference');
const reference = join(root, 'tests/web/reference/sample_frame37.png');
const skip = (why) => { console.log(`skipped: ${why}`); process.exit(77); };
if (!existsSync(chromiumPath)) skip(`no Chromium at ${chromiumPath} (apt-get install chromium)`);
if (!existsSync(join(root, 'node_modules/playwright-core'))) skip('npm packages missing (npm ci)');
if (!existsSync(join(root, 'web/dist/main.js'))) skip('the player is not built (scripts/build_web.sh)');
const { chromium } = await import('playwright-core');
const { PNG } = await import('pngjs');
const pixelmatch = (await import('pixelmatch')).default;

let failures = 0;
const check = (ok, what) => { if (!ok) { console.error(`FAIL: ${what}`); failures += 1; } else console.log(`ok: ${what}`); };

const work = mkdtempSync(join(tmpdir(), 'tempomesh-player-'));
let server = null;
let browser = null;
const cleanup = () => {
  if (server) server.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
};
process.on('exit', cleanup);

const run = (args) => {
  const r = spawnSync(cli, args, { encoding: 'utf8', timeout: 300000 });
  if (r.status !== 0) throw new Error(`tempomesh ${args.join(' ')}: ${r.stderr}`);
};
// The sample: 90 frames, groups of 15, two renditions.
run(['sample', '--frames', '90', '--frame-textures', '--texture-size', '256', '-o', join(work, 's'), '-y']);
run(['package', join(work, 's/frames'), '-o', join(work, 'pkg'), '--key-interval', '15', '--no-key-topology',
  '--max-error', '1e9', '--max-error-share', '1',
  '--ladder', '1:2.5e-4:256:1500,0.5:7.5e-4:128:250', '-y']);
const manifest = JSON.parse(readFileSync(join(work, 'pkg/manifest.json'), 'utf8'));

// The server on a free port.
let base;
({ server, base } = await startServe(cli, [join(work, 'pkg'), '--player', join(root, 'web')]));

try {
  browser = await chromium.launch({ executablePath: chromiumPath, headless: true,
    args: chromiumArgs });
  const state = (page) => page.evaluate(() => window.tempomesh && window.tempomesh.state);

  // 1. Plays 90 frames, geometry and texture in step.
  {
    const page = await browser.newPage({ viewport: { width: 640, height: 480 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`${base}?step=1&loop=0`);
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown >= 89, null,
      { timeout: 60000 });
    const history = await page.evaluate(() => window.tempomesh.history);
    const s = await state(page);
    const frames = history.map((h) => h.frame);
    const consecutive = frames.every((f, i) => i === 0 || f === frames[i - 1] + 1);
    check(frames.length >= 90 && frames[0] === 0 && consecutive, `frames 0..89 shown in order (${frames.length} shown)`);
    check(history.every((h) => h.geometryFrame === h.frame && h.textureFrame === h.frame),
      'the geometry and texture frame equal the frame shown, on every frame');
    check(s.errors.length === 0 && errors.length === 0, `no errors (${[...s.errors, ...errors].join('; ')})`);
    console.log(`first frame ${s.firstFrameMs.toFixed(0)} ms after the page started`);
    await page.close();
  }

  // 2. A seek to a later group shows its first frame within 1 s; 3. its screenshot.
  {
    const page = await browser.newPage({ viewport: { width: 640, height: 480 } });
    await page.goto(`${base}?autoplay=0&rendition=0`);
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown === 0, null,
      { timeout: 30000 });
    // Seeks to `frame` and waits (at most 10 s) for its group's first frame: the time it took.
    const seekTo = (frame) => page.evaluate(async (f) => {
      const p = window.tempomesh;
      const t0 = performance.now();
      p.seek(f);
      const first = p.manifest.groups[p.groupOf[f]].first_frame;
      while (p.state.frameShown !== first && performance.now() - t0 < 10000)
        await new Promise((r) => requestAnimationFrame(r));
      return p.state.frameShown === first ? performance.now() - t0 : Infinity;
    }, frame);
    // A group outside the three fetched ahead at the start (groups 0-2).
    const far = manifest.groups[4].first_frame + 7;
    const ms = await seekTo(far);
    check(ms <= 1000, `a seek to frame ${far} shows its group's first frame (${manifest.groups[4].first_frame}) in ${ms.toFixed(0)} ms (<= 1000)`);
    // The known frame, exactly: seek to its group, then step to it (step mode, one frame at a time).
    const target = manifest.groups[2].first_frame + 7; // frame 37: group 2 starts at 30
    check(await seekTo(target) <= 1000, `back to group 2 by a seek`);
    const reached = await page.evaluate(async (frame) => {
      const p = window.tempomesh;
      const t0 = performance.now();
      p.step = true;
      p.play();
      while (p.state.frameShown < frame && performance.now() - t0 < 10000) await new Promise((r) => requestAnimationFrame(r));
      p.pause();
      return p.state.frameShown;
    }, target);
    check(reached === target, `stepped to frame ${target} (${reached})`);
    const s = await state(page);
    check(s.frameShown === target && s.textureFrame === target, `paused on frame ${target} (${s.frameShown})`);
    const shot = await page.locator('#view canvas').screenshot();
    if (update) {
      writeFileSync(reference, shot);
      console.log(`reference written: ${reference}`);
    } else if (!existsSync(reference)) {
      check(false, `the reference ${reference} exists (write it with --update-reference)`);
    } else {
      const a = PNG.sync.read(shot);
      const b = PNG.sync.read(readFileSync(reference));
      check(a.width === b.width && a.height === b.height, `screenshot size ${a.width}x${a.height}`);
      if (a.width === b.width && a.height === b.height) {
        const diff = new PNG({ width: a.width, height: a.height });
        const n = pixelmatch(a.data, b.data, diff.data, a.width, a.height, { threshold: 0.1 });
        const share = n / (a.width * a.height);
        if (share > 0.01) writeFileSync(join(root, 'build-web-diff.png'), PNG.sync.write(diff));
        check(share <= 0.01, `frame ${target} against the reference: ${(100 * share).toFixed(2)} % of pixels differ (<= 1 %)`);
      }
    }
    await page.close();
  }

  // 4. Throttled: starts at the finest rendition, steps down, keeps playing.
  {
    const page = await browser.newPage({ viewport: { width: 320, height: 240 } });
    const cdp = await page.context().newCDPSession(page);
    const r0 = manifest.renditions[0].average_bandwidth_bps;
    const r1 = manifest.renditions[1].bandwidth_bps;
    const bps = Math.round(Math.max(2 * r1, 0.5 * r0));
    await cdp.send('Network.enable');
    await cdp.send('Network.emulateNetworkConditions',
      { offline: false, latency: 20, downloadThroughput: bps / 8, uploadThroughput: bps / 8 });
    await page.goto(`${base}?start=0&loop=0`);
    const groupMs = 1000 * manifest.groups[0].duration_s;
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown >= window.tempomesh.manifest.frames - 1,
      null, { timeout: 120000 });
    const s = await state(page);
    const history = await page.evaluate(() => window.tempomesh.history);
    check(history.some((h) => h.rendition === 1), `at ${(bps / 1e6).toFixed(2)} Mbit/s (r0 ${(r0 / 1e6).toFixed(2)}) it stepped down to r1`);
    check(s.longestStallMs <= groupMs, `longest stall ${s.longestStallMs.toFixed(0)} ms (<= a group, ${groupMs.toFixed(0)} ms; ${s.stalls} stalls)`);
    await page.close();
  }
  // 5. A damaged geometry segment and a missing texture segment: shown in the page, logged,
  //    their groups skipped, playback on to the end.
  {
    const r1 = manifest.renditions[1].segments;
    const geometry = join(work, 'pkg', r1[2].geometry.url);
    const bytes = readFileSync(geometry);
    bytes[Math.floor(bytes.length / 2)] ^= 0x5a;
    writeFileSync(geometry, bytes);
    rmSync(join(work, 'pkg', r1[4].texture.url));
    const page = await browser.newPage({ viewport: { width: 320, height: 240 } });
    const logged = [];
    page.on('console', (m) => { if (m.type() === 'error') logged.push(m.text()); });
    await page.goto(`${base}?rendition=1&loop=0&step=1`);
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.frameShown >= window.tempomesh.manifest.frames - 1,
      null, { timeout: 60000 });
    const s = await state(page);
    const shown = await page.evaluate(() => document.getElementById('errors').textContent);
    const history = await page.evaluate(() => window.tempomesh.history);
    check(s.errors.some((e) => /group 2/.test(e)) && s.errors.some((e) => /group 4/.test(e) && /404/.test(e)),
      `both damaged groups reported (${s.errors.join(' | ')})`);
    check(/group 2/.test(shown) && /group 4/.test(shown), 'the errors are shown in the page');
    check(logged.some((l) => /group 2/.test(l)), 'and logged on the console');
    const groups = new Set(history.map((h) => manifest.groups.findIndex((g) => h.frame >= g.first_frame && h.frame < g.first_frame + g.frames)));
    check(!groups.has(2) && !groups.has(4) && groups.has(3) && groups.has(5), `playback went on past them (groups shown: ${[...groups].join(',')})`);
    await page.close();
  }
} finally {
  if (browser) await browser.close();
}
if (!failures) console.log('web player: all checks passed');
process.exit(failures ? 1 : 0); // the server's pipe would keep Node waiting
