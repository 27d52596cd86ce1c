// Run the Khronos glTF validator on glTF/GLB files and print one JSON report per file.
//   node tools/gltf-validator/validate.js FILE.glb [...]
// Looks for gltf-validator in $GLTF_VALIDATOR_MODULES, then build/gltf-validator/node_modules
// (where `make gltf-validator` installs the version pinned in package-lock.json).
'use strict';
const fs = require('fs');
const path = require('path');

const root = path.resolve(__dirname, '..', '..');
const dirs = [process.env.GLTF_VALIDATOR_MODULES, path.join(root, 'build', 'gltf-validator', 'node_modules')];
let validator = null;
for (const d of dirs.filter(Boolean)) {
  try { validator = require(path.join(d, 'gltf-validator')); break; } catch (e) { /* next */ }
}
if (!validator) {
  console.error('gltf-validator is not installed — run `make gltf-validator`');
  process.exit(3);
}

async function main(files) {
  const out = [];
  for (const f of files) {
    const data = new Uint8Array(fs.readFileSync(f));
    const report = await validator.validateBytes(data, {
      uri: path.basename(f), maxIssues: 200,
      externalResourceFunction: () => Promise.reject(new Error('external resources are not used')),
    });
    out.push({ file: f, validator: report.validatorVersion, issues: report.issues, info: report.info });
  }
  process.stdout.write(JSON.stringify(out) + '\n');
}

main(process.argv.slice(2)).catch((e) => { console.error(String(e)); process.exit(1); });
