// The C# loader against the C++ one, and the loader under hostile files (run by runtime_test.sh):
//   craft --dir D --fcnn M --transformer M --pca M --ae M --overflow M
//       Writes D/*.hrm, one per content check of the C++ loader (lib/src/io/model_file.cpp,
//       trained_model.cpp and the from_json readers they call) and per boundary value it
//       accepts, plus 300 copies of --fcnn with a seeded random bit flipped and the checksums
//       rewritten (so each flip reaches the content checks), plus models whose finite weights
//       overflow for some or all inputs; D/cases.txt lists file, label and the text the C#
//       refusal must contain ("-": the file must load; "?": either, as long as C++ agrees;
//       "!text": the documented differences, which C++ loads and C# refuses with text).
//   judge --dir D --probe P
//       D/cpp.txt holds `handretarget-predict csv`'s exit status per file (0: loaded, with its
//       angles for the probe inputs P in FILE.csv). C# must load exactly the files C++ loads and
//       refuse the rest with a HandRetargetModelException naming the field; every file both load
//       gives finite angles equal to C++'s (the finite-reply guard included).
//   sweep --model M --transformer M
//       Every truncation of M, seeded random bit flips with and without rewritten checksums, size
//       fields set huge and headers of 11, 33 and 100 MB: no exception but
//       HandRetargetModelException, every loaded model's replies finite, and the memory a load
//       needs bounded (GC.GetTotalMemory and the process's peak resident size, printed).
using System;
using System.Collections.Generic;
using System.Diagnostics;
using System.Globalization;
using System.IO;
using System.Text;
using System.Text.RegularExpressions;
using HandRetarget;

static partial class RuntimeTest
{
    // ------------------------------------------------------------------ files from parts

    sealed class TensorData
    {
        public string Name;
        public int Rows, Cols;
        public float[] Values;
    }

    static List<TensorData> ReadTensors(byte[] file)
    {
        Parts p = Split(file);
        JsonValue h = StrictJson.Parse(p.Header);
        var list = new List<TensorData>();
        JsonValue ts = h.Get("tensors");
        for (int i = 0; i < ts.Count; ++i)
        {
            JsonValue t = ts[i];
            var d = new TensorData { Name = t.Get("name").String, Rows = (int)t.Get("shape")[0].Integer, Cols = (int)t.Get("shape")[1].Integer };
            d.Values = new float[d.Rows * d.Cols];
            Buffer.BlockCopy(p.Data, (int)t.Get("offset").Integer, d.Values, 0, d.Values.Length * 4);
            list.Add(d);
        }
        return list;
    }

    static TensorData Find(List<TensorData> ts, string name)
    {
        TensorData t = ts.Find(x => x.Name == name);
        if (t == null) throw new ArgumentException("no tensor " + name);
        return t;
    }

    // The file with its header edited and its tensors replaced by tensors (records, data_bytes
    // and both checksums rewritten): a valid container whatever the contents.
    static byte[] WithTensors(byte[] file, Func<string, string> edit, List<TensorData> tensors)
    {
        Parts p = Split(file);
        string h = edit(p.Header);
        int at = h.IndexOf("\"tensors\":", StringComparison.Ordinal);
        int open = h.IndexOf('[', at), depth = 0, close = open;
        for (; close < h.Length; ++close)
        {
            if (h[close] == '[') ++depth;
            else if (h[close] == ']' && --depth == 0) break;
        }
        var list = new StringBuilder("[");
        var data = new MemoryStream();
        foreach (TensorData t in tensors)
        {
            if (list.Length > 1) list.Append(", ");
            list.Append("{\"name\": \"").Append(t.Name).Append("\", \"offset\": ").Append(data.Length)
                .Append(", \"shape\": [").Append(t.Rows).Append(", ").Append(t.Cols).Append("]}");
            var bytes = new byte[t.Values.Length * 4];
            Buffer.BlockCopy(t.Values, 0, bytes, 0, bytes.Length);
            data.Write(bytes, 0, bytes.Length);
        }
        list.Append(']');
        h = h.Substring(0, open) + list + h.Substring(close + 1);
        p.Data = data.ToArray();
        p.Header = Regex.Replace(h, "\"data_bytes\": *[0-9]+", "\"data_bytes\": " + p.Data.Length);
        p.Version = 2;
        return Join(p);
    }

    static byte[] WithTensors(byte[] file, List<TensorData> tensors) { return WithTensors(file, h => h, tensors); }

    // A version 2 file with bit of byte at (24 or more) flipped and both checksums rewritten: a
    // header byte as it is (invalid UTF-8 included), a data byte with data_crc32 made to match.
    static byte[] FlipRewritten(byte[] file, int at, int bit)
    {
        int h = (int)BitConverter.ToUInt64(file, 16);
        byte[] f;
        if (at < 24 + h)
        {
            f = (byte[])file.Clone();
            f[at] ^= (byte)(1 << bit);
        }
        else
        {
            Parts p = Split(file);
            p.Data[at - 24 - h] ^= (byte)(1 << bit);
            f = Join(p);
        }
        PutU32(f, 8, 2);
        PutU32(f, 12, Crc32(f, 16, f.Length - 16));
        return f;
    }

    // The header edited by a regular expression (which must match), checksums rewritten.
    static byte[] EditHeader(byte[] file, string pattern, string replacement)
    {
        Parts p = Split(file);
        string before = p.Header;
        p.Header = new Regex(pattern).Replace(p.Header, replacement, 1);
        if (p.Header == before) throw new ArgumentException("the pattern " + pattern + " changed nothing");
        p.Version = 2;
        return Join(p);
    }

    static byte[] EditHeaderAll(byte[] file, string pattern, string replacement)
    {
        Parts p = Split(file);
        string before = p.Header;
        p.Header = Regex.Replace(p.Header, pattern, replacement);
        if (p.Header == before) throw new ArgumentException("the pattern " + pattern + " changed nothing");
        p.Version = 2;
        return Join(p);
    }

    // A key added at the start of the object that follows "name": (or the top level for "").
    static byte[] AddKey(byte[] file, string record, string member)
    {
        return record.Length == 0 ? EditHeader(file, "^\\{", "{" + member + ", ")
                                  : EditHeader(file, "\"" + record + "\": \\{", "\"" + record + "\": {" + member + ", ");
    }

