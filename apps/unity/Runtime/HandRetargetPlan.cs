// The stored plan of a version-3 model file (header "plan" and its "plan.<step>.<field>" tensors,
// docs/model-format.md "Plan section") and its interpreter: one loop over the steps, each step
// kind implemented once, with the kernels the rest of the runtime uses (Dense, LayerNormRows,
// the decoders' angle functions). It knows no architecture and no encoding: the whole
// prediction (window -> angles) is the step list. The reader checks what the C++ reader
// (read_plan, lib/src/core/plan_program.cpp; read_data_plan_kernel, lib/src/data/plan_steps.cpp;
// read_plan_section, lib/src/io/model_plan.cpp) checks, so no step can read or write outside its
// buffer. Each buffer is its own array, made once per stream (PlanWorkspace): Run allocates nothing.
using System;
using System.Collections.Generic;

namespace HandRetarget
{
    internal enum PlanKind { Dense, Affine, LayerNorm, AddRows, Attention, Copy, ScaleShiftF64, CombineRows, DegreesFromSinCos, WrapDegrees, JointRotation }

    internal struct PlanRef
    {
        public int Buf, Off, Stride;
    }

    internal sealed class PlanStep
    {
        public PlanKind Kind;
        public PlanRef X, Y, R, K, V, Scratch;
        public bool HasResidual;
        public int Rows, Cols, Keys, Heads, In, Out;
        public Activation Act;
        public float Slope, Eps;
        public Dense Dense;
        public float[] C0, C1;        // affine scale, shift; layer_norm gamma, beta; add_rows table; combine_rows rows, shift
        public double[] Mul, Add;     // scale_shift_f64
        public int[] Column;          // degrees_from_sincos
        public bool[] SinCos;
        public RotationDecoder Rotation;  // rot6d_to_euler, quat_to_euler
    }

    internal sealed class PlanWorkspace
    {
        public float[][] Buffers;
        public readonly float[] Sums = new float[Dense.Panel];
        public readonly double[] Matrix = new double[9];
    }

    internal sealed class PlanProgram
    {
        public const int Version = 1;
        const long MaxTotalFloats = 1L << 24;
        const int MaxSteps = 1 << 16, MaxBuffers = 1 << 16;
        const long MaxKernelFloats = 1L << 20;

        public int InputFloats { get; private set; }
        public int OutputFloats { get { return sizes[output]; } }
        int[] sizes;
        int output;
        PlanStep[] steps;

        public PlanWorkspace CreateWorkspace()
        {
            var ws = new PlanWorkspace { Buffers = new float[sizes.Length][] };
            for (int b = 1; b < sizes.Length; ++b) ws.Buffers[b] = new float[sizes[b]];
            return ws;
        }

        // For tests: the last step's input (the scaled encoding a decode step reads) into dst.
        public float[] LastInput(PlanWorkspace ws, float[] dst)
        {
            PlanStep s = steps[steps.Length - 1];
            float[] src = s.X.Buf == 0 ? null : ws.Buffers[s.X.Buf];
            if (src != null) Array.Copy(src, s.X.Off, dst, 0, Math.Min(s.In, dst.Length));
            return dst;
        }

