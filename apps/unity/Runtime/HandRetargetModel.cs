// A trained handretarget model (.hrm, docs/model-format.md) loaded into plain C#: the in-process
// twin of `handretarget-predict serve`. No UnityEngine API, so it runs under Mono and in any Unity
// player (Quest/Android, macOS, Windows) without a server or native plugin.
//
//   HandRetargetModel model = HandRetargetModel.Load(bytes);   // or Load(path)
//   HandRetargetStream hand = model.CreateStream();            // one per hand
//   hand.Predict(glove, angles);  // glove: 4 inputs in wire order -> AngleCount degrees
//
// Loading validates the file as the C++ loader does (lib/src/io/model_file.cpp and
// trained_model.cpp): the container (HandRetargetModelFile.cs), then every header field the
// prediction uses, strictly (unknown keys in the architecture, layout and encoding records are
// errors), then that the tensors are exactly the architecture's, each once with its shape.
// A version-3 file is then predicted by its stored plan (HandRetargetPlan.cs); the architecture
// readers are only its validator there and build no network. Versions 1 and 2 have no plan:
// the network (HandRetargetNetwork.cs) and the decoders (HandRetargetDecoding.cs) predict them.
// Anything wrong is a HandRetargetModelException naming the file and the field.
//
// A model is immutable after Load and may be shared by any number of streams on any threads;
// each stream is single-threaded and holds its own history and scratch memory.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;
using System.Text;

namespace HandRetarget
{
    public sealed class HandRetargetModel
    {
        public const int GloveInputs = 4;
        // The C++ loader's limits (lib/include/handretarget/models/model.h): frames per sample,
        // the width of any layer, hidden or encoder layers, and a network's parameters.
        public const int MaxContext = 256;
        public const int MaxLayerWidth = 65536;
        public const int MaxHiddenLayers = 256;
        public const double MaxParameters = 268435456.0;  // 2^28

        // 9 per finger: 3 joints x (x, y, z), finger-major in layout order.
        public int AngleCount { get; private set; }
        // Glove frames the network sees, oldest first (1 = the published models).
        public int Context { get; private set; }
        // The layout's fingers: a subsequence of "TIMRP", e.g. "TIM" or "TIMRP".
        public string Fingers { get; private set; }
        public string Kind { get; private set; }          // "fcnn" or "transformer"
        public string EncodingName { get; private set; }  // euler-sincos, euler-raw, rot6d, quat
        public string SynergyMode { get; private set; }   // none, pca-output, pca-loss, ae-latent
        public int FormatVersion { get; private set; }    // 1, 2 or 3
        public long ParameterCount { get; private set; }
        public HandRetargetKernel Kernel { get; private set; }
        // Null, or a sentence about something legal but worth knowing (a version 1 file: its
        // header has no checksum of its own).
        public string Warning { get; private set; }

        // The reply for the all-zero window (the value the input policy gives an input before
        // any valid one), computed at load; every angle 0 (each joint at rest) if even that is
        // not finite. A stream's replies fall back to it (HandRetargetStream).
        internal float[] Neutral;
        public float[] NeutralPose { get { return (float[])Neutral.Clone(); } }

        long nonFiniteOutputs;
        // Replies replaced because they were not finite, over all streams of this model.
        public long NonFiniteOutputs { get { return System.Threading.Interlocked.Read(ref nonFiniteOutputs); } }
        internal void CountNonFinite() { System.Threading.Interlocked.Increment(ref nonFiniteOutputs); }

        // Version 3: the stored plan, which Predict runs (HandRetargetPlan.cs); Net, Pca, Scaler
        // and Decoder are then the architecture readers' checks of the file only (Decoder also
        // gives the tests its conditioning). Versions 1, 2: Net, Pca, Scaler and Decoder predict.
        internal PlanProgram Plan;
        internal Network Net;
        internal InversePca Pca;  // pca-output only
        internal Scaler Scaler;
        internal AngleDecoder Decoder;

        HandRetargetModel() { }

        public static HandRetargetModel Load(string path)
        {
            return Load(path, DefaultKernel);
        }

        public static HandRetargetModel Load(string path, HandRetargetKernel kernel)
        {
            if (path == null) throw new ArgumentNullException("path");
            byte[] bytes;
            try
            {
                bytes = File.ReadAllBytes(path);
            }
            catch (Exception e)
            {
                if (e is IOException || e is UnauthorizedAccessException || e is NotSupportedException || e is ArgumentException)
                    throw new IOException("cannot read model file '" + path + "': " + e.Message, e);
                throw;
            }
            return Load(bytes, path, kernel);
        }

        // bytes: the whole file (e.g. TextAsset.bytes of hand.hrm.bytes, or a StreamingAssets
        // download); name is used in error messages.
        public static HandRetargetModel Load(byte[] bytes)
        {
            return Load(bytes, "model", DefaultKernel);
        }

