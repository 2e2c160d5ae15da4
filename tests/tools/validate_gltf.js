// Validate a glTF/GLB file with the Khronos glTF validator; prints the report's JSON.
// Usage: node validate_gltf.js FILE   (NODE_PATH must reach the gltf-validator package)
const fs = require("fs");
const validator = require("gltf-validator");
const data = new Uint8Array(fs.readFileSync(process.argv[2]));
validator
  .validateBytes(data, { maxIssues: 100 })
  .then((report) => process.stdout.write(JSON.stringify(report)))
  .catch((err) => { console.error(String(err)); process.exit(1); });