    // A transformer file with the architecture's sizes set (the other keys kept) and every
    // tensor the sizes imply, filled with small values.
    static byte[] TransformerOfSizes(byte[] baseFile, int d, int heads, int layers, int ff, int embed, int head, int context, int[] fingerSizes)
    {
        string arch = string.Format(CultureInfo.InvariantCulture,
            "\"architecture\": {{\"d_model\": {0}, \"dropout\": 0.1, \"embed_hidden\": {1}, \"ff\": {2}, \"head_hidden\": {3}, \"heads\": {4}, " +
            "\"io\": {{\"context\": {5}, \"finger_sizes\": [{6}], \"frame_inputs\": 4, \"outputs\": {7}}}, \"layers\": {8}, \"synergy_outputs\": 0, \"type\": \"transformer\"}}",
            d, embed, ff, head, heads, context, string.Join(", ", fingerSizes), Sum(fingerSizes), layers);
        var ts = new List<TensorData>();
        var rng = new Random(7);
        Action<string, int, int> add = (n, r, c) =>
        {
            var t = new TensorData { Name = n, Rows = r, Cols = c, Values = new float[r * c] };
            for (int i = 0; i < t.Values.Length; ++i) t.Values[i] = (float)(rng.NextDouble() - 0.5) * 0.2f;
            ts.Add(t);
        };
        Action<string, int, int> linear = (n, i, o) => { add(n + ".weight", o, i); add(n + ".bias", 1, o); };
        linear("embed.0", 4, embed);
        linear("embed.2", embed, d);
        add("embed.3.weight", 1, d);
        add("embed.3.bias", 1, d);
        for (int l = 0; l < layers; ++l)
        {
            string p = "encoder.layers." + l + ".";
            foreach (string w in new[] { "wq", "wk", "wv" }) add(p + "self_attn." + w, d, d);
            foreach (string b in new[] { "bq", "bk", "bv" }) add(p + "self_attn." + b, 1, d);
            linear(p + "self_attn.out_proj", d, d);
            linear(p + "linear1", d, ff);
            linear(p + "linear2", ff, d);
            foreach (string n in new[] { "norm1", "norm2" }) { add(p + n + ".weight", 1, d); add(p + n + ".bias", 1, d); }
        }
        for (int f = 0; f < fingerSizes.Length; ++f)
        {
            linear("heads." + f + ".mlp.0", d, head);
            linear("heads." + f + ".mlp.2", head, fingerSizes[f]);
        }
        return WithTensors(baseFile, h =>
        {
            h = Regex.Replace(h, "\"architecture\": \\{[^{}]*\"io\": \\{[^{}]*\\}[^{}]*\\}", arch.Replace("$", "$$"));
            return Regex.Replace(h, "(\"preprocessing\": \\{[^{}]*\"context\": )[0-9]+", "${1}" + context);
        }, ts);
    }

    static int Sum(int[] a)
    {
        int s = 0;
        foreach (int v in a) s += v;
        return s;
    }

    // ------------------------------------------------------------------------------ craft

    sealed class Case
    {
        public string File, Label, Expect;
    }

    // A version 3 file with its header edited by a regular expression (which must match) and
    // kept as version 3, checksums rewritten: the edit reaches the plan section's checks.
    static byte[] EditPlan(byte[] file, string pattern, string replacement)
    {
        Parts p = Split(file);
        if (p.Version != 3) throw new ArgumentException("EditPlan needs a version 3 file, got version " + p.Version);
        string before = p.Header;
        p.Header = new Regex(pattern, RegexOptions.Singleline).Replace(p.Header, replacement, 1);
        if (p.Header == before) throw new ArgumentException("the pattern " + pattern + " changed nothing");
        return Join(p);
    }