        public static HandRetargetModel Load(byte[] bytes, string name, HandRetargetKernel kernel)
        {
            if (bytes == null) throw new ArgumentNullException("bytes");
            if (kernel == HandRetargetKernel.Vector4 && !Kernels.HasVector4)
                throw new ArgumentException("this build has no Vector4 kernel (HANDRETARGET_NO_VECTOR4); use HandRetargetKernel.Plain");
            ModelFile file = ModelFile.Parse(bytes, name ?? "model");
            return new Builder(file, name ?? "model", kernel).Build();
        }

        public static HandRetargetKernel DefaultKernel
        {
            get { return Kernels.HasVector4 ? HandRetargetKernel.Vector4 : HandRetargetKernel.Plain; }
        }

        public HandRetargetStream CreateStream() { return new HandRetargetStream(this); }

        // Floats of one window: 4 per frame, context frames.
        internal int InputSize { get { return Plan != null ? Plan.InputFloats : Net.InputSize; } }

        // As the C++ TrainedModel::summary(): "fcnn, 45 angles (TIMRP), euler-sincos 62 targets, ...".
        public string Summary { get; private set; }

        // Reads the header into a model: one method per record, each failing with
        // "<name>: header.<record>...: <what>".
        sealed class Builder
        {
            readonly ModelFile file;
            readonly string name;
            readonly HandRetargetKernel kernel;
            readonly HandRetargetModel m = new HandRetargetModel();
            readonly Dictionary<string, ModelTensor> tensors = new Dictionary<string, ModelTensor>(StringComparer.Ordinal);
            // Expected tensors in architecture order: name -> [rows, cols].
            readonly List<KeyValuePair<string, int[]>> expected = new List<KeyValuePair<string, int[]>>();
            int encodedCount;
            int[] fingerSizes;

            public Builder(ModelFile file, string name, HandRetargetKernel kernel)
            {
                this.file = file;
                this.name = name;
                this.kernel = kernel;
            }

            HandRetargetModelException Fail(string what) { return new HandRetargetModelException(name + ": " + what); }

            JsonValue Field(string key)
            {
                JsonValue v = file.Header.Get(key);
                if (v == null) throw Fail("header: missing field '" + key + "'");
                return v;
            }

            public HandRetargetModel Build()
            {
                JsonValue format = Field("format");
                if (!format.IsString || format.String != "handretarget-model")
                    throw Fail("header.format is " + format.Dump() + ", expected \"handretarget-model\"");
                m.FormatVersion = (int)file.Version;
                if (file.Version == 1)
                    m.Warning = name + ": unprotected header: a version 1 file has no checksum over its header (only its data is checked); re-save it with a current handretarget-train to get one";
                m.Kernel = kernel;
                // The parts prediction reads; "training" is for people and is not used (the
                // parts of these records the reader did not keep were checked as it read them).
                foreach (string key in new[] { "layout", "encoding", "scaler", "synergy", "preprocessing", "architecture" })
                {
                    JsonValue part = file.Header.Get(key);
                    if (part != null) CheckFloatRange(part, "header." + key);
                }
                ReadLayout(new Rec(Field("layout"), "header.layout", this));
                ReadEncoding(new Rec(Field("encoding"), "header.encoding", this));
                ReadScaler(new Rec(Field("scaler"), "header.scaler", this));
                JsonValue arch = Field("architecture");
                ModelIo io = ReadArchitecture(arch);
                string synergy = "none";
                int pcaComponents = 0;
                JsonValue syn = file.Header.Get("synergy");
                if (syn != null) synergy = ReadSynergy(new Rec(syn, "header.synergy", this), out pcaComponents);
                m.SynergyMode = synergy;
                // Training windows and the network both used T frames; two different values mean
                // one of them was altered, and the stream history would be built for the wrong one.
                JsonValue pre = file.Header.Get("preprocessing");
                JsonValue preContext = pre != null ? pre.Get("context") : null;
                if (preContext != null && (!preContext.IsInteger || preContext.Integer != io.Context))
                {
                    throw Fail("header.preprocessing.context is " + preContext.Dump() + " but header.architecture.io.context is " + io.Context +
                               "; they must be the same number of frames");
                }
                if (m.Scaler.Count != encodedCount)
                    throw Fail("scaler has " + m.Scaler.Count + " columns, the encoding has " + encodedCount);
                bool components = synergy == "pca-output";
                int expectedOutputs = components ? pcaComponents : encodedCount;
                if (io.Outputs != expectedOutputs)
                {
                    throw Fail("the model has " + io.Outputs + " outputs, " +
                               (components ? "the PCA (synergy mode pca-output) has " : "the encoding expects ") + expectedOutputs);
                }
                CheckTensors();
                CheckRunningVariances();
                if (file.Version >= 3)
                    m.Plan = PlanProgram.Read(file.Header.Get("plan"), file.Tensors, name, io.FrameInputs * io.Context, m.AngleCount, kernel);
                else
                    m.Net = m.Kind == "fcnn" ? BuildFcnn(arch, io) : BuildTransformer(arch, io);
                var s = new StringBuilder();
                s.Append(m.Kind).Append(", ").Append(m.AngleCount).Append(" angles (").Append(m.Fingers).Append("), ")
                 .Append(m.EncodingName).Append(' ').Append(encodedCount).Append(" targets, context ").Append(m.Context)
                 .Append(", ").Append(m.ParameterCount).Append(" parameters");
                if (components) s.Append(", synergy pca-output (").Append(io.Outputs).Append(" components)");
                else if (synergy != "none") s.Append(", trained with synergy ").Append(synergy);
                m.Summary = s.ToString();
                var pose = new float[m.AngleCount];
                m.CreateStream().Compute(new float[m.InputSize], pose);
                float probe = 0f;
                foreach (float a in pose) probe += a * 0f;
                m.Neutral = probe == 0f ? pose : new float[m.AngleCount];
                return m;
            }

