// Exported glTF in three.js, in headless Chromium (Debian's, driven by
// playwright-core): a sample stream with a texture track is exported in the
// frames layout, the morph layout and with EXT_meshopt_compression; three's
// GLTFLoader reads each, its animation is stepped to every frame, and the
// scene's visible box on each frame must be the decoded OBJ frame's (to the
// quantization step), with exactly one mesh shown per frame, the textures
// loaded and unlit, and pixels covered when rendered. Skips (exit 77, with the
// reason) when Chromium or the npm packages are missing.
//   node glb_test.mjs TEMPOMESH_CLI
import { spawnSync } from 'node:child_process';
import { createServer } from 'node:http';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromiumArgs, chromiumPath } from './serve.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const cli = process.argv[2];
const skip = (why) => { console.log(`skipped: ${why}`); process.exit(77); };
if (!existsSync(chromiumPath)) skip(`no Chromium at ${chromiumPath} (apt-get install chromium)`);
if (!existsSync(join(root, 'node_modules/playwright-core')) || !existsSync(join(root, 'node_modules/esbuild')))
  skip('npm packages missing (npm ci)');
const { chromium } = await import('playwright-core');
const esbuild = await import('esbuild');

let failures = 0;
const check = (ok, what) => { if (!ok) { console.error(`FAIL: ${what}`); failures += 1; } else console.log(`ok: ${what}`); };

const work = mkdtempSync(join(tmpdir(), 'tempomesh-glb-'));
let server = null;
let browser = null;
process.on('exit', () => rmSync(work, { recursive: true, force: true }));

const run = (args) => {
  const r = spawnSync(cli, args, { encoding: 'utf8', timeout: 300000 });
  if (r.status !== 0) throw new Error(`tempomesh ${args.join(' ')}: ${r.stderr}`);
  return r.stdout;
};
// Six frames in two groups of three, with a texture track.
run(['sample', '--frames', '6', '--faces', '3000', '--texture-size', '64', '--frame-textures', '-o', join(work, 's'), '-q']);
run(['encode', '--key-interval', '3', '--no-key-topology', '--max-error', '1e9', '--max-error-share', '1',
  '--texture-bitrate', '300', join(work, 's/frames'), '-o', join(work, 's.tmv'), '-q']);
run(['decode', join(work, 's.tmv'), '-o', join(work, 'obj'), '-q']);
const exports = { frames: [], morph: ['--glb-layout', 'morph'], meshopt: ['--meshopt'] };
// meshoptimizer is optional in the build: without it, that case is left out (said below).
const probe = spawnSync(cli, ['export', '--meshopt', join(work, 's.tmv'), '-o', join(work, 'probe.glb')], { encoding: 'utf8' });
if (probe.status !== 0 && /no meshoptimizer/.test(probe.stderr)) {
  console.log('not checked: --meshopt (this build has no meshoptimizer)');
  delete exports.meshopt;
}
const error = {};
for (const [name, extra] of Object.entries(exports)) {
  const report = JSON.parse(run(['export', '--json', ...extra, join(work, 's.tmv'), '-o', join(work, `${name}.glb`)]));
  error[name] = report.glb[0].max_position_error;
  check(error[name] <= 0.05, `${name}: quantization error ${error[name]} mm (at most sqrt(3)/2 of a 16-bit step of ~1.8 m)`);
}
// Each decoded OBJ frame's box, in mm.
const objBox = (k) => {
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (const line of readFileSync(join(work, `obj/${String(k).padStart(5, '0')}.obj`), 'utf8').split('\n')) {
    if (!line.startsWith('v ')) continue;
    const p = line.slice(2).trim().split(/\s+/).map(Number);
    for (let a = 0; a < 3; a++) { min[a] = Math.min(min[a], p[a]); max[a] = Math.max(max[a], p[a]); }
  }
  return { min, max };
};

// The page: three.js bundled from npm (nothing from a CDN), served from the work folder.
await esbuild.build({ entryPoints: [join(root, 'tests/web/glb/page.mjs')], bundle: true, format: 'esm',
  outfile: join(work, 'page.js'), logLevel: 'warning' });
writeFileSync(join(work, 'index.html'), '<!doctype html><html><body><script type="module" src="page.js"></script></body></html>');
server = createServer((req, res) => {
  const file = join(work, decodeURIComponent(new URL(req.url, 'http://x').pathname));
  if (!file.startsWith(work) || !existsSync(file)) { res.writeHead(404); res.end(); return; }
  const type = file.endsWith('.html') ? 'text/html' : file.endsWith('.js') ? 'text/javascript' : 'model/gltf-binary';
  res.writeHead(200, { 'Content-Type': type });
  res.end(readFileSync(file));
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${server.address().port}/`;

try {
  browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: chromiumArgs });
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(`${base}index.html`);
  await page.waitForFunction(() => window.pageReady === true, null, { timeout: 30000 });
  for (const name of Object.keys(exports)) {
    const r = await page.evaluate(([u, fps]) => window.inspectGlb(u, fps), [`${base}${name}.glb`, 30]);
    check(r.frames.length === 6 && Math.abs(r.duration - 0.2) < 1e-6, `${name}: 6 frames, 0.2 s (${r.frames.length}, ${r.duration})`);
    check(r.frames.every((f) => f.visible === 1), `${name}: one mesh shown on every frame (${r.frames.map((f) => f.visible)})`);
    let worst = 0;
    r.frames.forEach((f, k) => {
      const want = objBox(k);
      for (let a = 0; a < 3; a++)
        worst = Math.max(worst, Math.abs(f.min[a] * 1000 - want.min[a]), Math.abs(f.max[a] * 1000 - want.max[a]));
    });
    // The OBJ rounds to 1/100 of the stream's tolerance (~0.005 mm here); three holds floats.
    check(worst <= error[name] + 0.02, `${name}: every frame's box is the decoded frame's (worst ${worst.toFixed(4)} mm, quantization ${error[name].toFixed(4)} mm)`);
    const expectMeshes = name === 'morph' ? 2 : 6;
    check(r.meshes === expectMeshes && r.morphTargets === (name === 'morph' ? 4 : 0),
      `${name}: ${r.meshes} meshes, ${r.morphTargets} morph targets`);
    check(r.textured === r.meshes && r.unlit, `${name}: every mesh textured (${r.textured}) and unlit (${r.unlit})`);
    check(r.covered > 50, `${name}: rendered, ${r.covered} pixels covered`);
  }
  check(errors.length === 0, `no page errors (${errors.join('; ')})`);
} finally {
  if (browser) await browser.close();
  server.close();
}
if (failures) { console.error(`${failures} checks failed`); process.exit(1); }
console.log('all checks passed');