    static void Craft(string[] args)
    {
        string dir = Arg(args, "dir");
        byte[] fcnn = File.ReadAllBytes(Arg(args, "fcnn"));  // fcnn [8] batchnorm, euler-sincos, TIM
        byte[] tr = File.ReadAllBytes(Arg(args, "transformer"));  // transformer, quat, context 1
        byte[] pca = File.ReadAllBytes(Arg(args, "pca"));  // synergy pca-output
        byte[] ae = File.ReadAllBytes(Arg(args, "ae"));  // synergy ae-latent
        byte[] big = File.ReadAllBytes(Arg(args, "overflow"));  // an FCNN, quat
        Directory.CreateDirectory(dir);
        var cases = new List<Case>();
        Action<string, byte[], string> add = (label, bytes, expect) =>
        {
            string file = cases.Count.ToString("D3", CultureInfo.InvariantCulture) + ".hrm";
            File.WriteAllBytes(Path.Combine(dir, file), bytes);
            cases.Add(new Case { File = file, Label = label, Expect = expect });
        };
        const string Load = "-";
        const string Float = "outside the float32 range prediction computes in";
        const string Num = "-?[0-9][-0-9.e+E]*";

        // Unchanged files load.
        add("the fcnn fixture", fcnn, Load);
        add("the transformer fixture", tr, Load);
        add("the pca-output fixture", pca, Load);
        add("the ae-latent fixture", ae, Load);

        // The plan section of version 3 (read_plan, lib/src/core/plan_program.cpp): C# runs it, so
        // it refuses what C++ refuses, naming the same field.
        add("plan.version 2", EditPlan(fcnn, "(\"plan\": \\{.*?\"version\": )1", "${1}2"), "header.plan.version");
        add("plan missing", EditPlan(fcnn, "\"plan\": \\{", "\"was_plan\": {"), "header.plan: missing");
        add("plan step 0 reads buffer 999", EditPlan(fcnn, "(\"x\": \\[\\s*)0,", "${1}999,"), "header.plan.steps[0].x: buffer 999 does not exist");
        add("plan step 0 of an unknown kind", EditPlan(fcnn, "\"kind\": \"dense\"", "\"kind\": \"conv\""), "header.plan.steps[0].kind");
        add("plan output_buffer 0", EditPlan(fcnn, "(\"output_buffer\": )[0-9]+", "${1}0"), "header.plan.output_buffer");
        add("plan buffer 1 one float", EditPlan(fcnn, "(\"buffers\": \\[\\s*[0-9]+,\\s*)[0-9]+", "${1}1"), "header.plan.steps[0].y");
        add("plan step 0 writes the input", EditPlan(fcnn, "(\"y\": \\[\\s*)[0-9]+,", "${1}0,"), "header.plan.steps[0].y");
        add("plan step 0's slope a string", EditPlan(fcnn, "(\"slope\": )[-0-9.e]+", "${1}\"0.01\""), "header.plan.steps[0].slope");

        // check_float_range: every number of layout, encoding, scaler, synergy, preprocessing and
        // architecture, kept or not by the C# reader; training and unknown top-level keys are not walked.
        add("scaler.mean[0] = 1e39", EditHeader(fcnn, "(\"mean\": \\[\\s*)" + Num, "${1}1e39"), "header.scaler.mean[0] is 1E+39, " + Float);
        add("scaler.mean[0] = -3.4028236e38 (just past float)", EditHeader(fcnn, "(\"mean\": \\[\\s*)" + Num, "${1}-3.4028236e38"), "header.scaler.mean[0] is");
        add("scaler.mean[0] = 3.4028234e38 (float's largest)", EditHeader(fcnn, "(\"mean\": \\[\\s*)" + Num, "${1}3.4028234e38"), Load);
        add("an unknown scaler key holding 1e39", AddKey(fcnn, "scaler", "\"note\": [1, {\"x\": 1e39}]"), "header.scaler.note[1].x is 1e39, " + Float);
        add("an unknown scaler key holding text", AddKey(fcnn, "scaler", "\"note\": \"fitted on the training rows\""), Load);
        add("architecture.leaky_slope = 1e39", EditHeader(fcnn, "(\"leaky_slope\": )" + Num, "${1}1e39"), "header.architecture.leaky_slope is 1E+39, " + Float);
        add("architecture.dropout = -1e300", EditHeader(fcnn, "(\"dropout\": )" + Num, "${1}-1e300"), "header.architecture.dropout is");
        add("an unknown layout key holding 1e39", AddKey(fcnn, "layout", "\"x\": 1e39"), "header.layout.x is 1E+39");
        add("an unknown preprocessing key holding 1e39", AddKey(fcnn, "preprocessing", "\"x\": [0, [1e39]]"), "header.preprocessing.x[1][0] is 1e39");
        add("preprocessing as an array holding 1e39", EditHeader(fcnn, "\"preprocessing\": \\{", "\"preprocessing\": [1e39], \"was_preprocessing\": {"), "header.preprocessing[0] is 1e39");
        add("preprocessing as an array of small numbers", EditHeader(fcnn, "\"preprocessing\": \\{", "\"preprocessing\": [1, 2], \"was_preprocessing\": {"), Load);
        add("training holding 1e39 (not read)", AddKey(fcnn, "training", "\"x\": 1e39"), Load);
        add("an unknown top-level key holding 1e39 (not read)", AddKey(fcnn, "", "\"extra\": 1e39"), Load);
        add("synergy.pca.mean[0] = 1e39", EditHeader(pca, "(\"pca\": \\{[^}]*?\"mean\": \\[\\s*)" + Num, "${1}1e39"), "header.synergy.pca.mean[0] is 1E+39");
        add("synergy.pca.explained_variance[0] = 1e39", EditHeader(pca, "(\"explained_variance\": \\[\\s*)" + Num, "${1}1e39"), "header.synergy.pca.explained_variance[0] is 1E+39");
        add("an unknown synergy.pca key holding 1e39", AddKey(pca, "pca", "\"x\": 1e39"), "header.synergy.pca.x is 1e39");
        add("an unknown synergy key holding 1e39", AddKey(pca, "synergy", "\"x\": {\"y\": [0, -1e300]}"), "header.synergy.x.y[1] is -1e300");
        add("an unknown synergy key holding text", AddKey(pca, "synergy", "\"x\": \"a note\""), Load);
        add("quat reference value 1e39", EditHeader(tr, "(\"reference\": \\[\\s*\\[\\s*)" + Num, "${1}1e39"), "header.encoding.reference[0][0] is 1E+39");

        // Scaler.
        add("scaler.scale[0] = 1e-50 (0 in float32)", EditHeader(fcnn, "(\"scale\": \\[\\s*)" + Num, "${1}1e-50"), "header.scaler.scale[0] is 1E-50, which is 0 in float32");
        add("scaler.scale[0] = 1.5e-45 (float's smallest)", EditHeader(fcnn, "(\"scale\": \\[\\s*)" + Num, "${1}1.5e-45"), Load);
        add("scaler.scale[0] = 0", EditHeader(fcnn, "(\"scale\": \\[\\s*)" + Num, "${1}0"), "header.scaler.scale");
        add("scaler.scale[0] = -1", EditHeader(fcnn, "(\"scale\": \\[\\s*)" + Num, "${1}-1"), "header.scaler.scale");
        add("scaler.mean[0] a string", EditHeader(fcnn, "(\"mean\": \\[\\s*)" + Num, "${1}\"0\""), "header.scaler.mean");
        add("scaler.mean one value short", EditHeader(fcnn, "(\"mean\": \\[\\s*)" + Num + ",", "${1}"), "header.scaler.mean");
        add("scaler.type other", EditHeader(fcnn, "\"StandardScaler\"", "\"MinMaxScaler\""), "header.scaler.type");

        // BatchNorm running variance (check_model_values).
        foreach (float v in new[] { -1f, -1e-30f, float.Epsilon * -1 })
        {
            var ts = ReadTensors(fcnn);
            Find(ts, "bn0.running_var").Values[3] = v;
            add("bn0.running_var[3] = " + v.ToString("R", CultureInfo.InvariantCulture), WithTensors(fcnn, ts),
                "tensor 'bn0.running_var' holds " + v.ToString("R", CultureInfo.InvariantCulture) + " at index 3: a BatchNorm running variance must be >= 0");
        }
        foreach (float v in new[] { 0f, -0f, 1e30f })
        {
            var ts = ReadTensors(fcnn);
            Find(ts, "bn0.running_var").Values[3] = v;
            add("bn0.running_var[3] = " + v.ToString("R", CultureInfo.InvariantCulture) + (v == 0 && 1 / v < 0 ? " (negative zero)" : ""), WithTensors(fcnn, ts), Load);
        }
        {
            var ts = ReadTensors(fcnn);
            Find(ts, "fc0.weight").Values[0] = float.NaN;
            add("a NaN weight", WithTensors(fcnn, ts), "tensor 'fc0.weight' holds NaN or Inf values");
            ts = ReadTensors(fcnn);
            Find(ts, "bn0.running_mean").Values[0] = float.NegativeInfinity;
            add("an infinite running mean", WithTensors(fcnn, ts), "tensor 'bn0.running_mean' holds NaN or Inf values");
        }

        // architecture.io (model_io_from_json: frame_inputs 1..65536, context 1..256, outputs
        // 1..65536, 0 to 64 finger sizes each 1..65536).
        add("io.context 256 (the limit), transformer", EditHeaderAll(tr, "\"context\": 1\\b", "\"context\": 256"), Load);
        add("io.context 257, transformer", EditHeaderAll(tr, "\"context\": 1\\b", "\"context\": 257"), "header.architecture.io.context: expected an integer in 1..256, got 257");
        add("io.context 1024, transformer", EditHeaderAll(tr, "\"context\": 1\\b", "\"context\": 1024"), "header.architecture.io.context: expected an integer in 1..256");
        add("io.context 0", EditHeaderAll(tr, "\"context\": 1\\b", "\"context\": 0"), "header.architecture.io.context");
        add("io.context 1.0 (an integral number)", EditHeader(tr, "(\"io\": \\{[^}]*\"context\": )1\\b", "${1}1.0"), Load);
        add("io.context 1.5", EditHeader(tr, "(\"io\": \\{[^}]*\"context\": )1\\b", "${1}1.5"), "header.architecture.io.context: expected an integer in 1..256, got 1.5");
        add("io.frame_inputs 3", EditHeader(fcnn, "(\"frame_inputs\": )4", "${1}3"), "inputs per frame");
        add("io.frame_inputs 0", EditHeader(fcnn, "(\"frame_inputs\": )4", "${1}0"), "header.architecture.io.frame_inputs: expected an integer in 1..65536");
        add("io.outputs 0", EditHeader(fcnn, "(\"outputs\": )[0-9]+", "${1}0"), "header.architecture.io.outputs: expected an integer in 1..65536");
        add("io.outputs 65537", EditHeader(fcnn, "(\"outputs\": )[0-9]+", "${1}65537"), "header.architecture.io.outputs: expected an integer in 1..65536");
        add("io.finger_sizes with 65 entries", EditHeader(fcnn, "\"finger_sizes\": \\[[^\\]]*\\]", "\"finger_sizes\": [" + string.Join(",", new string[65].Filled("1")) + "]"), "header.architecture.io.finger_sizes: expected a list of 0 to 64 integers");
        add("io.finger_sizes entry 0", EditHeader(fcnn, "(\"finger_sizes\": \\[\\s*)[0-9]+", "${1}0"), "header.architecture.io.finger_sizes");
        add("io.finger_sizes missing", EditHeader(fcnn, "\"finger_sizes\": \\[[^\\]]*\\],?", ""), "'finger_sizes'");
        add("an unknown io key", EditHeader(fcnn, "\"io\": \\{", "\"io\": {\"extra\": 1, "), "header.architecture.io: unknown key 'extra'");

        // FCNN options (FcnnOptions::from_json).
        add("leaky_slope 1 (the limit)", EditHeader(fcnn, "(\"leaky_slope\": )" + Num, "${1}1"), Load);
        add("leaky_slope 0", EditHeader(fcnn, "(\"leaky_slope\": )" + Num, "${1}0"), Load);
        add("leaky_slope 1.5", EditHeader(fcnn, "(\"leaky_slope\": )" + Num, "${1}1.5"), "header.architecture.leaky_slope: expected a number in [0, 1], got 1.5");
        add("leaky_slope -0.01", EditHeader(fcnn, "(\"leaky_slope\": )" + Num, "${1}-0.01"), "header.architecture.leaky_slope");
        add("dropout 1", EditHeader(fcnn, "(\"dropout\": )" + Num, "${1}1"), "header.architecture.dropout: expected a number in [0, 1)");
        add("dropout 0.99", EditHeader(fcnn, "(\"dropout\": )" + Num, "${1}0.99"), Load);
        add("hidden [8.0] (an integral number)", EditHeader(fcnn, "(\"hidden\": \\[\\s*)8", "${1}8.0"), Load);
        add("hidden [8.5]", EditHeader(fcnn, "(\"hidden\": \\[\\s*)8", "${1}8.5"), "header.architecture.hidden: expected a list of 1 to 256 integers");
        add("hidden []", EditHeader(fcnn, "\"hidden\": \\[[^\\]]*\\]", "\"hidden\": []"), "header.architecture.hidden: expected a list of 1 to 256 integers");
        add("hidden with 257 layers", EditHeader(fcnn, "\"hidden\": \\[[^\\]]*\\]", "\"hidden\": [" + string.Join(",", new string[257].Filled("8")) + "]"), "header.architecture.hidden: expected a list of 1 to 256");
        add("hidden [65537]", EditHeader(fcnn, "(\"hidden\": \\[\\s*)8", "${1}65537"), "header.architecture.hidden");
        add("between 'pooling'", EditHeader(fcnn, "\"batchnorm\"", "\"pooling\""), "'pooling' is not one of batchnorm, dropout, none");
        add("type 'cnn'", EditHeader(fcnn, "\"type\": \"fcnn\"", "\"type\": \"cnn\""), "header.architecture.type");
        add("an unknown architecture key", EditHeader(fcnn, "\"architecture\": \\{", "\"architecture\": {\"extra\": 1, "), "header.architecture: unknown key 'extra'");
        add("fcnn parameters over 2^28", EditHeader(EditHeader(fcnn, "(\"hidden\": \\[\\s*)8", "${1}65536, 65536"), "\"between\": \\[[^\\]]*\\]", "\"between\": [\"none\", \"none\"]"),
            "parameters, more than the limit of 268,435,456");

        // Transformer options (TransformerOptions::from_json, the HandTransformer constructor).
        add("d_model 33 (odd)", EditHeader(tr, "(\"d_model\": )[0-9]+", "${1}33"), "header.architecture.d_model: must be even");
        add("d_model 1", EditHeader(tr, "(\"d_model\": )[0-9]+", "${1}1"), "header.architecture.d_model: expected an integer in 2..65536");
        add("d_model 65538", EditHeader(tr, "(\"d_model\": )[0-9]+", "${1}65538"), "header.architecture.d_model: expected an integer in 2..65536");
        add("heads 3 (does not divide 32)", EditHeader(tr, "(\"heads\": )[0-9]+", "${1}3"), "header.architecture.heads: 3 does not divide d_model 32");
        add("heads 0", EditHeader(tr, "(\"heads\": )[0-9]+", "${1}0"), "header.architecture.heads: expected an integer in 1..65536");
        add("heads 2.0 (an integral number)", EditHeader(tr, "(\"heads\": )2\\b", "${1}2.0"), Load);
        add("layers 257", EditHeader(tr, "(\"layers\": )[0-9]+", "${1}257"), "header.architecture.layers: expected an integer in 0..256");
        add("layers -1", EditHeader(tr, "(\"layers\": )[0-9]+", "${1}-1"), "header.architecture.layers");
        add("ff 0", EditHeader(tr, "(\"ff\": )[0-9]+", "${1}0"), "header.architecture.ff: expected an integer in 1..65536");
        add("embed_hidden 65537", EditHeader(tr, "(\"embed_hidden\": )[0-9]+", "${1}65537"), "header.architecture.embed_hidden");
        add("head_hidden 0", EditHeader(tr, "(\"head_hidden\": )[0-9]+", "${1}0"), "header.architecture.head_hidden");
        add("synergy_outputs -1", EditHeader(tr, "(\"synergy_outputs\": )[0-9]+", "${1}-1"), "header.architecture.synergy_outputs");
        add("transformer dropout 1", EditHeader(tr, "(\"dropout\": )" + Num, "${1}1"), "header.architecture.dropout");
        add("transformer parameters over 2^28", EditHeader(EditHeader(tr, "(\"d_model\": )[0-9]+", "${1}65536"), "(\"layers\": )[0-9]+", "${1}200"),
            "parameters, more than the limit of 268,435,456");
        add("d_model 65536, context 1024, no layers (a 2.4 MB file)", TransformerOfSizes(tr, 65536, 1, 0, 1, 1, 1, 1024, new[] { 12, 12, 12, 12, 12 }),
            "header.architecture.io.context: expected an integer in 1..256, got 1024");
        add("d_model 65536, context 256, no layers (a 2.4 MB file)", TransformerOfSizes(tr, 65536, 1, 0, 1, 1, 1, 256, new[] { 12, 12, 12, 12, 12 }), Load);
        add("d_model 64, context 256, 2 layers", TransformerOfSizes(tr, 64, 4, 2, 32, 8, 8, 256, new[] { 12, 12, 12, 12, 12 }), Load);
        add("finger_sizes summing to more than outputs", EditHeader(tr, "(\"finger_sizes\": \\[\\s*)[0-9]+", "${1}13"), "finger_sizes sum to");

        // Layout and encoding.
        add("layout.n_angles 27.0 (not a JSON integer)", EditHeader(fcnn, "(\"n_angles\": )27", "${1}27.0"), "header.layout.n_angles");
        add("layout.n_angles 26", EditHeader(fcnn, "(\"n_angles\": )27", "${1}26"), "header.layout.n_angles");
        add("layout.letters 'TMI'", EditHeader(fcnn, "\"letters\": \"TIM\"", "\"letters\": \"TMI\""), "header.layout.letters");
        add("an unknown layout key", AddKey(fcnn, "layout", "\"x\": 1"), "header.layout: unknown key 'x'");
        add("an unknown encoding key", AddKey(fcnn, "encoding", "\"x\": 1"), "header.encoding: unknown key 'x'");
        add("encoding.name 'euler'", EditHeader(fcnn, "\"euler-sincos\"", "\"euler\""), "header.encoding.name");
        add("quat reference all zero", EditHeader(tr, "\"reference\": \\[\\s*\\[[^\\]]*\\]", "\"reference\": [[0, 0, 0, 0]"), "header.encoding.reference[0]");

        // Synergy and preprocessing.
        add("synergy.mode 'bogus'", EditHeader(pca, "\"mode\": \"pca-output\"", "\"mode\": \"bogus\""), "header.synergy.mode");
        add("synergy.pca.n_components 10.0 (an integral number)", EditHeader(pca, "(\"n_components\": )10", "${1}10.0"), Load);
        add("synergy.pca.type 'ICA'", EditHeader(pca, "\"PCA\"", "\"ICA\""), "header.synergy.pca.type");
        add("synergy.pca without mean", EditHeader(pca, "\"mean\": \\[[^\\]]*\\],\\s*\"n_components\"", "\"n_components\""), "'mean'");
        add("autoencoder latent 0", EditHeader(ae, "(\"latent\": )[0-9]+", "${1}0"), "header.synergy.autoencoder.latent: expected an integer in 1..65536");
        add("an unknown autoencoder key", EditHeader(ae, "\"autoencoder\": \\{", "\"autoencoder\": {\"x\": 1, "), "header.synergy.autoencoder: unknown key 'x'");
        add("preprocessing.context 2 (architecture says 1)", EditHeader(fcnn, "(\"preprocessing\": \\{[^{}]*\"context\": )1", "${1}2"), "header.preprocessing.context is 2 but header.architecture.io.context is 1");
        add("preprocessing.context 1.0 (not a JSON integer)", EditHeader(fcnn, "(\"preprocessing\": \\{[^{}]*\"context\": )1", "${1}1.0"), "header.preprocessing.context is 1");
        add("preprocessing without context", EditHeader(fcnn, "(\"preprocessing\": \\{[^{}]*)\"context\": 1,", "${1}"), Load);

        // Both refuse a key given twice, read or not.
        add("a duplicate key in the scaler", AddKey(fcnn, "scaler", "\"type\": \"StandardScaler\""), "duplicate key \"type\"");
        // The difference (docs/reliability.md): C# refuses it, C++ loads it.
        add("synergy.pca.n_components 10.5 (C++ reads 10)", EditHeader(pca, "(\"n_components\": )10", "${1}10.5"), "!header.synergy.pca.n_components: expected an integer");

        // The JSON text itself.
        add("training nested 64 levels deep (the limit)", AddKey(fcnn, "training", "\"deep\": " + new string('[', 62) + new string(']', 62)), Load);
        add("training nested 65 levels deep", AddKey(fcnn, "training", "\"deep\": " + new string('[', 63) + new string(']', 63)), "nesting deeper than 64 levels");
        add("training holding 1e400", AddKey(fcnn, "training", "\"x\": 1e400"), "out of the range of a double");
        add("training holding a duplicate key (not read)", AddKey(fcnn, "training", "\"x\": {\"a\": 1, \"a\": 2}"), "duplicate key \"a\"");
        add("a duplicate key among the dropped members of a kept record", AddKey(fcnn, "training", "\"y\": 1, \"y\": 2"), "duplicate key \"y\"");
        add("a header of 11 MB (in training)", AddKey(fcnn, "training", "\"bulk\": [" + Repeat("[],", 3700000) + "[]]"), Load);
        add("a header of 11 MB (in an unknown scaler key)", AddKey(fcnn, "scaler", "\"bulk\": [" + Repeat("{},", 3700000) + "{}]"), Load);

        // Finite weights that overflow: csv and serve replace such replies, so must C#.
        foreach (var o in Overflows(big)) add(o.Key, o.Value, Load);

        // Seeded random single-bit flips anywhere after the prefix, checksums rewritten.
        var rng = new Random(25);
        for (int i = 0; i < 300; ++i)
        {
            int at = 24 + rng.Next(fcnn.Length - 24), bit = rng.Next(8);
            add("flip byte " + at + " bit " + bit, FlipRewritten(fcnn, at, bit), "?");
        }
        using (var w = new StreamWriter(Path.Combine(dir, "cases.txt")))
        {
            foreach (Case c in cases) w.WriteLine(c.File + "\t" + c.Label + "\t" + c.Expect);
        }
        Console.WriteLine("craft: wrote " + cases.Count + " files to " + dir);
    }