            // Prediction runs in float32: a header number finite in double but beyond float's
            // range (a scaler mean of 1e308, a leaky slope of 1e308) turns into Inf there and every
            // reply with it (as check_float_range in lib/src/io/trained_model.cpp).
            // A path is made for containers and for a failing number only: arrays of numbers are
            // checked without allocating.
            void CheckFloatRange(JsonValue v, string path)
            {
                if (v.IsNumber)
                {
                    if (!InFloatRange(v)) throw Fail(path + " is " + v.Dump() + ", " + ModelFile.OutsideFloat);
                }
                else if (v.IsArray)
                {
                    for (int i = 0; i < v.Count; ++i)
                    {
                        if (!v[i].IsNumber || !InFloatRange(v[i])) CheckFloatRange(v[i], path + "[" + i + "]");
                    }
                }
                else if (v.IsObject)
                {
                    foreach (string k in v.Keys) CheckFloatRange(v.Get(k), path + "." + k);
                }
            }

            static bool InFloatRange(JsonValue number) { return Math.Abs(number.Number) <= float.MaxValue; }

            // Eval BatchNorm divides by sqrt(running_var + eps): a negative variance makes every
            // reply NaN (check_model_values in lib/src/io/trained_model.cpp).
            void CheckRunningVariances()
            {
                foreach (var e in expected)
                {
                    if (!e.Key.EndsWith("running_var", StringComparison.Ordinal)) continue;
                    float[] values = tensors[e.Key].Values;
                    for (int c = 0; c < values.Length; ++c)
                    {
                        if (!(values[c] >= 0f))
                        {
                            throw Fail("tensor '" + e.Key + "' holds " + values[c].ToString("R", CultureInfo.InvariantCulture) +
                                       " at index " + c + ": a BatchNorm running variance must be >= 0");
                        }
                    }
                }
            }

            // ---- layout, encoding, scaler

            void ReadLayout(Rec r)
            {
                string letters = r.RequireString("letters");
                if (letters.Length == 0) throw r.Fail("letters", "is empty; expected a subsequence of \"TIMRP\"");
                int last = -1;
                foreach (char c in letters)
                {
                    int rank = "TIMRP".IndexOf(c);
                    if (rank < 0) throw r.Fail("letters", "\"" + letters + "\" has '" + c + "'; expected a subsequence of \"TIMRP\" (Thumb, Index, Middle, Ring, Pinky)");
                    if (rank <= last) throw r.Fail("letters", "\"" + letters + "\" must be a subsequence of \"TIMRP\": each finger once, in that order");
                    last = rank;
                }
                m.Fingers = letters;
                m.AngleCount = 9 * letters.Length;
                if (r.Has("n_angles") && r.StrictInt("n_angles") != m.AngleCount)
                    throw r.Fail("n_angles", "is " + r.Raw("n_angles").Dump() + " but letters \"" + letters + "\" give " + m.AngleCount);
                r.Finish();
            }

            // Positions within a finger (0..8) of the published 5-finger sin/cos list.
            static int[] PublishedPositions(char letter)
            {
                switch (letter)
                {
                    case 'T': return new[] { 0, 1, 2, 3, 4, 5, 6, 7, 8 };
                    case 'I': return new[] { 4, 5, 7, 8 };
                    case 'M': return new[] { 7, 8 };
                    default: return new[] { 7 };
                }
            }