        // input: InputFloats (the window, oldest frame first) -> output: OutputFloats angles.
        public void Run(float[] input, float[] output, PlanWorkspace ws)
        {
            float[][] bufs = ws.Buffers;
            bufs[0] = input;
            float[] sums = ws.Sums;
            for (int si = 0; si < steps.Length; ++si)
            {
                PlanStep s = steps[si];
                float[] x = bufs[s.X.Buf];
                float[] y = bufs[s.Y.Buf];
                switch (s.Kind)
                {
                    case PlanKind.Dense:
                    {
                        float[] r = s.HasResidual ? bufs[s.R.Buf] : null;
                        for (int row = 0; row < s.Rows; ++row)
                        {
                            s.Dense.Run(x, s.X.Off + row * s.X.Stride, y, s.Y.Off + row * s.Y.Stride,
                                        r, s.HasResidual ? s.R.Off + row * s.R.Stride : 0, s.Act, s.Slope, sums);
                        }
                        break;
                    }
                    case PlanKind.Affine:
                        for (int row = 0; row < s.Rows; ++row)
                        {
                            int xo = s.X.Off + row * s.X.Stride, yo = s.Y.Off + row * s.Y.Stride;
                            for (int c = 0; c < s.Cols; ++c) y[yo + c] = x[xo + c] * s.C0[c] + s.C1[c];
                        }
                        break;
                    case PlanKind.LayerNorm:
                        Kernels.LayerNormRows(x, s.X.Off, s.Rows, s.Cols, s.C0, s.C1, s.Eps);
                        break;
                    case PlanKind.AddRows:
                    {
                        int n = s.Rows * s.Cols, o = s.X.Off;
                        for (int i = 0; i < n; ++i) x[o + i] += s.C0[i];
                        break;
                    }
                    case PlanKind.Attention:
                        Attention(s, x, bufs[s.K.Buf], bufs[s.V.Buf], y, bufs[s.Scratch.Buf]);
                        break;
                    case PlanKind.Copy:
                        for (int row = 0; row < s.Rows; ++row) Array.Copy(x, s.X.Off + row * s.X.Stride, y, s.Y.Off + row * s.Y.Stride, s.Cols);
                        break;
                    case PlanKind.ScaleShiftF64:
                    {
                        int xo = s.X.Off, yo = s.Y.Off;
                        for (int i = 0; i < s.In; ++i) y[yo + i] = (float)(x[xo + i] * s.Mul[i] + s.Add[i]);
                        break;
                    }
                    case PlanKind.CombineRows:
                    {
                        int xo = s.X.Off, yo = s.Y.Off, d = s.Out;
                        for (int j = 0; j < d; ++j) y[yo + j] = s.C1[j];
                        for (int c = 0; c < s.In; ++c)
                        {
                            float xc = x[xo + c];
                            int row = c * d;
                            for (int j = 0; j < d; ++j) y[yo + j] += xc * s.C0[row + j];
                        }
                        break;
                    }
                    case PlanKind.DegreesFromSinCos:
                    {
                        int xo = s.X.Off, yo = s.Y.Off;
                        for (int i = 0; i < s.Out; ++i)
                        {
                            int c = xo + s.Column[i];
                            double deg = s.SinCos[i] ? SinCosDecoder.Atan2Degrees(x[c], x[c + 1]) : AngleDecoder.WrapDegrees((double)x[c]);
                            y[yo + i] = AngleDecoder.WrapDegrees((float)deg);
                        }
                        break;
                    }
                    case PlanKind.WrapDegrees:
                    {
                        int xo = s.X.Off, yo = s.Y.Off;
                        for (int i = 0; i < s.Out; ++i) y[yo + i] = AngleDecoder.WrapDegrees(x[xo + i]);
                        break;
                    }
                    case PlanKind.JointRotation:
                        s.Rotation.DecodeAt(x, s.X.Off, y, s.Y.Off, ws.Matrix);
                        break;
                }
            }
            Array.Copy(bufs[this.output], 0, output, 0, sizes[this.output]);
            bufs[0] = null;
        }

