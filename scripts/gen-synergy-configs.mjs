// Writes configs/synergies/*.json: one config per experiment of the paper's synergy study, for
// the FCNN and the Transformer. Generated files: edit this script, not them. Node, no npm packages.
//
// Component counts and latent sizes are the paper's (of 62 sin/cos targets of the 5-finger hand)
// and are scaled to the data: k = round(count * n_targets / 62) via "components_of"/"latent_of"
// (docs/synergies.md has the table for the 3-finger data's 38 targets).
//
// usage: node scripts/gen-synergy-configs.mjs [OUT_DIR]   (default configs/synergies)
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { repr } from './number_format.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const OUT = process.argv[2] ?? `${HERE}/../configs/synergies`;

// A number the configs write as a float (2.0, 1e-05), where a plain number is written as an
// integer: the trainer's config reader tells the two apart for no key, but the files have always
// been written this way and stay byte-identical.
class Float {
  constructor(value) { this.value = value; }
}
const f = (value) => new Float(value);

const MODELS = {
  fcnn: { type: 'fcnn', hidden: [512, 256, 128, 64],
          between: ['batchnorm', 'dropout', 'dropout', 'batchnorm'], dropout: f(0.3) },
  transformer: { type: 'transformer', d_model: 128, heads: 4, layers: 3, ff: 512,
                 dropout: f(0.1), embed_hidden: 64, head_hidden: 64 },
};
const COUNTS = [45, 30, 15, 10];
const LATENTS = [10, 15, 30, 45];

function base(model) {
  return {
    model: MODELS[model],
    encoding: { name: 'euler-sincos' },
    data: { context: 1, filter: true, zscore_threshold: f(2.5) },
    split: { mode: 'random', test_fraction: f(0.2), validation_fraction: f(0.1), seed: 42,
             selection: 'validation', statistics: 'train' },
    training: { epochs: 300, batch_size: 64, lr: f(0.001), weight_decay: f(1e-5),
                plateau: { patience: 10, factor: f(0.5) }, seed: 0,
                loss: 'weighted_mse', sin_weight: f(2.0) },
  };
}

const autoencoder = () => ({ hidden: [512, 256], epochs: 100, batch_size: 64, lr: f(0.001) });

function* variants() {
  yield ['euler-raw', "raw Euler angles (the paper's 'joints' row)", { encoding: { name: 'euler-raw' } }];
  yield ['sincos', 'sin/cos reference (62 targets on 5 fingers, 38 on 3)', {}];
  for (const k of COUNTS) {
    yield [`pca-output-${k}`, `direct PCA output, ${k} of 62 components`,
           { synergy: { mode: 'pca-output', components: k, components_of: 62 } }];
  }
  for (const k of COUNTS) {
    yield [`pca-loss-${k}`, `MSE in the space of ${k} of 62 PCA components`,
           { synergy: { mode: 'pca-loss', components: k, components_of: 62 } }];
  }
  for (const c of [false, true]) {
    for (const latent of LATENTS) {
      const syn = { mode: 'ae-latent', latent, latent_of: 62, autoencoder: autoencoder() };
      let name = `ae-latent-${latent}`;
      let desc = `frozen autoencoder latent loss, L = ${latent} of 62`;
      if (c) {
        Object.assign(syn, { constraint: true, alpha: f(1.0), beta: f(1.0) });
        name += '-constraint';
        desc += ', plus the range constraint';
      }
      yield [name, desc, { synergy: syn }];
    }
  }
  // Beyond the paper: the projection and latent losses plus the plain (weighted) MSE on the
  // encoded targets, gamma = 1, which holds the directions those losses cannot see.
  for (const k of COUNTS) {
    yield [`pca-loss-${k}-mse`, `MSE in the space of ${k} of 62 PCA components plus the plain MSE`,
           { synergy: { mode: 'pca-loss', components: k, components_of: 62, gamma: f(1.0) } }];
  }
  for (const latent of LATENTS) {
    yield [`ae-latent-${latent}-mse`, `frozen autoencoder latent loss, L = ${latent} of 62, plus the plain MSE`,
           { synergy: { mode: 'ae-latent', latent, latent_of: 62, gamma: f(1.0), autoencoder: autoencoder() } }];
  }
}

// Python's json.dumps(value, indent=2) with its default ensure_ascii: every character outside
// printable ASCII as \uXXXX.
function quote(s) {
  const named = { '"': '\\"', '\\': '\\\\', '\n': '\\n', '\r': '\\r', '\t': '\\t', '\b': '\\b', '\f': '\\f' };
  return `"${s.replace(/[\\"]|[^ -~]/g, (ch) => named[ch] ?? `\\u${ch.charCodeAt(0).toString(16).padStart(4, '0')}`)}"`;
}

function dump(value, indent = '') {
  const inner = `${indent}  `;
  if (value instanceof Float) return repr(value.value);
  if (typeof value === 'number') {
    if (!Number.isSafeInteger(value)) throw new Error(`integer config value out of range: ${value}`);
    return String(value);
  }
  if (typeof value === 'string') return quote(value);
  if (typeof value === 'boolean') return value ? 'true' : 'false';
  if (value === null) return 'null';
  if (Array.isArray(value)) {
    if (value.length === 0) return '[]';
    return `[\n${value.map((v) => inner + dump(v, inner)).join(',\n')}\n${indent}]`;
  }
  const entries = Object.entries(value);
  if (entries.length === 0) return '{}';
  return `{\n${entries.map(([k, v]) => `${inner}${quote(k)}: ${dump(v, inner)}`).join(',\n')}\n${indent}}`;
}

fs.mkdirSync(OUT, { recursive: true });
let n = 0;
for (const model of Object.keys(MODELS)) {
  for (const [name, desc, patch] of variants()) {
    const cfg = { description: `GENERATED by scripts/gen-synergy-configs.mjs: ${model}, ${desc}.`,
                  ...Object.assign(base(model), patch) };
    fs.writeFileSync(path.join(OUT, `${model}-${name}.json`), `${dump(cfg)}\n`);
    n += 1;
  }
}
console.log(`wrote ${n} configs to ${OUT}`);