    static string Repeat(string s, int n)
    {
        var b = new StringBuilder(s.Length * n);
        for (int i = 0; i < n; ++i) b.Append(s);
        return b.ToString();
    }

    static string[] Filled(this string[] a, string v)
    {
        for (int i = 0; i < a.Length; ++i) a[i] = v;
        return a;
    }

    // Copies of a quat model whose finite values overflow float32 for some inputs, or for all.
    static List<KeyValuePair<string, byte[]>> Overflows(byte[] model)
    {
        var list = new List<KeyValuePair<string, byte[]>>();
        // The mean and scale of the first joint's quaternion w at 3.4e38 and 3e38 (legal floats):
        // the scaler's inverse gives +Inf wherever the network's scaled output z exceeds 0.001
        // (the 1-epoch fixture's z lies in about [-0.25, 0.04] here), and the quaternion's angles
        // are NaN; below that w is huge and finite and the joint's rotation well defined (near
        // identity), so the finite replies can be compared.
        string num = "-?[0-9][-0-9.e+E]*";
        list.Add(new KeyValuePair<string, byte[]>("a scaler mean and scale of 3.4e38 and 3e38 (overflow for some inputs)",
            EditHeader(EditHeader(model, "(\"scaler\": \\{\\s*\"mean\": \\[\\s*)" + num, "${1}3.4e38"), "(\"scale\": \\[\\s*)" + num, "${1}3e38")));
        // The output layer's weights at +-3e38: Inf - Inf for every input, the all-zero one too.
        var ts = ReadTensors(model);
        TensorData w = Find(ts, "out.weight");
        for (int k = 0; k < w.Values.Length; ++k) w.Values[k] = k % 2 == 0 ? 3e38f : -3e38f;
        list.Add(new KeyValuePair<string, byte[]>("output weights of +-3e38 (overflow for every input)", WithTensors(model, ts)));
        return list;
    }

