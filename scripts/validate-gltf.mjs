// Validates a glTF/GLB file with the Khronos glTF-Validator and prints its JSON report.
// Usage: node scripts/validate-gltf.mjs FILE.glb
// Exit code 0 when the file was read (the caller inspects numErrors/numWarnings), 2 on usage error.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");

const file = process.argv[2];
if (!file) {
  console.error("usage: node validate-gltf.mjs FILE");
  process.exit(2);
}
const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
  maxIssues: 100,
});
console.log(JSON.stringify(report.issues));
