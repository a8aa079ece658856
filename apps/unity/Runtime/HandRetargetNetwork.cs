// The forward pass of the trained networks for one window of glove frames, in eval mode, as the
// C++ inference plans compute it (each layer's lower_plan in lib/src/nn/ and lib/src/models/),
// for model files of format versions 1 and 2 (a version-3 file runs its stored plan,
// HandRetargetPlan.cs, which uses this file's Dense and LayerNormRows kernels):
// - FCNN: Linear + LeakyReLU per hidden layer; eval BatchNorm (after the activation) folded into
//   the next Linear as W diag(s), b + W t with s = gamma / sqrt(var + 1e-5), t = beta - mean s;
//   Dropout is the identity.
// - Transformer: per frame Linear GELU Linear LayerNorm, + sinusoidal positions; post-norm
//   encoder layers x = LN1(x + MHA(x)), x = LN2(x + W2 GELU(W1 x)); the newest frame's row feeds
//   the per-finger heads Linear GELU Linear, concatenated, then the optional synergy Linear.
//   Exact shortcuts: at T = 1 softmax over one key is 1, so attention is out_proj(V x), folded
//   into one layer; the last layer computes queries, attention and feed-forward for the newest
//   row only (keys and values for all rows).
// GELU is exact-form 0.5 x (1 + erf(x / sqrt 2)) with Eigen's float erf (the rational
// approximation the C++ build uses); LayerNorm has eps 1e-5 and the biased variance.
//
// Weights are immutable after construction and shared by every stream; all scratch memory lives
// in a Workspace made once per stream, so Run allocates nothing. Dense layers are stored in
// panels of 16 outputs, input-major inside a panel, so the inner loop reads the weights in
// order and keeps 16 independent sums: either as System.Numerics.Vector4 (SIMD under Mono's JIT)
// or as plain floats (the reference path; define HANDRETARGET_NO_VECTOR4 to build without
// System.Numerics).
using System;
#if !HANDRETARGET_NO_VECTOR4
using System.Numerics;
#endif

namespace HandRetarget
{
    // Which inner loop the dense layers use.
    public enum HandRetargetKernel
    {
        Vector4,  // System.Numerics.Vector4 sums (the default where compiled in)
        Plain     // scalar float sums
    }

    internal enum Activation { None, LeakyRelu, Gelu }

    internal static class Kernels
    {
#if HANDRETARGET_NO_VECTOR4
        public static readonly bool HasVector4 = false;
#else
        public static readonly bool HasVector4 = true;
#endif

        const float InvSqrt2 = 0.70710678118654752f;

        // Eigen's generic_fast_erf_float: a 13/8-degree rational interpolant, accurate to a
        // couple of ulp on [-4, 4], outside of which erf is +-1 in float.
        public static float Erf(float a)
        {
            float x = a > 4f ? 4f : a < -4f ? -4f : a;
            float x2 = x * x;
            float p = x2 * -2.72614225801306e-10f + 2.77068142495902e-08f;
            p = x2 * p + -2.10102402082508e-06f;
            p = x2 * p + -5.69250639462346e-05f;
            p = x2 * p + -7.34990630326855e-04f;
            p = x2 * p + -2.95459980854025e-03f;
            p = x2 * p + -1.60960333262415e-02f;
            p = x * p;
            float q = x2 * -1.45660718464996e-05f + -2.13374055278905e-04f;
            q = x2 * q + -1.68282697438203e-03f;
            q = x2 * q + -7.37332916720468e-03f;
            q = x2 * q + -1.42647390514189e-02f;
            return p / q;
        }

        public static float Gelu(float x) { return 0.5f * x * (1.0f + Erf(x * InvSqrt2)); }

        // LayerNorm in place over rows rows of width n starting at x[at] (the biased variance).
        public static void LayerNormRows(float[] x, int at, int rows, int n, float[] gamma, float[] beta, float eps = 1e-5f)
        {
            for (int r = 0; r < rows; ++r)
            {
                int o = at + r * n;
                float sum = 0f;
                for (int i = 0; i < n; ++i) sum += x[o + i];
                float mu = sum / n;
                float sq = 0f;
                for (int i = 0; i < n; ++i)
                {
                    float d = x[o + i] - mu;
                    x[o + i] = d;
                    sq += d * d;
                }
                float rstd = 1.0f / (float)Math.Sqrt(sq / n + eps);
                for (int i = 0; i < n; ++i) x[o + i] = x[o + i] * rstd * gamma[i] + beta[i];
            }
        }
    }

