// Runs the Khronos glTF-Validator (npm gltf-validator) on each model.glb named on the command
// line: prints each file's error and warning counts and every error code with its count, and
// exits 1 when any file has an error.
const fs = require('fs');
const path = require('path');
const validator = require(process.env.GLTF_VALIDATOR || 'gltf-validator');

async function validate(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      Promise.resolve(
        new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri))))
      ),
  });
  const codes = new Map();
  for (const m of report.issues.messages) {
    if (m.severity !== 0) continue;
    const key = `${m.code} ${m.pointer.replace(/\/\d+/g, '/N')}`;
    codes.set(key, (codes.get(key) || 0) + 1);
  }
  console.log(`${file}: ${report.issues.numErrors} errors, ${report.issues.numWarnings} warnings`);
  for (const [key, n] of codes) console.log(`  ${n} x ${key}`);
  return report.issues.numErrors;
}

(async () => {
  let failed = 0;
  for (const file of process.argv.slice(2)) {
    if ((await validate(file)) > 0) failed += 1;
  }
  process.exit(failed > 0 ? 1 : 0);
})().catch((e) => {
  console.error(e);
  process.exit(2);
});
