// Our WebAssembly decoder against Draco's (three.js' copy of its WASM decoder,
// what DRACOLoader runs) in headless Chromium, on the same frames: a stream and
// the folder of .drc frames it was encoded from (bench/web/decode_bench.html).
// Copies what the page needs into a temporary folder, serves it with
// `tempomesh serve` on a free loopback port, prints the page's result.
//   node bench/web_decode.mjs STREAM.tmv DRC_FOLDER FRAMES [TEMPOMESH_CLI]
import { cpSync, mkdirSync, mkdtempSync, readdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { chromiumPath, startServe } from '../tests/web/serve.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const [stream, drc, frames, cli = join(root, 'build/apps/tempomesh/tempomesh')] = process.argv.slice(2);
const work = mkdtempSync(join(tmpdir(), 'tempomesh-webbench-'));
let server = null;
try {
  cpSync(join(root, 'web/dist'), join(work, 'dist'), { recursive: true });
  mkdirSync(join(work, 'src'));
  cpSync(join(root, 'web/src/decoder.mjs'), join(work, 'src/decoder.mjs'));
  cpSync(join(root, 'bench/web/decode_bench.html'), join(work, 'index.html'));
  mkdirSync(join(work, 'draco'));
  for (const f of ['draco_wasm_wrapper.js', 'draco_decoder.wasm'])
    cpSync(join(root, 'node_modules/three/examples/jsm/libs/draco', f), join(work, 'draco', f));
  mkdirSync(join(work, 'drc'));
  for (const f of readdirSync(drc).filter((x) => x.endsWith('.drc'))) cpSync(join(drc, f), join(work, 'drc', f));
  cpSync(stream, join(work, 'stream.tmv'));
  let base;
  ({ server, base } = await startServe(cli, [work, '--no-player']));
  const browser = await chromium.launch({ executablePath: chromiumPath,
    headless: true, args: ['--no-sandbox'] });
  const page = await browser.newPage();
  await page.goto(`${base}?stream=stream.tmv&drc=drc/&frames=${frames}`);
  await page.waitForFunction(() => window.result, null, { timeout: 300000 });
  const r = await page.evaluate(() => window.result);
  console.log(`ours ${r.oursMsPerFrame.toFixed(3)} ms per frame, Draco's WASM ${r.dracoMsPerFrame.toFixed(3)}: ${(r.dracoMsPerFrame / r.oursMsPerFrame).toFixed(1)}x`);
  await browser.close();
} finally {
  if (server) server.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
}
process.exit(0);