    // y = act(W x + b [+ res]) for one row. W is [Out, In].
    internal sealed class Dense
    {
        public const int Panel = 16;
        public readonly int In, Out;
        readonly int panels;
        readonly float[] bias;  // padded to panels * Panel
        readonly float[] wp;    // Plain: [panel][input][16]
#if !HANDRETARGET_NO_VECTOR4
        readonly Vector4[] wv;  // Vector4: the same layout, 4 vectors per input
#endif

        // w: [outs, ins] row-major (float or double values), b: outs values or null.
        public Dense(double[] w, double[] b, int outs, int ins, HandRetargetKernel kernel)
        {
            In = ins;
            Out = outs;
            panels = (outs + Panel - 1) / Panel;
            bias = new float[panels * Panel];
            if (b != null) for (int o = 0; o < outs; ++o) bias[o] = (float)b[o];
            var packed = new float[panels * Panel * ins];
            for (int o = 0; o < outs; ++o)
            {
                int p = o / Panel, k = o % Panel;
                for (int i = 0; i < ins; ++i) packed[(p * ins + i) * Panel + k] = (float)w[o * ins + i];
            }
#if !HANDRETARGET_NO_VECTOR4
            if (kernel == HandRetargetKernel.Vector4)
            {
                wv = new Vector4[packed.Length / 4];
                for (int j = 0; j < wv.Length; ++j) wv[j] = new Vector4(packed[4 * j], packed[4 * j + 1], packed[4 * j + 2], packed[4 * j + 3]);
                return;
            }
#endif
            wp = packed;
        }

        public static double[] ToDouble(float[] v)
        {
            var d = new double[v.Length];
            for (int i = 0; i < v.Length; ++i) d[i] = v[i];
            return d;
        }

        // x[xo .. xo + In) -> y[yo .. yo + Out); res (may be null) is added before the
        // activation, read at res[ro ..]. sums: the caller's 16-float scratch.
        public void Run(float[] x, int xo, float[] y, int yo, float[] res, int ro, Activation act, float slope, float[] sums)
        {
            for (int p = 0; p < panels; ++p)
            {
#if !HANDRETARGET_NO_VECTOR4
                if (wv != null) PanelVector4(p, x, xo, sums);
                else
#endif
                PanelPlain(p, x, xo, sums);
                int o = p * Panel;
                int n = Math.Min(Panel, Out - o);
                for (int k = 0; k < n; ++k)
                {
                    float v = sums[k] + bias[o + k];
                    if (res != null) v += res[ro + o + k];
                    if (act == Activation.LeakyRelu) v = v > 0f ? v : v * slope;
                    else if (act == Activation.Gelu) v = Kernels.Gelu(v);
                    y[yo + o + k] = v;
                }
            }
        }