            void ReadEncoding(Rec r)
            {
                string enc = r.RequireString("name");
                int n = m.AngleCount, fingers = m.Fingers.Length, joints = 3 * fingers;
                fingerSizes = new int[fingers];
                switch (enc)
                {
                    case "euler-sincos":
                    {
                        var indices = new List<int>();
                        JsonValue list = r.Has("sincos_indices") ? r.Raw("sincos_indices") : null;
                        if (list == null || list.Kind == JsonKind.Null)
                        {
                            for (int f = 0; f < fingers; ++f)
                                foreach (int p in PublishedPositions(m.Fingers[f])) indices.Add(9 * f + p);
                        }
                        else
                        {
                            if (!list.IsArray) throw r.Fail("sincos_indices", "must be an array of angle indices");
                            var seen = new bool[n];
                            for (int k = 0; k < list.Count; ++k)
                            {
                                JsonValue v = list[k];
                                if (!v.IsInteger) throw r.Fail("sincos_indices", "has " + v.Dump() + ", expected integers");
                                if (v.Integer < 0 || v.Integer >= n)
                                    throw r.Fail("sincos_indices", "has " + v.Integer + ", outside [0, " + n + ") for layout \"" + m.Fingers + "\"");
                                if (seen[v.Integer]) throw r.Fail("sincos_indices", "lists " + v.Integer + " twice");
                                seen[v.Integer] = true;
                                indices.Add((int)v.Integer);
                            }
                        }
                        for (int f = 0; f < fingers; ++f) fingerSizes[f] = 9;
                        foreach (int i in indices) fingerSizes[i / 9]++;
                        m.Decoder = new SinCosDecoder(n, indices.ToArray());
                        break;
                    }
                    case "euler-raw":
                        for (int f = 0; f < fingers; ++f) fingerSizes[f] = 9;
                        m.Decoder = new RawEulerDecoder(n);
                        break;
                    case "rot6d":
                        for (int f = 0; f < fingers; ++f) fingerSizes[f] = 18;
                        m.Decoder = new Rot6dDecoder(joints);
                        break;
                    case "quat":
                        for (int f = 0; f < fingers; ++f) fingerSizes[f] = 12;
                        if (r.Has("reference"))
                        {
                            // Used only to encode training targets; checked so a damaged record is refused.
                            JsonValue refs = r.Raw("reference");
                            if (!refs.IsArray || refs.Count != joints)
                                throw r.Fail("reference", "must be an array of " + joints + " quaternions [w,x,y,z] (one per joint of layout " + m.Fingers + "), got " + refs.Dump());
                            for (int j = 0; j < joints; ++j)
                            {
                                JsonValue q = refs[j];
                                bool ok = q.IsArray && q.Count == 4;
                                double n2 = 0;
                                for (int c = 0; ok && c < 4; ++c)
                                {
                                    ok = q[c].IsNumber;
                                    if (ok) n2 += q[c].Number * q[c].Number;
                                }
                                ok = ok && !double.IsInfinity(n2) && n2 > 0;
                                if (!ok) throw r.Fail("reference[" + j + "]", "must be 4 finite numbers [w,x,y,z], not all zero, got " + q.Dump());
                            }
                        }
                        m.Decoder = new QuatDecoder(joints);
                        break;
                    default:
                        throw r.Fail("name", "'" + enc + "'; known encodings are 'euler-sincos', 'euler-raw', 'rot6d', 'quat'");
                }
                m.EncodingName = enc;
                encodedCount = m.Decoder.EncodedCount;
                r.Finish(enc == "euler-sincos" ? new[] { "sincos_indices" } : enc == "quat" ? new[] { "reference" } : new string[0]);
            }

            void ReadScaler(Rec r)
            {
                if (r.Has("type") && r.String("type", "") != "StandardScaler")
                    throw r.Fail("type", "is " + r.Raw("type").Dump() + ", expected \"StandardScaler\"");
                double[] mean = r.Numbers("mean"), scale = r.Numbers("scale");
                if (mean.Length != scale.Length || mean.Length == 0)
                    throw r.Fail("mean", "has " + mean.Length + " values, scale has " + scale.Length + "; they must match and be non-empty");
                for (int i = 0; i < mean.Length; ++i)
                {
                    if (!(scale[i] > 0.0)) throw r.Fail("scale", "column " + i + ": scale must be finite and positive");
                    // 1e-50 is positive in double and 0 in float32, where the scaler's inverse runs.
                    if (!((float)scale[i] > 0f))
                    {
                        throw Fail("header.scaler.scale[" + i + "] is " + scale[i].ToString("R", CultureInfo.InvariantCulture) +
                                   ", which is 0 in float32; a scale must be at least 1.40129846e-45");
                    }
                }
                m.Scaler = new Scaler(mean, scale);
                // Other keys are allowed here, as in the C++ reader.
            }

            // ---- synergy

