// Validates glTF files with the Khronos glTF validator (npm package gltf-validator) and fails
// on any error or warning (infos and hints are listed but allowed). Run through
// scripts/gltf-validate.sh, which installs the validator and sets NODE_PATH.
//   node validate_gltf.mjs FILE.glb|FILE.gltf...
import { createRequire } from 'node:module';
import { readFile } from 'node:fs/promises';
import path from 'node:path';

const require = createRequire(path.join(process.env.SYLVA_GLTF_VALIDATOR_DIR ?? '.', 'x.js'));
const validator = require('gltf-validator');

let failed = false;
for (const file of process.argv.slice(2)) {
    const bytes = new Uint8Array(await readFile(file));
    const report = await validator.validateBytes(bytes, {
        uri: file,
        maxIssues: 100,
        externalResourceFunction: (uri) =>
            readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)))
                .then((b) => new Uint8Array(b)),
    });
    const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
    for (const m of messages) {
        const severity = ['error', 'warning', 'info', 'hint'][m.severity] ?? m.severity;
        console.log(`${file}: ${severity}: ${m.code} ${m.pointer ?? ''}: ${m.message}`);
    }
    console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ` +
                `${numHints} hints (gltf-validator ${report.validatorVersion})`);
    if (numErrors > 0 || numWarnings > 0) failed = true;
}
process.exit(failed ? 1 : 0);
