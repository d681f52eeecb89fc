// Validates glTF/GLB files with the Khronos glTF validator.
// Usage: node validate.mjs FILE... ; prints one JSON line per file
// ({file, errors, warnings, infos, hints, messages}) and exits 1 if any file
// has an error.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

let failed = false;
for (const file of process.argv.slice(2)) {
  const data = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      readFile(path.join(path.dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
  const i = report.issues;
  const messages = i.messages.filter((m) => m.severity <= 1).slice(0, 20);
  console.log(JSON.stringify({
    file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints, messages,
  }));
  if (i.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
