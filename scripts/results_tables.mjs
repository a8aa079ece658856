// Prints the markdown tables of docs/results.md from the metrics JSON files that
// scripts/real_data_results.sh writes. Node, no npm packages; byte-identical to the former
// scripts/results_tables.py (number_format.mjs says why the formatting is not toFixed's).
//     node scripts/results_tables.mjs build/results
// A run whose file is missing is left out of its table.
import fs from 'node:fs';
import path from 'node:path';
import { fixed } from './number_format.mjs';

let resultsDir = '.';

function load(dir, name) {
  const p = path.join(dir, `${name}.json`);
  if (!fs.existsSync(p)) return null;
  try {
    return JSON.parse(fs.readFileSync(p, 'utf8'));
  } catch (e) {
    throw new Error(`${p}: ${e.message}`);
  }
}

// A metrics field the table needs: a missing one names the file and key rather than printing
// "undefined".
function num(m, key, file) {
  const v = m[key];
  if (typeof v !== 'number') throw new Error(`${path.join(resultsDir, file)}.json: "${key}" is ${JSON.stringify(v)}, not a number`);
  return v;
}

// Line by line, as the Python printed: a run that stops on a bad file keeps what came before.
// (stdout to a file or pipe is synchronous in node, so process.exit loses nothing.)
const print = (s = '') => process.stdout.write(`${s}\n`);

function mainTable(d) {
  const rows = [['FCNN', 'fcnn-validation', 'validation (ours)'],
                ['FCNN', 'fcnn-published', 'published (test set selects)'],
                ['Transformer', 'transformer-validation', 'validation (ours)']];
  print('| model | selection | test MSE (scaled) | MAE mean (deg) | MAE worst (deg) | SDK baseline MAE (deg) | best epoch | train rows | test rows | s/epoch |');
  print('|---|---|---|---|---|---|---|---|---|---|');
  for (const [model, name, sel] of rows) {
    const m = load(d, name);
    if (m === null) continue;
    print(`| ${model} | ${sel} | ${fixed(num(m, 'test_mse', name), 4)} | ${fixed(num(m, 'mae_deg', name), 3)} | `
          + `${fixed(num(m, 'mae_deg_worst', name), 3)} | ${fixed(num(m.baseline, 'mae_deg', `${name} baseline`), 3)} | `
          + `${m.best_epoch} | ${m.train_rows} | ${m.rows} | ${fixed(num(m, 's_per_epoch', name), 3)} |`);
  }
  print();
  const ms = rows.map(([, n]) => [n, load(d, n)]).filter(([, m]) => m !== null);
  if (ms.length === 0) return;
  print('Per-angle MAE (degrees), test rows:\n');
  print(`| angle | ${ms.map(([n]) => n).join(' | ')} | SDK baseline |`);
  print(`|---|${'---|'.repeat(ms.length + 1)}`);
  ms[0][1].mae_deg_per_joint.forEach((e, i) => {
    const vals = ms.map(([, m]) => fixed(m.mae_deg_per_joint[i].mae_deg, 3));
    const base = ms[0][1].baseline.mae_deg_per_joint[i].mae_deg;
    print(`| ${e.joint} | ${vals.join(' | ')} | ${fixed(base, 3)} |`);
  });
  print();
}

function contextTable(d) {
  print('| model | split | context T | test MSE | MAE mean (deg) | MAE worst (deg) | geodesic mean (deg) '
        + '| frame-to-frame change, geodesic: pred / recorded (deg) | Euler: pred / recorded (deg) | best epoch | s/epoch |');
  print('|---|---|---|---|---|---|---|---|---|---|---|');
  for (const model of ['fcnn', 'transformer']) {
    for (const split of ['random', 'byfile']) {
      for (const t of [1, 4, 8]) {
        const name = `ctx-${model}-${split}-T${t}`;
        const m = load(d, name);
        if (m === null) continue;
        // by file: the saved model re-evaluated on every test row (eval-*.json) also gives the
        // geodesic figures for runs that predate them
        const e = split === 'byfile' ? load(d, `eval-${name}`) : null;
        const g = e !== null ? e : m;
        const gname = e !== null ? `eval-${name}` : name;
        const geod = split === 'byfile' && g.geod_deg !== undefined && g.geod_deg !== null
          ? fixed(num(g, 'geod_deg', gname), 3) : '–';
        let sm, esm;
        if (split === 'random') {
          sm = esm = 'n/a (random rows)';
        } else {
          sm = `${fixed(num(g, 'geod_smoothness_pred_deg', gname), 3)} / ${fixed(num(g, 'geod_smoothness_true_deg', gname), 3)}`;
          esm = `${fixed(num(m, 'smoothness_pred_deg', name), 3)} / ${fixed(num(m, 'smoothness_true_deg', name), 3)}`;
        }
        print(`| ${model} | ${split === 'byfile' ? 'by file' : 'random'} | ${t} | ${fixed(num(m, 'test_mse', name), 4)} | `
              + `${fixed(num(m, 'mae_deg', name), 3)} | ${fixed(num(m, 'mae_deg_worst', name), 3)} | ${geod} | ${sm} | ${esm} | `
              + `${m.best_epoch} | ${fixed(num(m, 's_per_epoch', name), 3)} |`);
      }
    }
  }
  print();
}