    // ------------------------------------------------------------------------------ judge

    static void Judge(string[] args)
    {
        string dir = Arg(args, "dir");
        Csv probe = ReadCsv(Arg(args, "probe"));
        var cpp = new Dictionary<string, string[]>();
        foreach (string line in File.ReadAllLines(Path.Combine(dir, "cpp.txt")))
        {
            string[] f = line.Split(new[] { '\t' }, 3);
            cpp[f[0]] = f;
        }
        int both = 0, neither = 0, named = 0, flips = 0, flipLoads = 0, compared = 0, replaced = 0, differ = 0, documented = 0;
        foreach (string line in File.ReadAllLines(Path.Combine(dir, "cases.txt")))
        {
            string[] c = line.Split('\t');
            string file = c[0], label = c[1], expect = c[2];
            bool isFlip = expect == "?";
            bool differs = expect.StartsWith("!");
            if (differs) expect = expect.Substring(1);
            if (isFlip) ++flips;
            bool cppLoads = cpp[file][1] == "0";
            string cppSays = cpp[file].Length > 2 ? cpp[file][2] : "";
            Check(cppLoads || cpp[file][1] == "1", label + " (" + file + "): handretarget-predict csv exited " + cpp[file][1] + ", not 0 or 1: " + cppSays);
            HandRetargetModel model = null;
            string refusal = null;
            try
            {
                model = HandRetargetModel.Load(File.ReadAllBytes(Path.Combine(dir, file)), file, HandRetargetKernel.Vector4);
            }
            catch (HandRetargetModelException e)
            {
                refusal = e.Message;
            }
            catch (Exception e)
            {
                Check(false, label + ": " + e.GetType().Name + " instead of HandRetargetModelException: " + e.Message);
                continue;
            }
            if (model != null && !cppLoads)
            {
                Check(false, label + " (" + file + "): C# loads it, C++ refuses it: " + cppSays);
                continue;
            }
            if (differs)
            {
                Check(cppLoads && model == null && refusal.Contains(expect),
                      label + ": a documented difference no longer holds (C++ " + (cppLoads ? "loads" : "refuses") + ", C# " + (refusal ?? "loads") + ")");
                if (model == null) Console.WriteLine("  C++ loads, C# refuses (documented) " + label + "\n    C#:  " + refusal);
                ++documented;
                continue;
            }
            if (model == null && cppLoads)
            {
                Check(false, label + " (" + file + "): C++ loads it, C# refuses it: " + refusal);
                continue;
            }
            if (model == null)
            {
                ++neither;
                if (!isFlip)
                {
                    Check(expect != "-", label + ": both refuse a file that should load: " + refusal + " / C++: " + cppSays);
                    bool ok = refusal.StartsWith(file + ": ") && refusal.Contains(expect);
                    Check(ok, label + ": the C# message \"" + refusal + "\" lacks \"" + expect + "\"");
                    if (ok) ++named;
                    Console.WriteLine("  both refuse " + label + "\n    C#:  " + refusal + "\n    C++: " + cppSays);
                }
                continue;
            }
            ++both;
            if (isFlip) ++flipLoads;
            else Check(expect == "-", label + ": both load a file that should be refused for \"" + expect + "\"");
            // Both loaded: C#'s replies for the probe inputs are finite and C++'s (guard included).
            Csv expected = ReadCsv(Path.Combine(dir, file + ".csv"));
            // A flipped exponent bit can make a weight huge but finite: the two runtimes then sum
            // numbers of 1e30 in another order and may differ anywhere, so for flips a
            // difference is counted, not failed; the crafted files must agree.
            int before = failures;
            soft = isFlip;
            Compare(model, file + " (" + label + ")", probe, expected, 1e-3);
            soft = false;
            if (isFlip && failures > before) ++differ;
            if (isFlip) failures = before;
            // Finite, whatever C++ computed.
            HandRetargetStream s = model.CreateStream();
            var glove = new float[4];
            var angles = new float[model.AngleCount];
            for (int r = 0; r < probe.Count; ++r)
            {
                for (int i = 0; i < 4; ++i) glove[i] = (float)probe.Get(r, probe.Column(InputColumns[i]));
                s.Predict(glove, angles);
                foreach (float a in angles) Check(a > -180f && a <= 180f, label + ": row " + r + " has angle " + a);
            }
            replaced += s.NonFiniteOutputs > 0 ? 1 : 0;
            ++compared;
            if (!isFlip) Console.WriteLine("  both load " + label + (s.NonFiniteOutputs > 0 ? " (" + s.NonFiniteOutputs + " of " + probe.Count + " replies replaced)" : ""));
        }
        Console.WriteLine("judge: " + (both + neither + documented) + " files: both load " + both + ", both refuse " + neither + ", C++ loads and C# refuses " + documented + " (the documented differences); " + named +
                          " crafted refusals name the field; " + flips + " random flips (checksums rewritten), " + flipLoads +
                          " of them load; replies compared with C++'s for " + compared + " loaded files (" + differ + " flipped files differ), " + replaced + " with non-finite replies replaced");
    }

