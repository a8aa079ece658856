// Markdown tables of the rotation-target experiment (scripts/rotation_experiment.sh).
//
// Reads OUT/runs/<model>-<variant>-<split>-s<seed>.json (handretarget-train --metrics) and
// OUT/ref/<model>-<target>-files-s<seed>.json (rot6d_reference.py --json) and prints, per split and
// model, the mean +- sample std over seeds of the Euler MAE, geodesic mean, p95 and worst joint, the
// paired per-seed difference to euler-sincos (same seed, same split), and the geodesic smoothness.
// Node, no npm packages; byte-identical to the former scripts/rotation_table.py.
//     node scripts/rotation_table.mjs [OUT]   (default /tmp/rotation-experiment)
import fs from 'node:fs';
import path from 'node:path';
import { fixed, mean, stdev } from './number_format.mjs';

const VARIANTS = ['euler-sincos', 'rot6d', 'quat', 'rot6d-geodesic'];

function ms(values, digits = 2) {
  if (values.length === 0) return '–';
  if (values.length === 1) return fixed(values[0], digits);
  return `${fixed(mean(values), digits)} ± ${fixed(stdev(values), digits)}`;
}

// The *.json files of dir in the directory's own order, not sorted: the Python's glob listed
// them so, and the order picks the worst joint's name on a tie (table() below).
function listJson(dir) {
  let handle;
  try {
    handle = fs.opendirSync(dir);
  } catch (e) {
    if (e.code === 'ENOENT' || e.code === 'ENOTDIR') return [];
    throw e;
  }
  const names = [];
  try {
    for (let entry = handle.readSync(); entry !== null; entry = handle.readSync()) {
      if (!entry.name.startsWith('.') && entry.name.endsWith('.json')) names.push(entry.name);
    }
  } finally {
    handle.closeSync();
  }
  return names;
}

// (model, variant, split) -> seed -> figures, in first-seen order like the Python's dicts.
function load(dir, parse) {
  const out = new Map();
  for (const name of listJson(dir)) {
    const m = /^(fcnn|transformer)-(.+)-(files|random)-s(\d+)\.json$/.exec(name);
    if (!m) continue;
    const file = path.join(dir, name);
    let figures;
    try {
      figures = parse(JSON.parse(fs.readFileSync(file, 'utf8')));
    } catch (e) {
      throw new Error(`${file}: ${e.message}`);
    }
    const key = `${m[1]}\n${m[2]}\n${m[3]}`;
    if (!out.has(key)) out.set(key, new Map());
    // The Python's int(seed): "s007" and "s7" are the same seed, the later file wins.
    out.get(key).set(Number(m[4]), figures);
  }
  return out;
}

function need(j, key) {
  if (!(key in j)) throw new Error(`no "${key}"`);
  return j[key];
}

function ours(j) {
  // smoothness is null where the test rows are not consecutive frames (random split)
  const num = (k) => (j[k] === undefined || j[k] === null ? NaN : j[k]);
  return { mae: need(j, 'mae_deg'), geod: need(j, 'geod_deg'), p95: need(j, 'geod_deg_p95'),
           worst: need(j, 'geod_deg_worst'), worst_name: need(j, 'geod_deg_worst_joint'),
           sm_pred: num('geod_smoothness_pred_deg'), sm_true: num('geod_smoothness_true_deg'),
           esm_pred: num('smoothness_pred_deg'), esm_true: num('smoothness_true_deg'),
           epoch: need(j, 'best_epoch'), s_per_epoch: need(j, 's_per_epoch'), epochs: need(j, 'epochs') };
}

function reference(j) {
  const tests = Object.values(need(j, 'test'));
  if (tests.length !== 1) throw new Error(`"test" holds ${tests.length} test files, not the one pooled file`);
  const [t] = tests;
  return { mae: need(t, 'euler_mae_mean'), geod: need(t, 'geod_mean'), p95: need(t, 'geod_p95'),
           worst: need(t, 'geod_worst_joint'), worst_name: need(t, 'geod_worst_joint_name'),
           epoch: need(j, 'best_epoch'), s_per_epoch: need(j, 'train_s') / need(j, 'epochs'), epochs: need(j, 'epochs') };
}

