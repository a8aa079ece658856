// Number formatting and exact statistics for the node scripts that replaced Python ones
// (results_tables.mjs, rotation_table.mjs, gen-synergy-configs.mjs), so the tables and configs
// they print are byte-identical to what the Python printed. Node's standard library only.
//
// Why not toFixed / String / plain sums:
// - toFixed breaks an exact tie away from zero (2.5 -> "3", 0.125 -> "0.13"); Python's format
//   rounds half to even ("2", "0.12"), and prints -0.0 as "-0.00" and NaN as "nan".
// - Python's repr of a float writes 1e-05 and 2.0 where String writes 0.00001 and 2.
// - statistics.mean and statistics.stdev compute exactly in fractions and round once; a float
//   sum can land one unit in the last place off, which shows when a figure sits on a rounding
//   boundary. mean() and stdev() below do the same exact arithmetic with BigInt.

const view = new DataView(new ArrayBuffer(8));

// x (finite) = sign * m * 2^e exactly, m a non-negative BigInt.
function decompose(x) {
  view.setFloat64(0, x);
  const hi = view.getUint32(0), lo = view.getUint32(4);
  const sign = hi >>> 31 ? -1n : 1n;
  const biased = (hi >>> 20) & 0x7ff;
  let m = (BigInt(hi & 0xfffff) << 32n) | BigInt(lo);
  let e;
  if (biased === 0) e = -1074; else { m |= 1n << 52n; e = biased - 1075; }
  return { sign, m, e, negative: hi >>> 31 === 1 };
}

// x (finite) as the fraction n / 2^1074, n a signed BigInt: every double is one exactly.
function toScaled(x) {
  const { sign, m, e } = decompose(x);
  return sign * (m << BigInt(e + 1074));
}

const bitLength = (n) => (n === 0n ? 0 : n.toString(2).length);

// The double nearest to n / d (d > 0), ties to even, as Python's int / int is.
export function ratioToDouble(n, d) {
  if (n === 0n) return 0;
  const negative = n < 0n;
  if (negative) n = -n;
  // A quotient of at least 66 bits, its last bit set when inexact (round to odd): Number() of it
  // then rounds once, correctly, to 53 bits.
  const k = 66 - (bitLength(n) - bitLength(d));
  const num = k >= 0 ? n << BigInt(k) : n;
  const den = k >= 0 ? d : d << BigInt(-k);
  let q = num / den;
  if (q * den !== num) q |= 1n;
  // q * 2^-k; the scaling by powers of two is exact while the result stays a normal double.
  let v = Number(q);
  let shift = k;
  while (shift > 1000) { v *= 2 ** -1000; shift -= 1000; }
  while (shift < -1000) { v *= 2 ** 1000; shift += 1000; }
  v *= 2 ** -shift;
  return negative ? -v : v;
}

function isqrt(n) {
  if (n < 2n) return n;
  let x = 1n << BigInt(Math.ceil(bitLength(n) / 2));
  for (;;) {
    const y = (x + n / x) >> 1n;
    if (y >= x) return x;
    x = y;
  }
}

// The double nearest to sqrt(n / d), n >= 0, d > 0: Python's _float_sqrt_of_frac.
function sqrtRatio(n, d) {
  if (n === 0n) return 0;
  // Scale by 4^s so the integer root has at least 66 bits, then round to odd as above.
  const s = Math.max(0, Math.ceil((132 - (bitLength(n) - bitLength(d))) / 2));
  const num = n << BigInt(2 * s);
  const a = num / d;
  let r = isqrt(a);
  if (r * r !== a || a * d !== num) r |= 1n;
  return ratioToDouble(r, 1n << BigInt(s));
}

// statistics.mean of floats: the exact mean, rounded once. NaN or infinity in, NaN/inf out.
export function mean(values) {
  if (values.length === 0) throw new Error('mean requires at least one data point');
  if (!values.every(Number.isFinite)) return values.reduce((a, b) => a + b, 0) / values.length;
  const sum = values.reduce((s, x) => s + toScaled(x), 0n);
  return ratioToDouble(sum, BigInt(values.length) << 1074n);
}

// statistics.stdev of floats (sample standard deviation): exact sum of squared deviations,
// one correctly rounded square root. Python raises on a NaN or infinity here, and so does this.
export function stdev(values) {
  const n = BigInt(values.length);
  if (values.length < 2) throw new Error('stdev requires at least two data points');
  if (!values.every(Number.isFinite)) throw new Error(`stdev of a value that is not finite: ${values.join(', ')}`);
  const xs = values.map(toScaled);
  const sx = xs.reduce((s, x) => s + x, 0n);
  const sxx = xs.reduce((s, x) => s + x * x, 0n);
  // ss = (n * sxx - sx^2) / (n * 2^2148); variance = ss / (n - 1)
  return sqrtRatio(n * sxx - sx * sx, n * (n - 1n) << 2148n);
}

// Python's format(x, f".{digits}f") (with plus: f"+.{digits}f"): the exact binary value rounded
// half to even.
export function fixed(x, digits, plus = false) {
  if (Number.isNaN(x)) return plus ? '+nan' : 'nan';
  const { m, e, negative } = decompose(x);
  if (!Number.isFinite(x)) return negative ? '-inf' : plus ? '+inf' : 'inf';
  const scale = 10n ** BigInt(digits);
  let q;
  if (e >= 0) {
    q = (m << BigInt(e)) * scale;
  } else {
    const num = m * scale, den = 1n << BigInt(-e);
    q = num / den;
    const twice = 2n * (num - q * den);
    if (twice > den || (twice === den && q % 2n === 1n)) q += 1n;
  }
  let s = q.toString().padStart(digits + 1, '0');
  if (digits > 0) s = `${s.slice(0, s.length - digits)}.${s.slice(s.length - digits)}`;
  return (negative ? '-' : plus ? '+' : '') + s;
}

// Python's repr of a float: the shortest digits that read back, in exponent form below 1e-4
// or from 1e16 on, and always with a point or an exponent.
export function repr(x) {
  if (Number.isNaN(x)) return 'nan';
  if (!Number.isFinite(x)) return x < 0 ? '-inf' : 'inf';
  if (x === 0) return Object.is(x, -0) ? '-0.0' : '0.0';
  const [mantissa, exp] = x.toExponential().split('e');
  const e = Number(exp);
  if (e < -4 || e >= 16) {
    return `${mantissa}e${e < 0 ? '-' : '+'}${String(Math.abs(e)).padStart(2, '0')}`;
  }
  const negative = mantissa.startsWith('-');
  const digits = mantissa.replace('-', '').replace('.', '');
  let s;
  if (e < 0) s = `0.${'0'.repeat(-e - 1)}${digits}`;
  else if (digits.length > e + 1) s = `${digits.slice(0, e + 1)}.${digits.slice(e + 1)}`;
  else s = `${digits}${'0'.repeat(e + 1 - digits.length)}.0`;
  return (negative ? '-' : '') + s;
}