    // ------------------------------------------------------------------------------ sweep

    sealed class SweepStats
    {
        public int Loaded, Refused, Replies;
        public long WorstAllocated, WorstRetained;
        public string WorstAllocatedLabel = "", WorstRetainedLabel = "";
        public double WorstMs;
        public string WorstMsLabel = "";
    }

    static readonly float[][] SweepInputs =
    {
        new[] { 0f, 0f, 0f, 0f }, new[] { 1f, 1f, 1f, 1f }, new[] { 0.5f, 0.25f, 0.75f, 0.1f }, new[] { float.NaN, 0.3f, float.PositiveInfinity, 0.9f },
        new[] { -5f, 7f, 1e30f, float.NegativeInfinity }, new[] { 0.9f, 0.95f, 0.2f, 0.6f }, new[] { 1.5e-45f, 0.999999f, 1e-6f, 1f },
    };

    // Loads bytes; a model that loads must give finite angles in (-180, 180] for SweepInputs.
    // measure: also the memory the loaded model (or the failed load) keeps, with full collections.
    static void Attempt(byte[] bytes, string label, SweepStats st, bool measure = false)
    {
        long retainedBefore = measure ? GC.GetTotalMemory(true) : 0;
        long allocBefore = GC.GetAllocatedBytesForCurrentThread();
        var clock = Stopwatch.StartNew();
        HandRetargetModel model = null;
        try
        {
            model = HandRetargetModel.Load(bytes, "sweep.hrm", HandRetargetKernel.Vector4);
        }
        catch (HandRetargetModelException e)
        {
            ++st.Refused;
            if (measure) Console.WriteLine("    refused: " + (e.Message.Length > 200 ? e.Message.Substring(0, 200) + "..." : e.Message));
        }
        catch (Exception e)
        {
            Check(false, label + ": " + e.GetType().Name + " instead of HandRetargetModelException: " + e.Message);
        }
        double ms = clock.Elapsed.TotalMilliseconds;
        long allocated = GC.GetAllocatedBytesForCurrentThread() - allocBefore;
        long retained = measure ? GC.GetTotalMemory(true) - retainedBefore : 0;
        if (model != null)
        {
            ++st.Loaded;
            var angles = new float[model.AngleCount];
            HandRetargetStream s = model.CreateStream();
            foreach (float[] g in SweepInputs)
            {
                s.Predict(g, angles);
                ++st.Replies;
                for (int a = 0; a < angles.Length; ++a)
                {
                    if (!(angles[a] > -180f && angles[a] <= 180f))
                    {
                        Check(false, label + ": angle " + a + " is " + angles[a]);
                        break;
                    }
                }
            }
        }
        if (allocated > st.WorstAllocated) { st.WorstAllocated = allocated; st.WorstAllocatedLabel = label; }
        if (retained > st.WorstRetained) { st.WorstRetained = retained; st.WorstRetainedLabel = label; }
        if (ms > st.WorstMs) { st.WorstMs = ms; st.WorstMsLabel = label; }
        if (measure)
        {
            Console.WriteLine(string.Format(CultureInfo.InvariantCulture, "  {0}: {1:F1} MB file, {2}; {3:F1} MB allocated, {4:F1} MB kept, {5:F0} ms",
                label, bytes.Length / 1e6, model != null ? "loads" : "refused", allocated / 1e6, retained / 1e6, ms));
            // A load may keep what the model's tensors need, in proportion to the file's size, not
            // what the size fields ask for.
            Check(retained < (16L << 20) + 4L * bytes.Length, label + ": the load keeps " + retained + " bytes");
            Check(allocated < (64L << 20) + 8L * bytes.Length, label + ": the load allocated " + allocated + " bytes");
        }
        GC.KeepAlive(model);
    }

