// vmd_check.mjs — reads each VMD with two independent readers: npm
// `mmd-parser` (three.js's) and babylon-mmd's strict VmdData/VmdObject (all
// six sections, sizes checked, any leftover byte reported). Prints one line
// per file: "path bones morphs cameras properties names-ok"; exits 1 on any
// parse error or babylon-mmd warning.
import { createRequire } from 'module';
import { readFileSync, mkdtempSync, writeFileSync, rmSync } from 'fs';
import { tmpdir } from 'os';
import { join, dirname } from 'path';
import { fileURLToPath, pathToFileURL } from 'url';

const here = dirname(fileURLToPath(import.meta.url));
const require = createRequire(import.meta.url);
const { Parser } = require('mmd-parser');

// babylon-mmd's parser files import without ".js": copy them with the extensions added.
const src = join(here, 'node_modules/babylon-mmd/esm/Loader/Parser');
const tmp = mkdtempSync(join(tmpdir(), 'kire-vmd-'));
for (const f of ['vmdObject.js', 'ILogger.js', 'mmdDataDeserializer.js', 'endianness.js'])
  writeFileSync(join(tmp, f), readFileSync(join(src, f), 'utf8').replace(/from "(\.\/[A-Za-z]+)"/g, 'from "$1.js"'));
const { VmdData, VmdObject } = await import(pathToFileURL(join(tmp, 'vmdObject.js')).href);

let bad = 0;
for (const path of process.argv.slice(2)) {
  const buf = readFileSync(path);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  try {
    const mp = new Parser().parseVmd(ab, true);
    const warnings = [];
    const logger = { log() {}, warn(m) { warnings.push(m); }, error(m) { warnings.push(m); } };
    const data = VmdData.CheckedCreate(ab, logger);
    if (!data) throw new Error('babylon-mmd: invalid VMD data');
    if (warnings.length) throw new Error('babylon-mmd: ' + warnings.join('; '));
    const obj = VmdObject.Parse(data);
    if (data.boneKeyFrameCount !== mp.metadata.motionCount) throw new Error('the two readers disagree on the bone keys');
    const names = new Set(mp.motions.map(m => m.boneName));
    const props = obj.propertyKeyFrames.length;
    console.log(`${path} ${data.boneKeyFrameCount} ${data.morphKeyFrameCount} ${data.cameraKeyFrameCount} ${props} ` +
                `${[...names].sort().join(',')}`);
  } catch (e) {
    console.log(`${path} FAIL ${e.message}`);
    bad = 1;
  }
}
rmSync(tmp, { recursive: true, force: true });
process.exit(bad);