            string ReadSynergy(Rec r, out int pcaComponents)
            {
                pcaComponents = 0;
                string mode = r.RequireString("mode");
                if (mode != "none" && mode != "pca-output" && mode != "pca-loss" && mode != "ae-latent")
                    throw r.Fail("mode", "\"" + mode + "\" is not one of none, pca-output, pca-loss, ae-latent");
                if (r.Has("pca"))
                {
                    var p = new Rec(r.Raw("pca"), r.Path + ".pca", this);
                    if (p.RequireString("type") != "PCA") throw p.Fail("type", "expected \"PCA\", got " + p.Raw("type").Dump());
                    int k = p.RequireInt("n_components", 1, int.MaxValue), d = p.RequireInt("n_features", 1, int.MaxValue);
                    double[] mean = p.Numbers("mean"), comp = p.Numbers("components");
                    double[] ev = p.Numbers("explained_variance"), ratio = p.Numbers("full_variance_ratio");
                    if (k < 1 || d < 1 || k > d) throw p.Fail("n_components", k + " and n_features " + d + " must satisfy 1 <= k <= d");
                    if (mean.Length != d) throw p.Fail("mean", "expected " + d + " values");
                    if (comp.Length != (long)k * d) throw p.Fail("components", "expected " + k + "x" + d + " values");
                    if (ev.Length != k) throw p.Fail("explained_variance", "expected " + k + " values");
                    if (ratio.Length != d) throw p.Fail("full_variance_ratio", "expected " + d + " values");
                    if (d != encodedCount) throw Fail("header.synergy.pca has " + d + " features, the encoding has " + encodedCount);
                    pcaComponents = k;
                    if (mode == "pca-output") m.Pca = new InversePca(mean, comp, k);
                }
                else if (mode == "pca-output")
                {
                    throw Fail("header.synergy: mode pca-output needs a 'pca' record");
                }
                if (r.Has("autoencoder"))
                {
                    // Not needed for prediction, but its tensors are in the file and must be complete.
                    var a = new Rec(r.Raw("autoencoder"), r.Path + ".autoencoder", this);
                    if (a.Has("type") && a.String("type", "") != "autoencoder") throw a.Fail("type", "expected \"autoencoder\"");
                    int inputs = a.RequireInt("in", 1, MaxLayerWidth);
                    int[] hidden = a.Ints("hidden", new[] { 512, 256 }, 1, MaxLayerWidth, 0, MaxHiddenLayers);
                    int latent = a.RequireInt("latent", 1, MaxLayerWidth);
                    a.Finish();
                    if (inputs < 1) throw a.Fail("in", "must be positive");
                    if (latent < 1) throw a.Fail("latent", "must be positive");
                    foreach (int h in hidden) if (h < 1) throw a.Fail("hidden", "layer sizes must be positive");
                    if (inputs != encodedCount) throw Fail("header.synergy.autoencoder takes " + inputs + " inputs, the encoding has " + encodedCount);
                    var widths = new List<int> { inputs };
                    widths.AddRange(hidden);
                    widths.Add(latent);
                    for (int i = 0; i + 1 < widths.Count; ++i) Linear("autoencoder.encoder." + i, widths[i], widths[i + 1], false);
                    for (int i = widths.Count - 1, k = 0; i > 0; --i, ++k) Linear("autoencoder.decoder." + k, widths[i], widths[i - 1], false);
                }
                return mode;
            }

            // ---- architecture

            sealed class ModelIo
            {
                public int FrameInputs, Context, Outputs;
                public int[] FingerSizes;
            }

            // counted: a parameter of the regressor (ParameterCount, as the C++ parameter_count();
            // BatchNorm's running statistics and the autoencoder's weights are not).
            void Expect(string tensor, int rows, int cols, bool counted)
            {
                expected.Add(new KeyValuePair<string, int[]>(tensor, new[] { rows, cols }));
                if (counted) m.ParameterCount += (long)rows * cols;
            }

            void Linear(string prefix, int ins, int outs, bool counted)
            {
                Expect(prefix + ".weight", outs, ins, counted);
                Expect(prefix + ".bias", 1, outs, counted);
            }

            // As the C++ build_within_budget: refused before any tensor is expected or allocated.
            void CheckParameters(string kind, double parameters, string keys)
            {
                if (parameters > MaxParameters)
                {
                    throw Fail("header.architecture (" + keys + "): a " + kind + " of these sizes has " + parameters.ToString("N0", CultureInfo.InvariantCulture) +
                               " parameters, more than the limit of " + MaxParameters.ToString("N0", CultureInfo.InvariantCulture));
                }
            }

            ModelIo ReadArchitecture(JsonValue arch)
            {
                if (!arch.IsObject || !arch.Has("io")) throw Fail("header.architecture: expected an object with an 'io' record");
                var ior = new Rec(arch.Get("io"), "header.architecture.io", this);
                var io = new ModelIo
                {
                    FrameInputs = ior.RequireInt("frame_inputs", 1, MaxLayerWidth),
                    // No tensor's shape bounds the Transformer's context (the positions and every
                    // stream's buffers grow with it): the C++ limit does.
                    Context = ior.RequireInt("context", 1, MaxContext),
                    Outputs = ior.RequireInt("outputs", 1, MaxLayerWidth),
                };
                ior.Raw("finger_sizes");
                io.FingerSizes = ior.Ints("finger_sizes", null, 1, MaxLayerWidth, 0, 64);
                ior.Finish();
                if (io.FrameInputs != GloveInputs)
                    throw Fail("the model takes " + io.FrameInputs + " inputs per frame; the glove protocol has " + GloveInputs);
                m.Context = io.Context;
                var r = new Rec(arch, "header.architecture", this);
                r.Used("io");
                m.Kind = r.String("type", "fcnn");
                if (m.Kind == "fcnn") ReadFcnn(r, io);
                else if (m.Kind == "transformer") ReadTransformer(r, io);
                else throw r.Fail("type", "'" + m.Kind + "' is not one of fcnn, transformer");
                return io;
            }

            int[] fcnnHidden;
            string[] fcnnBetween;
            float fcnnSlope;

