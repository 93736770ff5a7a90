// Runs the Khronos glTF validator (npm gltf-validator) on a GLB and prints its issue counts
// and error messages as JSON. Run by tests/share.rs: node validate_glb.cjs WEB_DIR FILE.glb
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require(path.join(process.argv[2], 'node_modules', 'gltf-validator'));
const bytes = new Uint8Array(fs.readFileSync(process.argv[3]));
validator.validateBytes(bytes, { maxIssues: 200 }).then((report) => {
  const issues = report.issues;
  process.stdout.write(JSON.stringify({
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    messages: issues.messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`),
  }));
}).catch((e) => { process.stderr.write(String(e) + '\n'); process.exit(1); });