function contextPerJoint(d, split) {
  const runs = ['fcnn', 'transformer'].flatMap((m) => [1, 4, 8].map((t) => [`${m} T=${t}`, load(d, `ctx-${m}-${split}-T${t}`)]))
    .filter(([, r]) => r !== null);
  if (runs.length === 0) return;
  print(`| angle | ${runs.map(([n]) => n).join(' | ')} |`);
  print(`|---|${'---|'.repeat(runs.length)}`);
  runs[0][1].mae_deg_per_joint.forEach((e, i) => {
    print(`| ${e.joint} | ${runs.map(([, r]) => fixed(r.mae_deg_per_joint[i].mae_deg, 2)).join(' | ')} |`);
  });
  print();
}

// Ours against the PyTorch reference at the reference's set-up (published protocol, 30 epochs,
// every seed 0-9 present): the anchor group of scripts/real_data_results.sh. The mean and sd are
// the Python's plain float sums (sum(c) / n, sample variance ** 0.5), not statistics.mean; x ** 0.5
// was glibc's pow, correctly rounded like Math.sqrt but for rare last-bit cases.
function anchorTable(d) {
  print('| model | seed | test MSE (scaled) ours / torch | MAE mean (deg) ours / torch '
        + '| MAE worst (deg) ours / torch | s/epoch ours / torch |');
  print('|---|---|---|---|---|---|');
  for (const model of ['fcnn', 'transformer']) {
    const rows = [];
    for (let seed = 0; seed < 10; seed++) {
      const on = `anchor-${model}-s${seed}`, tn = `torch-${model}-s${seed}`;
      const o = load(d, on), t = load(d, tn);
      if (o === null || t === null) continue;
      const tb = t.best;
      const r = [num(o, 'test_mse', on), num(tb, 'test_mse', `${tn} best`), num(o, 'mae_deg', on),
                 num(tb, 'mae_mean_deg', `${tn} best`), num(o, 'mae_deg_worst', on), num(tb, 'mae_max_deg', `${tn} best`),
                 num(o, 's_per_epoch', on), num(t, 'mean_train_s_per_epoch_2_to_N', tn)];
      rows.push(r);
      print(`| ${model} | ${seed} | ${fixed(r[0], 4)} / ${fixed(r[1], 4)} | ${fixed(r[2], 3)} / ${fixed(r[3], 3)} | `
            + `${fixed(r[4], 3)} / ${fixed(r[5], 3)} | ${fixed(r[6], 3)} / ${fixed(r[7], 3)} |`);
    }
    if (rows.length > 0) {
      const cols = rows[0].map((_, k) => rows.map((r) => r[k]));
      // Python's sum() adds left to right from the integer 0, as reduce does here.
      const m = cols.map((c) => c.reduce((s, x) => s + x, 0) / rows.length);
      const sd = cols.map((c, k) => Math.sqrt(c.reduce((s, x) => s + (x - m[k]) * (x - m[k]), 0) / Math.max(1, rows.length - 1)));
      print(`| ${model} | mean ± sd of ${rows.length} | ${fixed(m[0], 4)} ± ${fixed(sd[0], 4)} / ${fixed(m[1], 4)} ± ${fixed(sd[1], 4)} | `
            + `${fixed(m[2], 3)} ± ${fixed(sd[2], 3)} / ${fixed(m[3], 3)} ± ${fixed(sd[3], 3)} | `
            + `${fixed(m[4], 3)} / ${fixed(m[5], 3)} | ${fixed(m[6], 3)} / ${fixed(m[7], 3)} |`);
    }
  }
  print();
}

const d = process.argv[2] ?? 'build/results';
resultsDir = d;
try {
  print('### Published settings, random split\n');
  mainTable(d);
  print('### Temporal context\n');
  contextTable(d);
  print('#### Per-angle MAE (deg), by file\n');
  contextPerJoint(d, 'byfile');
  print('#### Per-angle MAE (deg), random split\n');
  contextPerJoint(d, 'random');
  print('### Against the PyTorch reference (30 epochs)\n');
  anchorTable(d);
} catch (e) {
  console.error(`error: ${e.message}`);
  process.exit(1);
}
