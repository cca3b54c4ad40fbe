// Checks .glb/.gltf files with the Khronos glTF validator (npm gltf-validator):
// prints each file's errors, warnings, infos and the extensions it uses, and
// exits 1 when any file has an error (2 on a bad command line).
//
//   node tools/gltf_validate/gltf_validate.mjs [--json] FILE...
import { readFile } from 'node:fs/promises';
import { basename, dirname, join } from 'node:path';
import validator from 'gltf-validator';

const args = process.argv.slice(2);
const asJson = args[0] === '--json';
const files = asJson ? args.slice(1) : args;
if (files.length === 0) {
  console.error('usage: gltf_validate.mjs [--json] FILE...');
  process.exit(2);
}

let failed = false;
const reports = [];
for (const file of files) {
  let bytes;
  try {
    bytes = await readFile(file);
  } catch (e) {
    console.error(`${file}: ${e.message}`);
    process.exit(1);
  }
  const report = await validator.validateBytes(new Uint8Array(bytes), {
    uri: basename(file),
    maxIssues: 100,
    externalResourceFunction: (uri) => readFile(join(dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
  const i = report.issues;
  if (i.numErrors > 0) failed = true;
  reports.push({ file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints,
                 extensions: report.info?.extensionsUsed ?? [], messages: i.messages });
  if (!asJson) {
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos` +
                `${report.info?.extensionsUsed ? ` (${report.info.extensionsUsed.join(', ')})` : ''}`);
    for (const m of i.messages)
      if (m.severity <= 2) console.log(`  ${['error', 'warning', 'info'][m.severity]} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
}
if (asJson) console.log(JSON.stringify(reports, null, 2));
process.exit(failed ? 1 : 0);