        void PanelPlain(int p, float[] x, int xo, float[] sums)
        {
            float s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0, s6 = 0, s7 = 0;
            float s8 = 0, s9 = 0, s10 = 0, s11 = 0, s12 = 0, s13 = 0, s14 = 0, s15 = 0;
            float[] w = wp;
            int j = p * In * Panel;
            int end = xo + In;
            for (int i = xo; i < end; ++i)
            {
                float xi = x[i];
                s0 += w[j] * xi; s1 += w[j + 1] * xi; s2 += w[j + 2] * xi; s3 += w[j + 3] * xi;
                s4 += w[j + 4] * xi; s5 += w[j + 5] * xi; s6 += w[j + 6] * xi; s7 += w[j + 7] * xi;
                s8 += w[j + 8] * xi; s9 += w[j + 9] * xi; s10 += w[j + 10] * xi; s11 += w[j + 11] * xi;
                s12 += w[j + 12] * xi; s13 += w[j + 13] * xi; s14 += w[j + 14] * xi; s15 += w[j + 15] * xi;
                j += Panel;
            }
            sums[0] = s0; sums[1] = s1; sums[2] = s2; sums[3] = s3;
            sums[4] = s4; sums[5] = s5; sums[6] = s6; sums[7] = s7;
            sums[8] = s8; sums[9] = s9; sums[10] = s10; sums[11] = s11;
            sums[12] = s12; sums[13] = s13; sums[14] = s14; sums[15] = s15;
        }

#if !HANDRETARGET_NO_VECTOR4
        // Two inputs per step into two sets of sums: 8 independent chains hide the add latency
        // (under Mono 6.8 the FCNN's median Predict went from 56 to 43 us with it, RuntimeTiming.cs).
        void PanelVector4(int p, float[] x, int xo, float[] sums)
        {
            Vector4 a0 = Vector4.Zero, a1 = Vector4.Zero, a2 = Vector4.Zero, a3 = Vector4.Zero;
            Vector4 b0 = Vector4.Zero, b1 = Vector4.Zero, b2 = Vector4.Zero, b3 = Vector4.Zero;
            Vector4[] w = wv;
            int j = p * In * 4;
            int end = xo + In;
            int i = xo;
            for (; i + 1 < end; i += 2)
            {
                var xa = new Vector4(x[i]);
                var xb = new Vector4(x[i + 1]);
                a0 += w[j] * xa;
                a1 += w[j + 1] * xa;
                a2 += w[j + 2] * xa;
                a3 += w[j + 3] * xa;
                b0 += w[j + 4] * xb;
                b1 += w[j + 5] * xb;
                b2 += w[j + 6] * xb;
                b3 += w[j + 7] * xb;
                j += 8;
            }
            if (i < end)
            {
                var xa = new Vector4(x[i]);
                a0 += w[j] * xa;
                a1 += w[j + 1] * xa;
                a2 += w[j + 2] * xa;
                a3 += w[j + 3] * xa;
            }
            (a0 + b0).CopyTo(sums, 0);
            (a1 + b1).CopyTo(sums, 4);
            (a2 + b2).CopyTo(sums, 8);
            (a3 + b3).CopyTo(sums, 12);
        }
#endif
    }

    internal abstract class Network
    {
        public int InputSize { get; protected set; }   // 4 * context
        public int OutputSize { get; protected set; }
        public abstract Workspace CreateWorkspace();
        // x: InputSize floats (the window, oldest frame first) -> y: OutputSize floats.
        public abstract void Run(float[] x, float[] y, Workspace ws);
    }

    internal class Workspace
    {
        public readonly float[] Sums = new float[Dense.Panel];
    }

    internal sealed class FcnnNetwork : Network
    {
        readonly Dense[] layers;  // hidden layers, then the output layer
        readonly float slope;
        readonly int width;

        sealed class Buffers : Workspace
        {
            public float[] A, B;
        }

        // hidden: per hidden layer its weight [h, in], bias [h] and, for "batchnorm", the four
        // BatchNorm vectors (else null).
        public FcnnNetwork(int inputs, FcnnLayerWeights[] hidden, double[] outW, double[] outB, int outputs, float leakySlope, HandRetargetKernel kernel)
        {
            InputSize = inputs;
            OutputSize = outputs;
            slope = leakySlope;
            layers = new Dense[hidden.Length + 1];
            int ins = inputs;
            double[] s = null, t = null;  // the previous block's pending BatchNorm affine
            for (int i = 0; i <= hidden.Length; ++i)
            {
                bool last = i == hidden.Length;
                double[] w = last ? outW : hidden[i].Weight;
                double[] b = last ? outB : hidden[i].Bias;
                int outs = last ? outputs : hidden[i].Size;
                if (s != null)
                {
                    // W (a s + t) + b = (W diag(s)) a + (W t + b)
                    w = (double[])w.Clone();
                    b = (double[])b.Clone();
                    for (int o = 0; o < outs; ++o)
                    {
                        double acc = 0;
                        for (int k = 0; k < ins; ++k)
                        {
                            acc += w[o * ins + k] * t[k];
                            w[o * ins + k] *= s[k];
                        }
                        b[o] += acc;
                    }
                    s = t = null;
                }
                layers[i] = new Dense(w, b, outs, ins, kernel);
                width = Math.Max(width, outs);
                if (!last && hidden[i].NormWeight != null)
                {
                    FcnnLayerWeights h = hidden[i];
                    s = new double[outs];
                    t = new double[outs];
                    for (int k = 0; k < outs; ++k)
                    {
                        s[k] = h.NormWeight[k] / Math.Sqrt(h.RunningVar[k] + (double)1e-5f);
                        t[k] = h.NormBias[k] - h.RunningMean[k] * s[k];
                    }
                }
                ins = outs;
            }
        }