        // Rows of q over s.Keys rows of k and v, per head (the C++ plan's attention).
        static void Attention(PlanStep s, float[] q, float[] k, float[] v, float[] o, float[] p)
        {
            int d = s.Cols, dh = d / s.Heads, keys = s.Keys, po = s.Scratch.Off;
            float scale = 1.0f / (float)Math.Sqrt(dh);
            for (int i = 0; i < s.Rows; ++i)
            {
                for (int hd = 0; hd < s.Heads; ++hd)
                {
                    int qo = s.X.Off + i * s.X.Stride + hd * dh;
                    float max = float.NegativeInfinity;
                    for (int j = 0; j < keys; ++j)
                    {
                        int ko = s.K.Off + j * s.K.Stride + hd * dh;
                        float dot = 0f;
                        for (int c = 0; c < dh; ++c) dot += q[qo + c] * k[ko + c];
                        float e = dot * scale;
                        p[po + j] = e;
                        if (e > max) max = e;
                    }
                    float sum = 0f;
                    for (int j = 0; j < keys; ++j)
                    {
                        float e = (float)Math.Exp(p[po + j] - max);
                        p[po + j] = e;
                        sum += e;
                    }
                    for (int j = 0; j < keys; ++j) p[po + j] /= sum;
                    int oo = s.Y.Off + i * s.Y.Stride + hd * dh;
                    for (int c = 0; c < dh; ++c) o[oo + c] = 0f;
                    for (int j = 0; j < keys; ++j)
                    {
                        int vo = s.V.Off + j * s.V.Stride + hd * dh;
                        float pj = p[po + j];
                        for (int c = 0; c < dh; ++c) o[oo + c] += pj * v[vo + c];
                    }
                }
            }
        }

        // ---- reading

        sealed class Reader
        {
            public string Name;
            public Dictionary<string, ModelTensor> Blobs;
            public HashSet<string> Used = new HashSet<string>(StringComparer.Ordinal);
            public int[] Sizes;
            public bool[] Written;

            public HandRetargetModelException Bad(string where, string what) { return new HandRetargetModelException(Name + ": header." + where + ": " + what); }

            public long Int(JsonValue obj, string key, long lo, long hi, string where)
            {
                JsonValue v = obj.Get(key);
                if (v == null) throw Bad(where, "missing field '" + key + "'");
                if (!v.IsInteger) throw Bad(where + "." + key, "expected an integer, got " + v.Dump());
                if (v.Integer < lo || v.Integer > hi) throw Bad(where + "." + key, v.Integer + " is outside [" + lo + ", " + hi + "]");
                return v.Integer;
            }

            public float Float(JsonValue obj, string key, string where)
            {
                JsonValue v = obj.Get(key);
                if (v == null) throw Bad(where, "missing field '" + key + "'");
                if (!v.IsNumber) throw Bad(where + "." + key, "expected a number, got " + v.Dump());
                double d = v.Number;
                if (double.IsNaN(d) || double.IsInfinity(d) || Math.Abs(d) > float.MaxValue) throw Bad(where + "." + key, v.Dump() + " is not a finite float32");
                return (float)d;
            }

            public JsonValue Array(JsonValue obj, string key, string where)
            {
                JsonValue a = obj.Get(key);
                if (a == null || !a.IsArray) throw Bad(where, "missing array '" + key + "'");
                if (a.Count < 1 || a.Count > MaxKernelFloats) throw Bad(where + "." + key, a.Count + " entries, expected 1 to " + MaxKernelFloats);
                return a;
            }

            public PlanRef Ref(JsonValue step, string key, long rows, long cols, string where)
            {
                string at = where + "." + key;
                JsonValue j = step.Get(key);
                if (j == null) throw Bad(where, "missing field '" + key + "'");
                if (!j.IsArray || j.Count != 3) throw Bad(at, "expected [buffer, offset, stride], got " + j.Dump());
                for (int i = 0; i < 3; ++i)
                    if (!j[i].IsInteger) throw Bad(at, "expected [buffer, offset, stride] integers, got " + j.Dump());
                long buf = j[0].Integer, off = j[1].Integer, stride = j[2].Integer;
                if (buf < 0 || buf >= Sizes.Length) throw Bad(at, "buffer " + buf + " does not exist (the plan has " + Sizes.Length + " buffers)");
                long size = Sizes[buf];
                if (off < 0 || off > size || stride < cols || stride > size)
                    throw Bad(at, "offset " + off + " or stride " + stride + " out of range for a [" + rows + "," + cols + "] block of buffer " + buf + " (" + size + " floats)");
                long end = off + (rows - 1) * stride + cols;
                if (end > size)
                    throw Bad(at, "a [" + rows + "," + cols + "] block at offset " + off + " with stride " + stride + " ends at float " + end + ", past buffer " + buf + " (" + size + " floats)");
                return new PlanRef { Buf = (int)buf, Off = (int)off, Stride = (int)stride };
            }

