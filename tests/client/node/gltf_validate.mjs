// Runs the Khronos glTF-Validator on glTF files and prints, as JSON on
// stdout, one report summary per file:
//   [{"file": path, "numErrors": n, "numWarnings": n, "numInfos": n,
//     "numHints": n, "messages": [{code, message, severity, pointer}, ...]}]
// (severity 0 error, 1 warning, 2 info, 3 hint). External resources are
// refused: the files must be self-contained.
// Usage: node gltf_validate.mjs FILE...  (run by
// tests/motion/export/gltf_writer_test)
import { readFileSync } from 'node:fs';
import validator from 'gltf-validator';

const reports = [];
for (const file of process.argv.slice(2)) {
  const report = await validator.validateBytes(
      new Uint8Array(readFileSync(file)), {
        uri: file,
        externalResourceFunction: (uri) =>
          Promise.reject(new Error(`external resource ${uri}`)),
      });
  const issues = report.issues;
  reports.push({
    file,
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    numInfos: issues.numInfos,
    numHints: issues.numHints,
    messages: issues.messages,
  });
}
process.stdout.write(JSON.stringify(reports));