    static KeyValuePair<string, Func<byte[]>> Big(string label, Func<byte[]> make)
    {
        return new KeyValuePair<string, Func<byte[]>>(label, make);
    }

    static byte[] PutU64(byte[] file, int at, ulong v)
    {
        var f = (byte[])file.Clone();
        BitConverter.GetBytes(v).CopyTo(f, at);
        return f;
    }

    // A copy of file with member (JSON text: "name": value-start) inserted after the first match
    // of anchor (a regular expression), then n copies of unit and then close: built as bytes, as
    // a 100 MB string would need 200 MB, and with the file checksum of version 2.
    static byte[] Bulk(byte[] file, string anchor, string member, string unit, int n, string close)
    {
        Parts p = Split(file);
        Match m = Regex.Match(p.Header, anchor);
        if (!m.Success) throw new ArgumentException("no " + anchor + " in the header");
        int at = m.Index + m.Length;
        byte[] head = Encoding.UTF8.GetBytes(p.Header.Substring(0, at) + member);
        byte[] u = Encoding.UTF8.GetBytes(unit);
        byte[] tail = Encoding.UTF8.GetBytes(close + ", " + p.Header.Substring(at));
        long h = head.Length + (long)u.Length * n + tail.Length;
        var f = new byte[24 + h + p.Data.Length];
        Encoding.ASCII.GetBytes("HRTMODEL").CopyTo(f, 0);
        PutU32(f, 8, 2);
        BitConverter.GetBytes((ulong)h).CopyTo(f, 16);
        int o = 24;
        head.CopyTo(f, o);
        o += head.Length;
        for (int i = 0; i < n; ++i, o += u.Length) Buffer.BlockCopy(u, 0, f, o, u.Length);
        tail.CopyTo(f, o);
        o += tail.Length;
        p.Data.CopyTo(f, o);
        PutU32(f, 12, ModelFile.Crc32(f, 16, f.Length - 16));
        return f;
    }