            public void Reads(PlanRef r, string key, string where)
            {
                if (!Written[r.Buf]) throw Bad(where + "." + key, "reads buffer " + r.Buf + " before any step has written it");
            }

            public void Writes(PlanRef r, string key, string where)
            {
                if (r.Buf == 0) throw Bad(where + "." + key, "writes buffer 0, the plan's input");
                Written[r.Buf] = true;
            }

            public void Distinct(PlanRef o, string okey, string where, params object[] ins)
            {
                for (int i = 0; i < ins.Length; i += 2)
                {
                    if (ins[i] == null) continue;
                    var r = (PlanRef)ins[i];
                    if (r.Buf == o.Buf)
                        throw Bad(where + "." + okey, "is buffer " + o.Buf + ", which the step also reads as '" + (string)ins[i + 1] + "': the output must be a buffer of its own");
                }
            }

            public float[] Blob(string baseName, string field, long rows, long cols, string where)
            {
                ModelTensor t = Find(baseName + field, where);
                if (t.Rows != rows || t.Cols != cols)
                    throw Bad(where, "tensor '" + t.Name + "' is [" + t.Rows + "," + t.Cols + "], the step needs [" + rows + "," + cols + "]");
                return t.Values;
            }

            public ModelTensor Find(string name, string where)
            {
                ModelTensor t;
                if (!Blobs.TryGetValue(name, out t)) throw Bad(where, "missing tensor '" + name + "'");
                Used.Add(name);
                return t;
            }
        }

        // plan: the header's "plan"; tensors: the file's (the "plan." ones are read); the plan must
        // map inputFloats to outputFloats.
        public static PlanProgram Read(JsonValue plan, List<ModelTensor> tensors, string name, int inputFloats, int outputFloats, HandRetargetKernel kernel)
        {
            var rd = new Reader { Name = name, Blobs = new Dictionary<string, ModelTensor>(StringComparer.Ordinal) };
            foreach (ModelTensor t in tensors)
            {
                if (!t.Name.StartsWith("plan.", StringComparison.Ordinal)) continue;
                if (rd.Blobs.ContainsKey(t.Name)) throw new HandRetargetModelException(name + ": tensor '" + t.Name + "' appears twice");
                rd.Blobs.Add(t.Name, t);
            }
            if (plan == null) throw new HandRetargetModelException(name + ": header.plan: missing (a format version 3 file holds its plan)");
            const string top = "plan";
            if (!plan.IsObject) throw rd.Bad(top, "expected an object, got " + plan.Dump());
            long version = rd.Int(plan, "version", 0, int.MaxValue, top);
            if (version != Version)
                throw rd.Bad(top + ".version", version + ", this runtime reads plan version " + Version + (version > Version ? " (written by a newer handretarget?)" : ""));
            var p = new PlanProgram();
            p.InputFloats = (int)rd.Int(plan, "input", 1, MaxTotalFloats, top);
            JsonValue buffers = plan.Get("buffers");
            if (buffers == null || !buffers.IsArray) throw rd.Bad(top, "missing array 'buffers'");
            if (buffers.Count < 2 || buffers.Count > MaxBuffers) throw rd.Bad(top + ".buffers", buffers.Count + " buffers, expected 2 to " + MaxBuffers);
            p.sizes = new int[buffers.Count];
            long total = 0;
            for (int b = 0; b < buffers.Count; ++b)
            {
                string at = top + ".buffers[" + b + "]";
                if (!buffers[b].IsInteger) throw rd.Bad(at, "expected an integer, got " + buffers[b].Dump());
                long n = buffers[b].Integer;
                if (n < 1 || n > MaxTotalFloats || total + n > MaxTotalFloats)
                    throw rd.Bad(at, n + " floats: each buffer needs 1 or more and all together at most " + MaxTotalFloats);
                total += n;
                p.sizes[b] = (int)n;
            }
            if (p.sizes[0] != p.InputFloats) throw rd.Bad(top + ".buffers[0]", p.sizes[0] + " floats, but the input has " + p.InputFloats);
            p.output = (int)rd.Int(plan, "output_buffer", 1, p.sizes.Length - 1, top);
            JsonValue steps = plan.Get("steps");
            if (steps == null || !steps.IsArray) throw rd.Bad(top, "missing array 'steps'");
            if (steps.Count < 1 || steps.Count > MaxSteps) throw rd.Bad(top + ".steps", steps.Count + " steps, expected 1 to " + MaxSteps);
            rd.Sizes = p.sizes;
            rd.Written = new bool[p.sizes.Length];
            rd.Written[0] = true;
            p.steps = new PlanStep[steps.Count];
            for (int i = 0; i < steps.Count; ++i) p.steps[i] = ReadStep(rd, steps[i], i, kernel);
            if (!rd.Written[p.output]) throw rd.Bad(top + ".output_buffer", "no step writes buffer " + p.output);
            foreach (string blob in rd.Blobs.Keys)
                if (!rd.Used.Contains(blob)) throw new HandRetargetModelException(name + ": tensor '" + blob + "' is not read by any plan step");
            if (p.InputFloats != inputFloats || p.OutputFloats != outputFloats)
            {
                throw new HandRetargetModelException(name + ": header.plan maps " + p.InputFloats + " inputs to " + p.OutputFloats +
                                                     " outputs; the model takes " + inputFloats + " and the layout has " + outputFloats + " angles");
            }
            return p;
        }

