// The WebAssembly decoder (web/dist, built by scripts/build_web.sh) loaded under
// Node, for the decoder's test and bench/wasm_speed.mjs. Emscripten 3.1.6's ES
// module reaches for CommonJS's require and __dirname under Node, and is handed
// its .wasm bytes.
//   const module = await loadDecoder();   // null when the module is not built
import { existsSync, readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

export const modulePath = join(resolve(dirname(fileURLToPath(import.meta.url)), '../..'),
  'web/dist/tempomesh_decoder.mjs');

export async function loadDecoder() {
  if (!existsSync(modulePath)) return null;
  globalThis.require = createRequire(import.meta.url);
  globalThis.__dirname = dirname(modulePath);
  const create = (await import(pathToFileURL(modulePath).href)).default;
  return create({ wasmBinary: readFileSync(modulePath.replace(/\.mjs$/, '.wasm')) });
}
