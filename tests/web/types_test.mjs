// The module's TypeScript declarations (web/src/tempomesh-three.d.ts) against three's
// (@types/three): tests/web/types/consumer.ts, a host written in TypeScript, compiled by tsc
// (strict), its expected errors errors. Skips (exit 77) without the npm packages.
//   node types_test.mjs
import { spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const tsc = join(root, 'node_modules/typescript/bin/tsc');
if (!existsSync(tsc) || !existsSync(join(root, 'node_modules/@types/three'))) {
  console.log('skipped: npm packages missing (npm ci)');
  process.exit(77);
}
const r = spawnSync(process.execPath, [tsc, '-p', join(root, 'tests/web/types')], { encoding: 'utf8', timeout: 120000 });
process.stdout.write(r.stdout || '');
process.stderr.write(r.stderr || '');
console.log(r.status === 0 ? 'the declarations compile with a TypeScript host' : `tsc failed (${r.status})`);
process.exit(r.status === 0 ? 0 : 1);
