// Validates a glTF / GLB file with the Khronos glTF validator and prints its report as JSON.
// Usage: node validate_gltf.js VALIDATOR_DIR FILE  (exit 0 when the report has no errors).
const fs = require("fs");
const path = require("path");
const validator = require(path.resolve(process.argv[2]));
const file = process.argv[3];
const data = new Uint8Array(fs.readFileSync(file));
validator
  .validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 100,
    // Files beside a .gltf (its images), resolved in the file's folder.
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.join(path.dirname(file), decodeURIComponent(uri)), (err, bytes) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(bytes))
        );
      }),
  })
  .then((report) => {
    console.log(JSON.stringify(report.issues));
    process.exit(report.issues.numErrors === 0 ? 0 : 1);
  })
  .catch((e) => {
    console.error(String(e));
    process.exit(2);
  });