        static PlanStep ReadStep(Reader rd, JsonValue j, int i, HandRetargetKernel kernel)
        {
            const long max = MaxTotalFloats;
            string where = "plan.steps[" + i + "]";
            if (!j.IsObject) throw rd.Bad(where, "expected an object, got " + j.Dump());
            JsonValue kindValue = j.Get("kind");
            if (kindValue == null || !kindValue.IsString) throw rd.Bad(where, "missing string field 'kind'");
            string kind = kindValue.String;
            string blobBase = "plan." + i + ".";
            var s = new PlanStep();
            if (kind == "dense")
            {
                s.Kind = PlanKind.Dense;
                s.Rows = (int)rd.Int(j, "rows", 1, max, where);
                ModelTensor w = rd.Find(blobBase + "weight", where);
                if (w.Rows < 1 || w.Cols < 1) throw rd.Bad(where, "tensor '" + w.Name + "' is empty");
                s.Cols = w.Cols;
                int outs = w.Rows;
                s.X = rd.Ref(j, "x", s.Rows, s.Cols, where);
                rd.Reads(s.X, "x", where);
                if (j.Has("residual"))
                {
                    s.HasResidual = true;
                    s.R = rd.Ref(j, "residual", s.Rows, outs, where);
                    rd.Reads(s.R, "residual", where);
                }
                s.Y = rd.Ref(j, "y", s.Rows, outs, where);
                rd.Distinct(s.Y, "y", where, s.X, "x", s.HasResidual ? (object)s.R : null, "residual");
                rd.Writes(s.Y, "y", where);
                JsonValue act = j.Get("act");
                if (act == null || !act.IsString) throw rd.Bad(where, "missing string field 'act'");
                if (act.String == "none") s.Act = Activation.None;
                else if (act.String == "leaky_relu") s.Act = Activation.LeakyRelu;
                else if (act.String == "gelu") s.Act = Activation.Gelu;
                else throw rd.Bad(where + ".act", act.Dump() + " is not one of none, leaky_relu, gelu");
                s.Slope = rd.Float(j, "slope", where);
                float[] bias = rd.Blob(blobBase, "bias", 1, outs, where);
                s.Dense = new Dense(Dense.ToDouble(w.Values), Dense.ToDouble(bias), outs, s.Cols, kernel);
            }
            else if (kind == "affine" || kind == "copy")
            {
                s.Kind = kind == "affine" ? PlanKind.Affine : PlanKind.Copy;
                s.Rows = (int)rd.Int(j, "rows", 1, max, where);
                s.Cols = (int)rd.Int(j, "cols", 1, max, where);
                s.X = rd.Ref(j, "x", s.Rows, s.Cols, where);
                rd.Reads(s.X, "x", where);
                s.Y = rd.Ref(j, "y", s.Rows, s.Cols, where);
                rd.Distinct(s.Y, "y", where, s.X, "x");
                rd.Writes(s.Y, "y", where);
                if (s.Kind == PlanKind.Affine)
                {
                    s.C0 = rd.Blob(blobBase, "scale", 1, s.Cols, where);
                    s.C1 = rd.Blob(blobBase, "shift", 1, s.Cols, where);
                }
            }
            else if (kind == "layer_norm" || kind == "add_rows")
            {
                s.Kind = kind == "layer_norm" ? PlanKind.LayerNorm : PlanKind.AddRows;
                s.Rows = (int)rd.Int(j, "rows", 1, max, where);
                s.Cols = (int)rd.Int(j, "cols", 1, max, where);
                s.X = rd.Ref(j, "x", s.Rows, s.Cols, where);
                if (s.Rows > 1 && s.X.Stride != s.Cols)
                    throw rd.Bad(where + ".x", "an in-place step needs contiguous rows (stride " + s.X.Stride + ", cols " + s.Cols + ")");
                rd.Reads(s.X, "x", where);
                rd.Writes(s.X, "x", where);
                s.Y = s.X;
                if (s.Kind == PlanKind.LayerNorm)
                {
                    s.Eps = rd.Float(j, "eps", where);
                    if (!(s.Eps > 0f)) throw rd.Bad(where + ".eps", j.Get("eps").Dump() + " must be > 0");
                    s.C0 = rd.Blob(blobBase, "gamma", 1, s.Cols, where);
                    s.C1 = rd.Blob(blobBase, "beta", 1, s.Cols, where);
                }
                else
                {
                    s.C0 = rd.Blob(blobBase, "table", s.Rows, s.Cols, where);
                }
            }
            else if (kind == "attention")
            {
                s.Kind = PlanKind.Attention;
                s.Rows = (int)rd.Int(j, "rows", 1, max, where);
                s.Keys = (int)rd.Int(j, "keys", 1, max, where);
                s.Cols = (int)rd.Int(j, "cols", 1, max, where);
                s.Heads = (int)rd.Int(j, "heads", 1, s.Cols, where);
                if (s.Cols % s.Heads != 0) throw rd.Bad(where + ".heads", s.Heads + " does not divide cols " + s.Cols);
                s.X = rd.Ref(j, "q", s.Rows, s.Cols, where);
                s.K = rd.Ref(j, "k", s.Keys, s.Cols, where);
                s.V = rd.Ref(j, "v", s.Keys, s.Cols, where);
                rd.Reads(s.X, "q", where);
                rd.Reads(s.K, "k", where);
                rd.Reads(s.V, "v", where);
                s.Y = rd.Ref(j, "y", s.Rows, s.Cols, where);
                s.Scratch = rd.Ref(j, "scratch", 1, s.Keys, where);
                rd.Distinct(s.Y, "y", where, s.X, "q", s.K, "k", s.V, "v", s.Scratch, "scratch");
                rd.Distinct(s.Scratch, "scratch", where, s.X, "q", s.K, "k", s.V, "v");
                rd.Writes(s.Y, "y", where);
                rd.Writes(s.Scratch, "scratch", where);
            }
            else
            {
                ReadKernel(rd, j, kind, s, blobBase, where);
                s.Rows = 1;
                s.Cols = s.In;
                s.X = rd.Ref(j, "x", 1, s.In, where);
                rd.Reads(s.X, "x", where);
                s.Y = rd.Ref(j, "y", 1, s.Out, where);
                rd.Distinct(s.Y, "y", where, s.X, "x");
                rd.Writes(s.Y, "y", where);
            }
            return s;
        }

