// The Khronos glTF validator (npm gltf-validator) on glb files: exit 1 on any error or warning.
// Usage: node validate_glb.mjs NPM_DIR FILE.glb...
import fs from 'fs';
import path from 'path';
import { createRequire } from 'module';

const [, , npmDir, ...files] = process.argv;
const validator = createRequire(path.resolve(npmDir) + '/node_modules/')('gltf-validator');
for (const f of files) {
  const r = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)));
  const { numErrors, numWarnings } = r.issues;
  console.log(`${f}: glTF validator ${r.validatorVersion}: ${numErrors} errors, ${numWarnings} warnings`);
  for (const m of r.issues.messages.slice(0, 5)) console.log(`  ${m.code}: ${m.message} (${m.pointer})`);
  if (numErrors || numWarnings) process.exitCode = 1;
}
