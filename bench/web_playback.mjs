// The web player's start-up and real-time playback in headless Chromium
// (Debian's, SwiftShader), against `tempomesh serve PACKAGE` on loopback.
//   first frame: from navigation start to the first frame drawn, on a fresh
//     browser's first page (--fresh N launches) and on new pages of a warm
//     browser (--warm N, each in a new context: no HTTP cache: a first visit)
//     and on pages of one context (--cached N: a visit again, the files from
//     the HTTP cache), with where the time went (the player's performance
//     marks, the files' fetches);
//   --module N: the three.js module's first frame in a host page whose renderer is
//     made and its scene drawn (examples/web/host.html?n=0), from the call that loads a
//     TempomeshVolume to its first frame drawn, each in a new context (no cache; the
//     page's pool of workers starts with the volume);
//   --play R: the whole sequence at rendition R, by the clock (stalls, dropped
//     frames, geometry and texture frames against the frame shown).
//   node bench/web_playback.mjs PACKAGE [--fresh N] [--warm N] [--cached N] [--module N] [--play R]
//                               [--query Q] [--cli TEMPOMESH]
// (--query: more of the page's parameters for the first-frame loads, e.g. start=3)
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { chromiumArgs, chromiumPath, startServe } from '../tests/web/serve.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : fallback;
};
const pkg = args[0];
const fresh = Number(option('--fresh', 3));
const warm = Number(option('--warm', 5));
const cached = Number(option('--cached', 5));
const modules = Number(option('--module', 5));
const play = option('--play', null);
const query = option('--query', '');
const cli = option('--cli', join(root, 'build/apps/tempomesh/tempomesh'));
const launch = () => chromium.launch({ executablePath: chromiumPath, headless: true, args: chromiumArgs });

/** One page load: the first frame's time and its parts, in ms from navigation start. */
async function firstFrame(browser, base, shared = null) {
  const context = shared || await browser.newContext({ viewport: { width: 640, height: 480 } });
  const page = await context.newPage();
  await page.goto(`${base}web/index.html?manifest=/manifest.json&loop=0${query ? `&${query}` : ''}`);
  await page.waitForFunction(() => window.tempomesh && window.tempomesh.state.firstFrameMs !== null, null,
    { timeout: 30000 });
  const r = await page.evaluate(() => {
    const at = {};
    for (const m of performance.getEntriesByType('mark')) at[m.name.replace('tempomesh:', '')] = m.startTime;
    const nav = performance.getEntriesByType('navigation')[0];
    at.html = nav.responseEnd;
    for (const e of performance.getEntriesByType('resource')) {
      const name = e.name.split('/').slice(-2).join('/');
      if (/main\.js$|worker\.js$|\.wasm$|manifest\.json$/.test(name) || /\.tm[vt]$/.test(name))
        at[name] = at[name] ?? e.responseEnd;
    }
    return { ms: window.tempomesh.state.firstFrameMs, at };
  });
  if (shared) await page.close();
  else await context.close();
  return r;
}

const range = (xs) => `${Math.min(...xs).toFixed(0)}–${Math.max(...xs).toFixed(0)} ms (median ${[...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)].toFixed(0)})`;
const parts = (r) => Object.entries(r.at).sort((a, b) => a[1] - b[1]).map(([k, v]) => `${k} ${v.toFixed(0)}`).join(', ');

/** The module in a host page (its renderer made, its scene drawn): load() to the first frame drawn. */
async function moduleFirstFrame(browser, base) {
  const context = await browser.newContext({ viewport: { width: 640, height: 480 } });
  const page = await context.newPage();
  await page.goto(`${base}examples/web/host.html?n=0`);
  await page.waitForFunction(() => window.host && window.host.ready && window.host.frames.length > 10, null,
    { timeout: 30000, polling: 50 });
  const r = await page.evaluate(async (q) => {
    const { TempomeshVolume } = await import('tempomesh-three');
    const t0 = performance.now();
    const options = Object.fromEntries(new URLSearchParams(q));
    if (options.rendition !== undefined) options.rendition = Number(options.rendition);
    const v = new TempomeshVolume('/manifest.json', options);
    window.host.scene.add(v);
    window.host.volumes.push(v);
    await v.load();
    await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))); // drawn
    const at = { drawn: performance.now() - t0, ready: v.state.firstFrameMs - t0 };
    for (const m of performance.getEntriesByType('mark')) at[m.name.replace('tempomesh:', '')] = m.startTime - t0;
    return { ms: at.drawn, at, rendition: v.rendition };
  }, query);
  await context.close();
  return r;
}