        public override Workspace CreateWorkspace()
        {
            return new Buffers { A = new float[width], B = new float[width] };
        }

        public override void Run(float[] x, float[] y, Workspace ws)
        {
            var buf = (Buffers)ws;
            float[] cur = x, next = buf.A, spare = buf.B;
            int hidden = layers.Length - 1;
            for (int i = 0; i < hidden; ++i)
            {
                layers[i].Run(cur, 0, next, 0, null, 0, Activation.LeakyRelu, slope, ws.Sums);
                cur = next;
                next = spare;
                spare = cur;  // the buffer just written; next is now the other one
            }
            layers[hidden].Run(cur, 0, y, 0, null, 0, Activation.None, 0f, ws.Sums);
        }
    }

    internal sealed class FcnnLayerWeights
    {
        public int Size;
        public double[] Weight, Bias;                                  // [Size, in], [Size]
        public double[] NormWeight, NormBias, RunningMean, RunningVar;  // [Size] each, or null
    }

    internal sealed class TransformerWeights
    {
        public int DModel, Heads, Ff, EmbedHidden, HeadHidden, Context, SynergyOutputs;
        public int[] FingerSizes;
        public Func<string, double[]> Tensor;  // by parameter name (transformer.h)
        public int Layers;
    }

    internal sealed class TransformerNetwork : Network
    {
        sealed class Layer
        {
            public Dense Q, K, V, O;  // T > 1
            public Dense VO;          // T = 1: out_proj after V, folded
            public Dense Ff1, Ff2;
            public float[] G1, B1, G2, B2;
        }

        readonly int seq, d, heads, ffMax;
        // Frames embedded: all seq, or without encoder layers the newest alone (nothing reads
        // the others' rows), so that no buffer grows with the context unless a layer's
        // weights, which the file holds, grow with d_model too.
        readonly int firstFrame, rows0;
        readonly Dense embed1, embed2;
        readonly float[] embedGamma, embedBeta;
        readonly float[] positions;  // [rows0, d]: frames firstFrame .. seq-1
        readonly Layer[] layers;
        readonly Dense heads1;       // every head's first layer stacked: they read the same row
        readonly Dense[] heads2;
        readonly int[] headRows;
        readonly int concat;
        readonly Dense synergy;      // null: none

        sealed class Buffers : Workspace
        {
            public float[] X, H, Q, K, V, Att, Ff, E, P, HeadHidden, Concat;
        }

        static float[] ToFloat(double[] v)
        {
            var f = new float[v.Length];
            for (int i = 0; i < v.Length; ++i) f[i] = (float)v[i];
            return f;
        }