            void ReadFcnn(Rec r, ModelIo io)
            {
                fcnnHidden = r.Ints("hidden", new[] { 512, 256, 128, 64 }, 1, MaxLayerWidth, 1, MaxHiddenLayers);
                fcnnBetween = r.Strings("between", new[] { "batchnorm", "dropout", "dropout", "batchnorm" });
                r.Float("dropout", 0.3f, 0, 1, true);
                fcnnSlope = r.Float("leaky_slope", 0.01f, 0, 1, false);
                r.Finish();
                if (fcnnBetween.Length != fcnnHidden.Length)
                    throw r.Fail("between", "needs one entry per hidden layer (" + fcnnHidden.Length + "), got " + fcnnBetween.Length);
                foreach (string b in fcnnBetween)
                    if (b != "batchnorm" && b != "dropout" && b != "none") throw r.Fail("between", "'" + b + "' is not one of batchnorm, dropout, none");
                // As the C++ parameter_count(FcnnOptions, ModelIo), before any loop over the sizes.
                double parameters = 0, width = (double)io.FrameInputs * io.Context;
                for (int i = 0; i < fcnnHidden.Length; ++i)
                {
                    double h = fcnnHidden[i];
                    parameters += width * h + h + (fcnnBetween[i] == "batchnorm" ? 2 * h : 0);
                    width = h;
                }
                CheckParameters("fcnn", parameters + width * io.Outputs + io.Outputs, "hidden");
                int ins = io.FrameInputs * io.Context;
                for (int i = 0; i < fcnnHidden.Length; ++i)
                {
                    Linear("fc" + i, ins, fcnnHidden[i], true);
                    if (fcnnBetween[i] == "batchnorm")
                    {
                        Expect("bn" + i + ".weight", 1, fcnnHidden[i], true);
                        Expect("bn" + i + ".bias", 1, fcnnHidden[i], true);
                        Expect("bn" + i + ".running_mean", 1, fcnnHidden[i], false);
                        Expect("bn" + i + ".running_var", 1, fcnnHidden[i], false);
                    }
                    ins = fcnnHidden[i];
                }
                Linear("out", ins, io.Outputs, true);
            }

            int tD, tHeads, tLayers, tFf, tEmbed, tHead, tSynergy;

            void ReadTransformer(Rec r, ModelIo io)
            {
                tD = r.Int("d_model", 128, 2, MaxLayerWidth);
                tHeads = r.Int("heads", 4, 1, MaxLayerWidth);
                tLayers = r.Int("layers", 3, 0, MaxHiddenLayers);
                tFf = r.Int("ff", 512, 1, MaxLayerWidth);
                r.Float("dropout", 0.1f, 0, 1, true);
                tEmbed = r.Int("embed_hidden", 64, 1, MaxLayerWidth);
                tHead = r.Int("head_hidden", 64, 1, MaxLayerWidth);
                tSynergy = r.Int("synergy_outputs", 0, 0, MaxLayerWidth);
                r.Finish();
                if (tD % 2 != 0) throw r.Fail("d_model", "must be even (sin and cos positions), got " + tD);
                if (tD % tHeads != 0) throw r.Fail("heads", tHeads + " does not divide d_model " + tD);
                if (io.FingerSizes.Length == 0) throw Fail("header.architecture: transformer: io.finger_sizes is empty (one head per finger)");
                long total = 0;
                foreach (int s in io.FingerSizes)
                {
                    if (s <= 0) throw Fail("header.architecture: transformer: io.finger_sizes entries must be positive");
                    total += s;
                }
                if (tSynergy > 0 && io.Outputs != tSynergy)
                    throw Fail("header.architecture: transformer: synergy_outputs is " + tSynergy + " but io.outputs is " + io.Outputs + "; they must be equal");
                if (tSynergy == 0 && io.Outputs != total)
                    throw Fail("header.architecture: transformer: io.outputs is " + io.Outputs + " but finger_sizes sum to " + total + "; without a synergy layer they must be equal");
                // As the C++ parameter_count(TransformerOptions, ModelIo).
                double pd = tD, pe = tEmbed, pf = tFf, ph = tHead;
                Func<double, double, double> lin = (a, b) => a * b + b;
                double n = lin(io.FrameInputs, pe) + lin(pe, pd) + 2 * pd + tLayers * (4 * lin(pd, pd) + lin(pd, pf) + lin(pf, pd) + 4 * pd);
                foreach (int size in io.FingerSizes) n += lin(pd, ph) + lin(ph, size);
                if (tSynergy > 0) n += lin(total, tSynergy);
                CheckParameters("transformer", n, "d_model, ff, layers, embed_hidden, head_hidden");
                // Each layer has 16 tensors: bound the loop below by what the file can hold.
                if (tLayers > file.Tensors.Count / 16)
                    throw r.Fail("layers", tLayers + " layers need more tensors than the file's " + file.Tensors.Count);
                int d = tD;
                Linear("embed.0", io.FrameInputs, tEmbed, true);
                Linear("embed.2", tEmbed, tD, true);
                Expect("embed.3.weight", 1, d, true);
                Expect("embed.3.bias", 1, d, true);
                for (int i = 0; i < tLayers; ++i)
                {
                    string p = "encoder.layers." + i + ".";
                    foreach (string w in new[] { "wq", "wk", "wv" }) Expect(p + "self_attn." + w, d, d, true);
                    foreach (string b in new[] { "bq", "bk", "bv" }) Expect(p + "self_attn." + b, 1, d, true);
                    Linear(p + "self_attn.out_proj", d, d, true);
                    Linear(p + "linear1", d, tFf, true);
                    Linear(p + "linear2", tFf, d, true);
                    foreach (string norm in new[] { "norm1", "norm2" })
                    {
                        Expect(p + norm + ".weight", 1, d, true);
                        Expect(p + norm + ".bias", 1, d, true);
                    }
                }
                for (int f = 0; f < io.FingerSizes.Length; ++f)
                {
                    Linear("heads." + f + ".mlp.0", d, tHead, true);
                    Linear("heads." + f + ".mlp.2", tHead, io.FingerSizes[f], true);
                }
                if (tSynergy > 0) Linear("synergy", (int)total, tSynergy, true);
            }

