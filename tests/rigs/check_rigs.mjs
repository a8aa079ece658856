// Validates every rigs/*.json (except the schema) against rigs/rig.schema.json with Ajv, and
// checks that the schema refuses a few bad files. Usage: node tests/rigs/check_rigs.mjs SOURCE_DIR
import { readFileSync, readdirSync } from 'node:fs';
import { join } from 'node:path';
import Ajv from 'ajv';

const root = process.argv[2];
const dir = join(root, 'rigs');
const schema = JSON.parse(readFileSync(join(dir, 'rig.schema.json'), 'utf8'));
const validate = new Ajv({ allErrors: true, strict: true }).compile(schema);
let failures = 0;
let checked = 0;
const files = readdirSync(dir).filter((f) => f.endsWith('.json') && f !== 'rig.schema.json').sort();
for (const f of files) {
  const rig = JSON.parse(readFileSync(join(dir, f), 'utf8'));
  if (!validate(rig)) {
    console.log(`FAIL rigs/${f}: ${validate.errors.map((e) => `${e.instancePath} ${e.message}`).join('; ')}`);
    failures++;
  }
  checked++;
}
if (files.length < 8) {
  console.log(`FAIL expected the 8 shipped rigs in rigs/, found ${files.length}`);
  failures++;
}
// The schema must refuse these (one change each to a valid rig).
const good = JSON.parse(readFileSync(join(dir, 'openxr-left.json'), 'utf8'));
const bad = {
  'an unknown key': (r) => { r.extra = 1; },
  'a drive that is none of ours': (r) => { r.joints[8].drive = 'Index04'; },
  'a rotation of 3 numbers': (r) => { r.joints[8].rotation = [0, 0, 1]; },
  'a side that is neither': (r) => { r.side = 'both'; },
};
for (const [what, change] of Object.entries(bad)) {
  const r = structuredClone(good);
  change(r);
  if (validate(r)) {
    console.log(`FAIL the schema accepts ${what}`);
    failures++;
  }
  checked++;
}
console.log(`${checked - failures} passed, ${failures} failed`);
process.exit(failures === 0 ? 0 : 1);