        public TransformerNetwork(TransformerWeights m, int outputs, HandRetargetKernel kernel)
        {
            seq = m.Context;
            d = m.DModel;
            heads = m.Heads;
            InputSize = 4 * seq;
            OutputSize = outputs;
            Func<string, double[]> T = m.Tensor;
            embed1 = new Dense(T("embed.0.weight"), T("embed.0.bias"), m.EmbedHidden, 4, kernel);
            embed2 = new Dense(T("embed.2.weight"), T("embed.2.bias"), d, m.EmbedHidden, kernel);
            embedGamma = ToFloat(T("embed.3.weight"));
            embedBeta = ToFloat(T("embed.3.bias"));
            firstFrame = m.Layers == 0 ? seq - 1 : 0;
            rows0 = seq - firstFrame;
            positions = SinusoidalPositions(firstFrame, seq, d);
            layers = new Layer[m.Layers];
            for (int li = 0; li < m.Layers; ++li)
            {
                string pre = "encoder.layers." + li + ".";
                var l = new Layer();
                double[] wo = T(pre + "self_attn.out_proj.weight"), bo = T(pre + "self_attn.out_proj.bias");
                double[] wv = T(pre + "self_attn.wv"), bv = T(pre + "self_attn.bv");
                if (seq == 1)
                {
                    // W = Wo Wv, b = Wo bv + bo
                    var w = new double[d * d];
                    var b = new double[d];
                    for (int r = 0; r < d; ++r)
                    {
                        double acc = bo[r];
                        for (int k = 0; k < d; ++k)
                        {
                            double wrk = wo[r * d + k];
                            acc += wrk * bv[k];
                            for (int c = 0; c < d; ++c) w[r * d + c] += wrk * wv[k * d + c];
                        }
                        b[r] = acc;
                    }
                    l.VO = new Dense(w, b, d, d, kernel);
                }
                else
                {
                    l.Q = new Dense(T(pre + "self_attn.wq"), T(pre + "self_attn.bq"), d, d, kernel);
                    l.K = new Dense(T(pre + "self_attn.wk"), T(pre + "self_attn.bk"), d, d, kernel);
                    l.V = new Dense(wv, bv, d, d, kernel);
                    l.O = new Dense(wo, bo, d, d, kernel);
                }
                l.Ff1 = new Dense(T(pre + "linear1.weight"), T(pre + "linear1.bias"), m.Ff, d, kernel);
                l.Ff2 = new Dense(T(pre + "linear2.weight"), T(pre + "linear2.bias"), d, m.Ff, kernel);
                l.G1 = ToFloat(T(pre + "norm1.weight"));
                l.B1 = ToFloat(T(pre + "norm1.bias"));
                l.G2 = ToFloat(T(pre + "norm2.weight"));
                l.B2 = ToFloat(T(pre + "norm2.bias"));
                layers[li] = l;
            }
            ffMax = Math.Max(m.Ff, 1);
            int fingers = m.FingerSizes.Length;
            int hidden = fingers * m.HeadHidden;
            var w1 = new double[hidden * d];
            var b1 = new double[hidden];
            heads2 = new Dense[fingers];
            headRows = new int[fingers];
            for (int f = 0; f < fingers; ++f)
            {
                string pre = "heads." + f + ".mlp.";
                Array.Copy(T(pre + "0.weight"), 0, w1, f * m.HeadHidden * d, m.HeadHidden * d);
                Array.Copy(T(pre + "0.bias"), 0, b1, f * m.HeadHidden, m.HeadHidden);
                headRows[f] = f * m.HeadHidden;
                heads2[f] = new Dense(T(pre + "2.weight"), T(pre + "2.bias"), m.FingerSizes[f], m.HeadHidden, kernel);
                concat += m.FingerSizes[f];
            }
            heads1 = new Dense(w1, b1, hidden, d, kernel);
            if (m.SynergyOutputs > 0) synergy = new Dense(T("synergy.weight"), T("synergy.bias"), m.SynergyOutputs, concat, kernel);
        }

        // Rows first..seq-1 of the [seq, d] table: column 2i = sin(t / 10000^(2i/d)), 2i+1 = cos;
        // float arithmetic in torch's order as sinusoidal_positions (models/transformer.cpp).
        static float[] SinusoidalPositions(int first, int seq, int d)
        {
            var pe = new float[(seq - first) * d];
            float k = -(float)Math.Log(10000.0) / d;
            for (int i = 0; 2 * i < d; ++i)
            {
                float div = (float)Math.Exp((float)(2 * i) * k);
                for (int t = first; t < seq; ++t)
                {
                    float a = t * div;
                    int o = (t - first) * d;
                    pe[o + 2 * i] = (float)Math.Sin(a);
                    if (2 * i + 1 < d) pe[o + 2 * i + 1] = (float)Math.Cos(a);
                }
            }
            return pe;
        }

        // Sized by what Run uses: the attention buffers only with encoder layers and T > 1, the
        // embedding's and feed-forward's hidden rows one at a time.
        public override Workspace CreateWorkspace()
        {
            int n = rows0 * d;
            int att = layers.Length > 0 && seq > 1 ? n : 0;
            return new Buffers
            {
                X = new float[n], H = new float[att], Q = new float[att], K = new float[att], V = new float[att],
                Att = new float[layers.Length > 0 ? n : 0], Ff = new float[layers.Length > 0 ? ffMax : 0], E = new float[embed1.Out], P = new float[seq],
                HeadHidden = new float[heads1.Out], Concat = new float[concat]
            };
        }

