#!/usr/bin/env node
// Validates glTF/GLB files with the Khronos glTF-Validator (npm `gltf-validator`).
// Usage: node validate_gltf.cjs FILE...   (NODE_PATH may point at the node_modules holding it)
// Prints each report's summary and exits 1 if any file has errors.
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function main() {
  let failed = false;
  for (const file of process.argv.slice(2)) {
    const data = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(data, {
      uri: path.basename(file),
      externalResourceFunction: (uri) =>
        new Promise((resolve, reject) => {
          fs.readFile(path.join(path.dirname(file), decodeURIComponent(uri)), (err, d) =>
            err ? reject(err.toString()) : resolve(new Uint8Array(d)));
        }),
    });
    const i = report.issues;
    console.log(`${file}: validator ${report.validatorVersion}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints; animations ${report.info ? report.info.animationCount : '?'}`);
    for (const m of i.messages) {
      console.log(`  [${['error', 'warning', 'info', 'hint'][m.severity]}] ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    if (i.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
}
main().catch((e) => { console.error(e); process.exit(2); });