            // ---- tensors

            void CheckTensors()
            {
                var wanted = new Dictionary<string, int[]>(StringComparer.Ordinal);
                foreach (var e in expected) wanted[e.Key] = e.Value;
                foreach (ModelTensor t in file.Tensors)
                {
                    // The plan section's (format version 3; any version, as the C++ reader
                    // ignores them in older files and checks them in version 3).
                    if (t.Name.StartsWith("plan.", StringComparison.Ordinal)) continue;
                    if (!wanted.ContainsKey(t.Name)) throw Fail("tensor '" + t.Name + "' is not part of the " + m.Kind + " architecture");
                    if (tensors.ContainsKey(t.Name)) throw Fail("tensor '" + t.Name + "' appears twice");
                    tensors.Add(t.Name, t);
                }
                foreach (var e in expected)
                {
                    ModelTensor t;
                    if (!tensors.TryGetValue(e.Key, out t)) throw Fail("missing tensor '" + e.Key + "'");
                    if (t.Rows != e.Value[0] || t.Cols != e.Value[1])
                        throw Fail("tensor '" + e.Key + "' is [" + t.Rows + "," + t.Cols + "], the architecture expects [" + e.Value[0] + "," + e.Value[1] + "]");
                }
            }

            double[] T(string tensor) { return Dense.ToDouble(tensors[tensor].Values); }

            Network BuildFcnn(JsonValue arch, ModelIo io)
            {
                var hidden = new FcnnLayerWeights[fcnnHidden.Length];
                for (int i = 0; i < hidden.Length; ++i)
                {
                    var h = new FcnnLayerWeights { Size = fcnnHidden[i], Weight = T("fc" + i + ".weight"), Bias = T("fc" + i + ".bias") };
                    if (fcnnBetween[i] == "batchnorm")
                    {
                        string p = "bn" + i + ".";
                        h.NormWeight = T(p + "weight");
                        h.NormBias = T(p + "bias");
                        h.RunningMean = T(p + "running_mean");
                        h.RunningVar = T(p + "running_var");
                    }
                    hidden[i] = h;
                }
                return new FcnnNetwork(io.FrameInputs * io.Context, hidden, T("out.weight"), T("out.bias"), io.Outputs, fcnnSlope, kernel);
            }

            Network BuildTransformer(JsonValue arch, ModelIo io)
            {
                var w = new TransformerWeights
                {
                    DModel = tD, Heads = tHeads, Layers = tLayers, Ff = tFf, EmbedHidden = tEmbed, HeadHidden = tHead,
                    SynergyOutputs = tSynergy, Context = io.Context, FingerSizes = io.FingerSizes, Tensor = T
                };
                return new TransformerNetwork(w, io.Outputs, kernel);
            }

            // A strict reader of one JSON object, as the C++ JsonReader: typed access, and
            // Finish() refuses keys nobody read.
            internal sealed class Rec
            {
                readonly JsonValue obj;
                public readonly string Path;
                readonly Builder owner;
                readonly HashSet<string> used = new HashSet<string>(StringComparer.Ordinal);

                public Rec(JsonValue obj, string path, Builder owner)
                {
                    this.obj = obj;
                    Path = path;
                    this.owner = owner;
                    if (!obj.IsObject) throw owner.Fail(path + ": expected a JSON object, got " + obj.Dump());
                }

                public HandRetargetModelException Fail(string key, string what) { return owner.Fail(Path + "." + key + ": " + what); }
                public bool Has(string key) { return obj.Has(key); }
                public void Used(string key) { used.Add(key); }

                public JsonValue Raw(string key)
                {
                    used.Add(key);
                    JsonValue v = obj.Get(key);
                    if (v == null) throw owner.Fail(Path + ": missing required key '" + key + "'");
                    return v;
                }