function paired(runs, base, key) {
  const seeds = [...runs.keys()].filter((s) => base.has(s)).sort((a, b) => a - b);
  if (seeds.length === 0) return '–';
  const d = seeds.map((s) => runs.get(s)[key] - base.get(s)[key]);
  const sign = d.every((x) => x < 0) ? 'all lower' : d.every((x) => x > 0) ? 'all higher' : 'mixed';
  return `${d.map((x) => fixed(x, 2, true)).join(' / ')} (${sign})`;
}

// collections.Counter(...).most_common(1): the most frequent, the first seen on a tie.
function mostCommon(items) {
  const counts = new Map();
  for (const x of items) counts.set(x, (counts.get(x) ?? 0) + 1);
  let best = null, bestCount = 0;
  for (const [x, c] of counts) if (c > bestCount) { best = x; bestCount = c; }
  return best;
}

// Line by line, as the Python printed: a run that stops on a bad file keeps what came before.
// (stdout to a file or pipe is synchronous in node, so process.exit loses nothing.)
const print = (line) => process.stdout.write(`${line}\n`);

// Python's str() of the integer counts the JSON holds.
const str = (v) => (typeof v === 'string' ? v : JSON.stringify(v));

function table(rows, title, smooth) {
  let head = '| model | target | seeds | Euler MAE (°) | geodesic mean (°) | geodesic p95 (°) | worst joint (°) '
    + '| Δ geodesic vs euler-sincos, per seed | Δ Euler MAE, per seed |';
  let sep = '|---|---|---|---|---|---|---|---|---|';
  if (smooth) {
    head += ' frame-to-frame change, geodesic: predicted (recorded) (°) | Euler: predicted (recorded) (°) |';
    sep += '---|---|';
  }
  head += ' best epoch | s/epoch |';
  sep += '---|---|';
  print(`\n### ${title}\n`);
  print(head);
  print(sep);
  for (const [label, , variant, runs, base] of rows) {
    const v = [...runs.values()];
    const col = (k) => v.map((r) => r[k]);
    const names = mostCommon(col('worst_name'));
    let line = `| ${label} | ${variant} | ${v.length} | ${ms(col('mae'))} | ${ms(col('geod'))} `
      + `| ${ms(col('p95'), 1)} | ${ms(col('worst'))} (${names}) `
      + `| ${variant !== 'euler-sincos' ? paired(runs, base, 'geod') : '–'} `
      + `| ${variant !== 'euler-sincos' ? paired(runs, base, 'mae') : '–'} |`;
    if (smooth) {
      line += 'sm_pred' in v[0]
        ? ` ${ms(col('sm_pred'))} (${ms(col('sm_true'))}) | ${ms(col('esm_pred'))} (${ms(col('esm_true'))}) |`
        : ' – | – |';
    }
    line += ` ${ms(col('epoch'), 0)} of ${str(v[0].epochs)} | ${ms(col('s_per_epoch'))} |`;
    print(line);
  }
}

const out = process.argv[2] ?? '/tmp/rotation-experiment';
try {
  const runs = load(path.join(out, 'runs'), ours);
  const ref = load(path.join(out, 'ref'), reference);
  const empty = new Map();
  for (const [split, title] of [
    ['files', 'By-file split: train hand_dataset_3_fingers.csv, test every row of hand_dataset_4.csv + hand_dataset_5.csv'],
    ['random', 'Random split of hand_dataset_3_fingers.csv (80/20, 10% of training for validation)']]) {
    const rows = [];
    for (const model of ['fcnn', 'transformer']) {
      const key = (variant) => `${model}\n${variant}\n${split}`;
      const base = runs.get(key('euler-sincos')) ?? empty;
      for (const variant of VARIANTS) {
        if (runs.has(key(variant))) rows.push([model, model, variant, runs.get(key(variant)), base]);
      }
      const rbase = ref.get(key('euler-sincos')) ?? empty;
      for (const variant of VARIANTS) {
        if (ref.has(key(variant))) rows.push([`${model} (PyTorch ref.)`, model, variant, ref.get(key(variant)), rbase]);
      }
    }
    if (rows.length > 0) table(rows, title, split === 'files');
  }
} catch (e) {
  console.error(`error: ${e.message}`);
  process.exit(1);
}