        public override void Run(float[] x, float[] y, Workspace ws)
        {
            var b = (Buffers)ws;
            float[] sums = ws.Sums;
            for (int t = firstFrame; t < seq; ++t)
            {
                embed1.Run(x, 4 * t, b.E, 0, null, 0, Activation.Gelu, 0f, sums);
                embed2.Run(b.E, 0, b.X, (t - firstFrame) * d, null, 0, Activation.None, 0f, sums);
            }
            Kernels.LayerNormRows(b.X, 0, rows0, d, embedGamma, embedBeta);
            for (int i = 0; i < rows0 * d; ++i) b.X[i] += positions[i];
            int rows = rows0;  // rows of b.X still needed
            for (int li = 0; li < layers.Length; ++li)
            {
                Layer l = layers[li];
                bool last = li + 1 == layers.Length;
                // The output rows of this layer: all, or in the last layer the newest alone.
                int first = last ? rows - 1 : 0;
                int n = rows - first;
                // att = LN1(x + attn(x)) for rows first.., then x rows 0..n-1 = LN2(att + ff(att)).
                if (seq == 1)
                {
                    l.VO.Run(b.X, first * d, b.Att, 0, b.X, first * d, Activation.None, 0f, sums);
                }
                else
                {
                    Attention(l, b, rows, first);
                    for (int r = 0; r < n; ++r) l.O.Run(b.H, r * d, b.Att, r * d, b.X, (first + r) * d, Activation.None, 0f, sums);
                }
                Kernels.LayerNormRows(b.Att, 0, n, d, l.G1, l.B1);
                for (int r = 0; r < n; ++r)
                {
                    l.Ff1.Run(b.Att, r * d, b.Ff, 0, null, 0, Activation.Gelu, 0f, sums);
                    l.Ff2.Run(b.Ff, 0, b.X, r * d, b.Att, r * d, Activation.None, 0f, sums);
                }
                Kernels.LayerNormRows(b.X, 0, n, d, l.G2, l.B2);
                rows = n;
            }
            int top = (rows - 1) * d;  // the newest frame's encoding
            heads1.Run(b.X, top, b.HeadHidden, 0, null, 0, Activation.Gelu, 0f, sums);
            float[] cat = synergy != null ? b.Concat : y;
            int at = 0;
            for (int f = 0; f < heads2.Length; ++f)
            {
                heads2[f].Run(b.HeadHidden, headRows[f], cat, at, null, 0, Activation.None, 0f, sums);
                at += heads2[f].Out;
            }
            if (synergy != null) synergy.Run(cat, 0, y, 0, null, 0, Activation.None, 0f, sums);
        }

        // Multi-head attention of rows first..rows-1 of b.X over keys 0..rows-1; the per-head
        // outputs (before out_proj) go to b.H rows 0..rows-first-1.
        void Attention(Layer l, Buffers b, int rows, int first)
        {
            float[] sums = b.Sums;
            for (int r = 0; r < rows; ++r)
            {
                l.K.Run(b.X, r * d, b.K, r * d, null, 0, Activation.None, 0f, sums);
                l.V.Run(b.X, r * d, b.V, r * d, null, 0, Activation.None, 0f, sums);
            }
            int n = rows - first;
            for (int r = 0; r < n; ++r) l.Q.Run(b.X, (first + r) * d, b.Q, r * d, null, 0, Activation.None, 0f, sums);
            int dh = d / heads;
            float scale = 1.0f / (float)Math.Sqrt(dh);
            float[] p = b.P;
            for (int i = 0; i < n; ++i)
            {
                for (int hd = 0; hd < heads; ++hd)
                {
                    int qo = i * d + hd * dh;
                    float max = float.NegativeInfinity;
                    for (int j = 0; j < rows; ++j)
                    {
                        int ko = j * d + hd * dh;
                        float dot = 0f;
                        for (int c = 0; c < dh; ++c) dot += b.Q[qo + c] * b.K[ko + c];
                        p[j] = dot * scale;
                        if (p[j] > max) max = p[j];
                    }
                    float sum = 0f;
                    for (int j = 0; j < rows; ++j)
                    {
                        p[j] = (float)Math.Exp(p[j] - max);
                        sum += p[j];
                    }
                    for (int j = 0; j < rows; ++j) p[j] /= sum;
                    int ho = i * d + hd * dh;
                    for (int c = 0; c < dh; ++c) b.H[ho + c] = 0f;
                    for (int j = 0; j < rows; ++j)
                    {
                        int vo = j * d + hd * dh;
                        float pj = p[j];
                        for (int c = 0; c < dh; ++c) b.H[ho + c] += pj * b.V[vo + c];
                    }
                }
            }
        }
    }
}