// The package at /, the player page and the module's host page behind it (from the checkout).
const { server, base } = await startServe(cli, [pkg, '--player', root]);
try {
  if (fresh > 0) {
    const ms = [];
    for (let i = 0; i < fresh; i += 1) {
      const browser = await launch();
      const r = await firstFrame(browser, base);
      await browser.close();
      ms.push(r.ms);
      console.log(`fresh browser, load ${i + 1}: first frame ${r.ms.toFixed(0)} ms (${parts(r)})`);
    }
    console.log(`first frame, a fresh browser's first page: ${range(ms)}`);
  }
  if (warm > 0) {
    const browser = await launch();
    await firstFrame(browser, base); // the browser's own start-up (GPU process, shader cache) out of the way
    const ms = [];
    for (let i = 0; i < warm; i += 1) {
      const r = await firstFrame(browser, base);
      ms.push(r.ms);
      console.log(`warm browser, load ${i + 1}: first frame ${r.ms.toFixed(0)} ms (${parts(r)})`);
    }
    console.log(`first frame, a new page (new context, no cache) of a running browser: ${range(ms)}`);
    await browser.close();
  }
  if (cached > 0) {
    const browser = await launch();
    const context = await browser.newContext({ viewport: { width: 640, height: 480 } });
    await firstFrame(browser, base, context); // fills the context's HTTP cache
    const ms = [];
    for (let i = 0; i < cached; i += 1) {
      const r = await firstFrame(browser, base, context);
      ms.push(r.ms);
      console.log(`cached, load ${i + 1}: first frame ${r.ms.toFixed(0)} ms (${parts(r)})`);
    }
    console.log(`first frame, a page again (the same context: files from the HTTP cache): ${range(ms)}`);
    await browser.close();
  }
  if (modules > 0) {
    const browser = await launch();
    await moduleFirstFrame(browser, base); // the browser's own start-up out of the way
    const ms = [];
    for (let i = 0; i < modules; i += 1) {
      const r = await moduleFirstFrame(browser, base);
      ms.push(r.ms);
      console.log(`module, load ${i + 1}: first frame drawn ${r.ms.toFixed(0)} ms after load() (rendition ${r.rendition}; ${parts(r)})`);
    }
    console.log(`first frame, the module in a host whose renderer is made: ${range(ms)}`);
    await browser.close();
  }
  if (play !== null) {
    const browser = await launch();
    const page = await browser.newPage({ viewport: { width: 640, height: 480 } });
    await page.goto(`${base}web/index.html?manifest=/manifest.json&rendition=${play}&loop=0`);
    await page.waitForFunction(() => window.tempomesh && window.tempomesh.manifest
      && window.tempomesh.state.frameShown >= window.tempomesh.manifest.frames - 1, null, { timeout: 600000 });
    const s = await page.evaluate(() => window.tempomesh.state);
    const history = await page.evaluate(() => window.tempomesh.history);
    const frames = await page.evaluate(() => window.tempomesh.manifest.frames);
    const unequal = history.filter((h) => h.geometryFrame !== h.frame || h.textureFrame !== h.frame).length;
    console.log(`played ${frames} frames at rendition ${play}: ${history.length} shown, ${s.droppedFrames} dropped by the clock, `
      + `${s.stalls} stalls (longest ${s.longestStallMs.toFixed(0)} ms), ${unequal} shown with another geometry or texture frame, `
      + `${s.errors.length} errors${s.stallLog.length ? ` (stalls at frame:ms ${s.stallLog.map((x) => `${x.frame}:${x.ms}`).join(' ')})` : ''}`);
    await browser.close();
  }
} finally {
  server.kill('SIGTERM');
}
process.exit(0);