                JsonValue Typed(string key, bool ok, string type)
                {
                    JsonValue v = obj.Get(key);
                    if (!ok) throw Fail(key, "expected " + type + ", got " + v.Dump());
                    return v;
                }

                public string RequireString(string key)
                {
                    JsonValue v = Raw(key);
                    return Typed(key, v.IsString, "a string").String;
                }
                public string String(string key, string fallback) { used.Add(key); return Has(key) ? RequireString(key) : fallback; }

                // As the C++ JsonReader's require_int: an integer, or a number with an integral
                // value such as 1e3, in lo..hi.
                public int RequireInt(string key, int lo, int hi)
                {
                    JsonValue v = Raw(key);
                    long x;
                    if (!IntegralValue(v, out x) || x < lo || x > hi) throw Fail(key, "expected an integer in " + lo + ".." + hi + ", got " + v.Dump());
                    return (int)x;
                }
                public int Int(string key, int fallback, int lo, int hi) { used.Add(key); return Has(key) ? RequireInt(key, lo, hi) : fallback; }

                // A JSON integer only (nlohmann's is_number_integer: 45.0 is not one).
                public int StrictInt(string key)
                {
                    JsonValue v = Raw(key);
                    Typed(key, v.IsInteger && v.Integer >= int.MinValue && v.Integer <= int.MaxValue, "an integer");
                    return (int)v.Integer;
                }

                public static bool IntegralValue(JsonValue v, out long x)
                {
                    x = 0;
                    if (!v.IsNumber) return false;
                    if (v.IsInteger) { x = v.Integer; return true; }
                    if (v.IsUnsigned) return false;  // above long.MaxValue
                    double d = v.Number;
                    if (Math.Floor(d) != d || d < -9.2233720368547758e18 || d >= 9.2233720368547758e18) return false;
                    x = (long)d;
                    return true;
                }

                // As the C++ JsonReader's get_number with a range: [lo, hi], or [lo, hi) when
                // openHigh; the header's float range is checked before (CheckFloatRange).
                public float Float(string key, float fallback, double lo, double hi, bool openHigh)
                {
                    used.Add(key);
                    if (!Has(key)) return fallback;
                    JsonValue v = Raw(key);
                    double d = v.IsNumber ? v.Number : double.NaN;
                    if (!(d >= lo && (openHigh ? d < hi : d <= hi)))
                        throw Fail(key, "expected a number in [" + lo + ", " + hi + (openHigh ? ")" : "]") + ", got " + v.Dump());
                    return (float)d;
                }

                public double[] Numbers(string key)
                {
                    JsonValue v = Raw(key);
                    if (!v.IsArray) throw Fail(key, "must be an array of numbers");
                    var d = new double[v.Count];
                    for (int i = 0; i < d.Length; ++i)
                    {
                        if (!v[i].IsNumber) throw Fail(key, "has " + v[i].Dump() + ", expected a number");
                        d[i] = v[i].Number;
                    }
                    return d;
                }

                // As the C++ JsonReader's get_int_list: minCount..maxCount integers, each in lo..hi.
                public int[] Ints(string key, int[] fallback, int lo, int hi, int minCount, int maxCount)
                {
                    used.Add(key);
                    if (!Has(key)) return fallback;
                    JsonValue v = Raw(key);
                    bool ok = v.IsArray && v.Count >= minCount && v.Count <= maxCount;
                    var a = new int[ok ? v.Count : 0];
                    long x;
                    for (int i = 0; ok && i < a.Length; ++i)
                    {
                        ok = IntegralValue(v[i], out x) && x >= lo && x <= hi;
                        a[i] = (int)x;
                    }
                    if (!ok) throw Fail(key, "expected a list of " + minCount + " to " + maxCount + " integers, each in " + lo + ".." + hi + ", got " + v.Dump());
                    return a;
                }

                public string[] Strings(string key, string[] fallback)
                {
                    return Array(key, fallback, "strings", e => e.IsString, e => e.String);
                }

                T[] Array<T>(string key, T[] fallback, string what, Func<JsonValue, bool> ok, Func<JsonValue, T> get)
                {
                    used.Add(key);
                    if (!Has(key)) return fallback;
                    JsonValue v = Raw(key);
                    if (!v.IsArray) throw Fail(key, "expected an array of " + what + ", got " + v.Dump());
                    var a = new T[v.Count];
                    for (int i = 0; i < a.Length; ++i)
                    {
                        if (!ok(v[i])) throw Fail(key, "expected an array of " + what + ", got " + v.Dump());
                        a[i] = get(v[i]);
                    }
                    return a;
                }

                public void Finish(params string[] alsoAllowed)
                {
                    foreach (string k in alsoAllowed) used.Add(k);
                    foreach (string k in obj.Keys)
                    {
                        if (!used.Contains(k))
                        {
                            var known = new List<string>(used);
                            known.Sort(StringComparer.Ordinal);
                            throw owner.Fail(Path + ": unknown key '" + k + "' (known keys: " + string.Join(", ", known.ToArray()) + ")");
                        }
                    }
                }
            }
        }
    }
}