        // The data layer's step kinds (lib/src/data/plan_steps.cpp): their fields, input and output sizes.
        static void ReadKernel(Reader rd, JsonValue j, string kind, PlanStep s, string blobBase, string where)
        {
            if (kind == "scale_shift_f64")
            {
                s.Kind = PlanKind.ScaleShiftF64;
                s.Mul = Doubles(rd, j, "mul", where);
                s.Add = Doubles(rd, j, "add", where);
                if (s.Mul.Length != s.Add.Length) throw rd.Bad(where, "'mul' has " + s.Mul.Length + " entries, 'add' " + s.Add.Length);
                s.In = s.Out = s.Mul.Length;
            }
            else if (kind == "combine_rows")
            {
                s.Kind = PlanKind.CombineRows;
                s.In = (int)rd.Int(j, "k", 1, MaxKernelFloats, where);
                s.Out = (int)rd.Int(j, "d", 1, MaxKernelFloats, where);
                s.C0 = rd.Blob(blobBase, "rows", s.In, s.Out, where);
                s.C1 = rd.Blob(blobBase, "shift", 1, s.Out, where);
            }
            else if (kind == "degrees_from_sincos")
            {
                s.Kind = PlanKind.DegreesFromSinCos;
                s.In = (int)rd.Int(j, "n_encoded", 1, MaxKernelFloats, where);
                JsonValue column = rd.Array(j, "column", where), mode = rd.Array(j, "sincos", where);
                if (column.Count != mode.Count) throw rd.Bad(where, "'column' has " + column.Count + " entries, 'sincos' " + mode.Count);
                s.Out = column.Count;
                s.Column = new int[column.Count];
                s.SinCos = new bool[column.Count];
                for (int i = 0; i < column.Count; ++i)
                {
                    string at = "[" + i + "]";
                    if (!mode[i].IsInteger || (mode[i].Integer != 0 && mode[i].Integer != 1))
                        throw rd.Bad(where + ".sincos" + at, mode[i].Dump() + " is not 0 (degrees) or 1 (sin, cos)");
                    s.SinCos[i] = mode[i].Integer == 1;
                    long last = s.In - 1 - mode[i].Integer;
                    if (!column[i].IsInteger || column[i].Integer < 0 || column[i].Integer > last)
                        throw rd.Bad(where + ".column" + at, column[i].Dump() + " is not a column in [0, " + last + "] of the " + s.In + " inputs");
                    s.Column[i] = (int)column[i].Integer;
                }
            }
            else if (kind == "wrap_degrees")
            {
                s.Kind = PlanKind.WrapDegrees;
                s.In = s.Out = (int)rd.Int(j, "n", 1, MaxKernelFloats, where);
            }
            else if (kind == "rot6d_to_euler" || kind == "quat_to_euler")
            {
                s.Kind = PlanKind.JointRotation;
                int joints = (int)rd.Int(j, "joints", 1, MaxKernelFloats / 6, where);
                s.Rotation = kind == "rot6d_to_euler" ? (RotationDecoder)new Rot6dDecoder(joints) : new QuatDecoder(joints);
                s.In = s.Rotation.EncodedCount;
                s.Out = 3 * joints;
            }
            else
            {
                throw rd.Bad(where + ".kind", j.Get("kind").Dump() + " is not a step kind this runtime knows");
            }
        }

        static double[] Doubles(Reader rd, JsonValue j, string key, string where)
        {
            JsonValue a = rd.Array(j, key, where);
            var d = new double[a.Count];
            for (int i = 0; i < a.Count; ++i)
            {
                string at = where + "." + key + "[" + i + "]";
                if (!a[i].IsNumber) throw rd.Bad(at, "expected a number, got " + a[i].Dump());
                double v = a[i].Number;
                if (double.IsNaN(v) || double.IsInfinity(v) || Math.Abs(v) > float.MaxValue) throw rd.Bad(at, a[i].Dump() + " is outside float32's range");
                d[i] = v;
            }
            return d;
        }
    }
}
