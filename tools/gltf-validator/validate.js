// Validates glTF files with the Khronos glTF-Validator (npm `gltf-validator`): one line per
// file with its error, warning and info counts, the codes of what it found, and exit code 1
// when any file has an error. Run through ./validate.sh, which installs the validator.
const fs = require('fs');
const validator = require('gltf-validator');
(async () => {
  let bad = 0;
  for (const file of process.argv.slice(2)) {
    const data = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(data, { maxIssues: 1000 });
    const i = report.issues;
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
    const codes = {};
    for (const m of i.messages) codes[m.code] = (codes[m.code] || 0) + 1;
    for (const [code, count] of Object.entries(codes)) console.log(`  ${code} x${count}`);
    if (i.numErrors > 0) bad++;
  }
  process.exit(bad ? 1 : 0);
})().catch((e) => { console.error(`gltf-validator failed: ${e}`); process.exit(2); });