    static void Sweep(string[] args)
    {
        var clock = Stopwatch.StartNew();
        byte[] v2 = File.ReadAllBytes(Arg(args, "model"));
        byte[] tr = File.ReadAllBytes(Arg(args, "transformer"));
        byte[] v1 = (byte[])v2.Clone();
        PutU32(v1, 8, 1);
        PutU32(v1, 12, 0);
        var st = new SweepStats();
        int cases = 0;

        // Every truncation of both versions.
        for (int n = 0; n < v2.Length; ++n)
        {
            var cut = new byte[n];
            Array.Copy(v2, cut, n);
            Attempt(cut, "version 2 truncated to " + n + " bytes", st);
            Array.Copy(v1, cut, n);
            Attempt(cut, "version 1 truncated to " + n + " bytes", st);
            cases += 2;
        }
        Console.WriteLine("  truncations: " + cases + " (every length of both versions), " + st.Loaded + " loaded; " + clock.Elapsed.TotalSeconds.ToString("F1", CultureInfo.InvariantCulture) + " s");

        // Seeded random bit flips: version 1 as it is (its header has no checksum), version 2 as
        // it is (all refused by the file checksum) and with both checksums rewritten.
        var rng = new Random(2025);
        int flipCases = 0, loadedBefore = st.Loaded;
        for (int i = 0; i < 500; ++i)
        {
            int at = 16 + rng.Next(v2.Length - 16), bit = rng.Next(8);
            var f = (byte[])v1.Clone();
            f[at] ^= (byte)(1 << bit);
            Attempt(f, "version 1, byte " + at + " bit " + bit + " flipped", st);
            f = (byte[])v2.Clone();
            f[at] ^= (byte)(1 << bit);
            Attempt(f, "version 2, byte " + at + " bit " + bit + " flipped", st);
            if (at >= 24)
            {
                Attempt(FlipRewritten(v2, at, bit), "version 2, byte " + at + " bit " + bit + " flipped, checksums rewritten", st);
                ++flipCases;
            }
            flipCases += 2;
        }
        cases += flipCases;
        Console.WriteLine("  bit flips: " + flipCases + " (seed 2025), " + (st.Loaded - loadedBefore) + " loaded; " + clock.Elapsed.TotalSeconds.ToString("F1", CultureInfo.InvariantCulture) + " s");

        // Size fields set huge, the checksums rewritten so the loader reads them.
        Console.WriteLine("  size fields set huge:");
        var huge = new List<KeyValuePair<string, byte[]>>();
        foreach (ulong len in new ulong[] { ulong.MaxValue, 1UL << 63, 1UL << 32, int.MaxValue, 100UL << 20, (100UL << 20) + 1, (ulong)v2.Length - 24, (ulong)v2.Length })
        {
            byte[] f = PutU64(v2, 16, len);
            PutU32(f, 12, ModelFile.Crc32(f, 16, f.Length - 16));
            huge.Add(new KeyValuePair<string, byte[]>("header length " + len, f));
        }
        Func<string, string, string, byte[]> edit = (file, pattern, by) => EditHeader(file == "tr" ? tr : v2, pattern, by);
        huge.Add(new KeyValuePair<string, byte[]>("data_bytes 2^64-1", edit("", "(\"data_bytes\": )[0-9]+", "${1}18446744073709551615")));
        huge.Add(new KeyValuePair<string, byte[]>("a tensor shape [2^32, 2^32]", edit("", "(\"shape\": \\[\\s*)[0-9]+,\\s*[0-9]+", "${1}4294967296, 4294967296")));
        huge.Add(new KeyValuePair<string, byte[]>("a tensor shape [2^31, 1]", edit("", "(\"shape\": \\[\\s*)[0-9]+,\\s*[0-9]+", "${1}2147483648, 1")));
        huge.Add(new KeyValuePair<string, byte[]>("a tensor offset 2^63", edit("", "(\"offset\": )[0-9]+", "${1}9223372036854775808")));
        huge.Add(new KeyValuePair<string, byte[]>("fcnn hidden [65536, 65536, 65536]", edit("", "(\"hidden\": \\[)[^\\]]*", "${1}65536, 65536, 65536")));
        huge.Add(new KeyValuePair<string, byte[]>("fcnn context 256", edit("", "(\"io\": \\{[^}]*\"context\": )1", "${1}256")));
        huge.Add(new KeyValuePair<string, byte[]>("fcnn outputs 65536", edit("", "(\"outputs\": )[0-9]+", "${1}65536")));
        huge.Add(new KeyValuePair<string, byte[]>("finger_sizes 64 x 65536", edit("", "\"finger_sizes\": \\[[^\\]]*\\]", "\"finger_sizes\": [" + string.Join(",", new string[64].Filled("65536")) + "]")));
        huge.Add(new KeyValuePair<string, byte[]>("sincos_indices of 100000 entries", edit("", "\"sincos_indices\": \\[[^\\]]*\\]", "\"sincos_indices\": [" + string.Join(",", new string[100000].Filled("3")) + "]")));
        huge.Add(new KeyValuePair<string, byte[]>("transformer d_model 65536", edit("tr", "(\"d_model\": )[0-9]+", "${1}65536")));
        huge.Add(new KeyValuePair<string, byte[]>("transformer layers 256", edit("tr", "(\"layers\": )[0-9]+", "${1}256")));
        huge.Add(new KeyValuePair<string, byte[]>("transformer ff, embed_hidden, head_hidden 65536",
            EditHeader(EditHeader(edit("tr", "(\"ff\": )[0-9]+", "${1}65536"), "(\"embed_hidden\": )[0-9]+", "${1}65536"), "(\"head_hidden\": )[0-9]+", "${1}65536")));
        huge.Add(new KeyValuePair<string, byte[]>("transformer context 256", EditHeaderAll(tr, "\"context\": [0-9]+", "\"context\": 256")));
        huge.Add(new KeyValuePair<string, byte[]>("transformer d_model 65536, context 1024, no layers (2.4 MB)", TransformerOfSizes(tr, 65536, 1, 0, 1, 1, 1, 1024, new[] { 12, 12, 12, 12, 12 })));
        huge.Add(new KeyValuePair<string, byte[]>("transformer d_model 65536, context 256, no layers (2.4 MB)", TransformerOfSizes(tr, 65536, 1, 0, 1, 1, 1, 256, new[] { 12, 12, 12, 12, 12 })));
        huge.Add(new KeyValuePair<string, byte[]>("transformer d_model 256, context 256, 1 layer, ff 4096 (a valid 9 MB file)", TransformerOfSizes(tr, 256, 1, 1, 4096, 1, 1, 256, new[] { 12, 12, 12, 12, 12 })));
        foreach (var kv in huge) Attempt(kv.Value, kv.Key, st, true);
        cases += huge.Count;

        // Large headers: up to the 100 MiB cap, in parts the runtime does not keep (they load)
        // and in parts it keeps (refused past the value limits, before they are built).
        Console.WriteLine("  large headers:");
        // Made one at a time: together they would be 280 MB.
        var big = new List<KeyValuePair<string, Func<byte[]>>>
        {
            Big("11 MB of empty arrays in training", () => Bulk(v2, "\"training\": \\{", "\"bulk\": [", "[],", 3700000, "[]]")),
            Big("33 MB of empty objects in an unknown scaler key", () => Bulk(v2, "\"scaler\": \\{", "\"bulk\": [", "{},", 11000000, "{}]")),
            Big("100 MiB (the cap) of numbers in an unknown scaler key", () => Bulk(v2, "\"scaler\": \\{", "\"bulk\": [", "1e5,", 26210000, "1]")),
            Big("11 MB of unknown keys in a tensor record", () => Bulk(v2, "\"tensors\": \\[\\s*\\{", "\"note\": [", "{\"a\": 1},", 1100000, "{}]")),
            Big("33 MB of empty arrays in an unknown architecture key", () => Bulk(v2, "\"architecture\": \\{", "\"bulk\": [", "[],", 11000000, "[]]")),
            Big("11 MB of numbers in the scaler's mean", () => Bulk(v2, "\"mean\": \\[", "", "0.5,", 2750000, "0")),
            Big("an 11 MB string as the format", () => Bulk(v2, "^\\{", "\"format\": \"", "abc", 3700000, "\"")),
            Big("an 11 MB key in the architecture", () => Bulk(v2, "\"architecture\": \\{", "\"", "abc", 3700000, "\": 1")),
        };
        foreach (var kv in big)
        {
            Attempt(kv.Value(), kv.Key, st, true);
            ++cases;
        }
        Check(st.Loaded > 0 && st.Refused > 0, "the sweep both loads and refuses files");
        string status = File.Exists("/proc/self/status") ? File.ReadAllText("/proc/self/status") : "";
        Match hwm = Regex.Match(status, "VmHWM:\\s*([0-9]+) kB");
        Console.WriteLine(string.Format(CultureInfo.InvariantCulture,
            "sweep: {0} files in {1:F1} s: {2} loaded ({3} replies, all finite in (-180, 180]), {4} refused; most allocated by one load {5:F1} MB ({6}), " +
            "most kept {7:F1} MB ({8}), slowest {9:F0} ms ({10}); process peak resident {11}",
            cases, clock.Elapsed.TotalSeconds, st.Loaded, st.Replies, st.Refused, st.WorstAllocated / 1e6, st.WorstAllocatedLabel,
            st.WorstRetained / 1e6, st.WorstRetainedLabel, st.WorstMs, st.WorstMsLabel, hwm.Success ? hwm.Groups[1].Value + " kB" : "unknown"));
    }
}
