// Tests of apps/unity/Runtime's in-process model runtime (HandRetargetModel, HandRetargetStream),
// run by runtime_test.sh under Mono. Each command prints what it checked and exits non-zero on
// the first failure.
//   parity --model M [--kernels plain,vector4] [--tolerance DEG] --compare glove.csv angles.csv [...]
//       For each kernel and file pair: Predict over every row in order (one stream) and compare
//       with `handretarget-predict csv`'s angles: per joint the geodesic angle between the two rotations R = Ry(y) Rx(x) Rz(z)
//       (Unity's Quaternion.Euler order), so the twin triples of one rotation compare equal.
//   badfiles --model M
//       Corrupt copies of a (small) model file: truncated at every byte offset, flipped bits,
//       wrong versions, NaN weights, wrong shapes, ...; each must be a HandRetargetModelException
//       whose message says what is wrong. Also checks the version 2 conversion loads.
//   alloc --model M [--overflow Q]
//       Heap bytes allocated by Predict after the first call (must be 0), with both kernels; with
//       --overflow also on copies of Q whose replies overflow (the finite-reply guard's path).
//   craft, judge, sweep
//       The loader against the C++ one, and under hostile files: LoaderTest.cs.
//   json
//       The strict JSON reader accepts valid and refuses invalid text.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;
using System.Text;
using System.Text.RegularExpressions;
using HandRetarget;

static partial class RuntimeTest
{
    static int failures;
    // Set while a check's failure is counted by its caller instead of reported.
    static bool soft;

    static void Check(bool ok, string what)
    {
        if (!ok)
        {
            if (!soft) Console.WriteLine("FAIL: " + what);
            ++failures;
        }
    }

    static string Arg(string[] args, string name, string fallback = null)
    {
        for (int i = 1; i + 1 < args.Length; ++i)
            if (args[i] == "--" + name) return args[i + 1];
        if (fallback == null) throw new ArgumentException("missing --" + name);
        return fallback;
    }

    static int Main(string[] args)
    {
        try
        {
            switch (args.Length > 0 ? args[0] : "")
            {
                case "parity": Parity(args); break;
                case "filters": Filters(); break;
                case "badfiles": BadFiles(args); break;
                case "alloc": Alloc(args); break;
                case "json": Json(); break;
                case "craft": Craft(args); break;
                case "judge": Judge(args); break;
                case "sweep": Sweep(args); break;
                default:
                    Console.WriteLine("usage: RuntimeTest.exe parity|filters|badfiles|alloc|json|craft|judge|sweep ...");
                    return 2;
            }
        }
        catch (Exception e)
        {
            Console.WriteLine("FAIL: " + e);
            return 1;
        }
        if (failures > 0)
        {
            Console.WriteLine(failures + " failure(s)");
            return 1;
        }
        return 0;
    }

    // ---------------------------------------------------------------------------------- CSV

    // Cells are parsed when read: a parity run reads 4 of a recording's ~50 columns.
    sealed class Csv
    {
        public string[] Header;
        public List<string[]> Rows = new List<string[]>();
        public int Count { get { return Rows.Count; } }
        public double Get(int row, int col) { return Number(Rows[row][col]); }
        public int Column(string name)
        {
            int c = Array.IndexOf(Header, name);
            if (c < 0) throw new InvalidDataException("no column " + name);
            return c;
        }
    }

    // Numbers as handretarget-predict reads them (std::from_chars): also nan/inf in any case.
    static double Number(string s)
    {
        double v;
        if (double.TryParse(s, NumberStyles.Float, CultureInfo.InvariantCulture, out v)) return v;
        string l = s.Trim().ToLowerInvariant().TrimStart('+');
        bool neg = l.StartsWith("-");
        string body = neg ? l.Substring(1) : l;
        if (body == "nan") return double.NaN;
        if (body == "inf" || body == "infinity") return neg ? double.NegativeInfinity : double.PositiveInfinity;
        throw new FormatException("not a number: \"" + s + "\"");
    }

    static Csv ReadCsv(string path)
    {
        var csv = new Csv();
        foreach (string line in File.ReadAllLines(path))
        {
            if (line.Trim().Length == 0) continue;
            string[] cells = line.Split(',');
            if (csv.Header == null)
            {
                csv.Header = Array.ConvertAll(cells, c => c.Trim());
                continue;
            }
            if (cells.Length != csv.Header.Length) throw new InvalidDataException(path + ": ragged row");
            csv.Rows.Add(cells);
        }
        return csv;
    }

    // ------------------------------------------------------------------------------- parity

    // R = Ry(y) Rx(x) Rz(z) of a Unity Euler triple in degrees, row-major.
    static double[] UnityEulerToMatrix(double xd, double yd, double zd)
    {
        double x = xd * Math.PI / 180, y = yd * Math.PI / 180, z = zd * Math.PI / 180;
        double cx = Math.Cos(x), sx = Math.Sin(x), cy = Math.Cos(y), sy = Math.Sin(y), cz = Math.Cos(z), sz = Math.Sin(z);
        return new[]
        {
            cy * cz + sy * sx * sz, -cy * sz + sy * sx * cz, sy * cx,
            cx * sz, cx * cz, -sx,
            -sy * cz + cy * sx * sz, sy * sz + cy * sx * cz, cy * cx
        };
    }

    // The angle of A^T B in degrees: atan2(|vee(M - M^T)|, trace(M) - 1), accurate near 0.
    static double GeodesicDegrees(double[] a, double[] b)
    {
        var m = new double[9];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                for (int k = 0; k < 3; ++k) m[3 * i + j] += a[3 * k + i] * b[3 * k + j];
        double sx = m[7] - m[5], sy = m[2] - m[6], sz = m[3] - m[1];
        return Math.Atan2(Math.Sqrt(sx * sx + sy * sy + sz * sz), m[0] + m[4] + m[8] - 1) * 180 / Math.PI;
    }

    static readonly string[] InputColumns = { "ThumbClosure", "IndexClosure", "MiddleClosure", "ThumbAbduction" };

    // --model M [--kernels plain,vector4] [--tolerance DEG] --compare INPUTS EXPECTED [--compare ...]
    static void Parity(string[] args)
    {
        string modelPath = Arg(args, "model");
        double tolerance = double.Parse(Arg(args, "tolerance", "1e-3"), CultureInfo.InvariantCulture);
        byte[] bytes = File.ReadAllBytes(modelPath);
        var pairs = new List<Csv[]>();
        for (int i = 1; i + 2 < args.Length; ++i)
        {
            if (args[i] == "--compare") pairs.Add(new[] { ReadCsv(args[i + 1]), ReadCsv(args[i + 2]) });
        }
        if (pairs.Count == 0) throw new ArgumentException("parity needs --compare INPUTS EXPECTED");
        foreach (string k in Arg(args, "kernels", "plain,vector4").Split(','))
        {
            HandRetargetKernel kernel = k == "plain" ? HandRetargetKernel.Plain : k == "vector4" ? HandRetargetKernel.Vector4 : (HandRetargetKernel)(-1);
            if (kernel != HandRetargetKernel.Plain && kernel != HandRetargetKernel.Vector4) throw new ArgumentException("--kernels: plain, vector4");
            HandRetargetModel model = HandRetargetModel.Load(bytes, modelPath, kernel);
            Console.WriteLine("model " + Path.GetFileName(modelPath) + ": " + model.Summary);
            string smooth = Arg(args, "smooth", "");
            bool mirror = Array.IndexOf(args, "--mirror") >= 0;
            foreach (Csv[] p in pairs) Compare(model, Path.GetFileName(modelPath), p[0], p[1], tolerance, smooth, mirror);
        }
    }

    // smooth: "" or "MIN_CUTOFF,BETA" as handretarget-predict csv --smooth took it; mirror: --mirror.
    static void Compare(HandRetargetModel model, string modelName, Csv inputs, Csv expected, double tolerance,
                        string smooth = "", bool mirror = false)
    {
        HandRetargetKernel kernel = model.Kernel;
        Check(inputs.Count == expected.Count, "row counts differ");
        int[] inCols = Array.ConvertAll(InputColumns, inputs.Column);
        // The expected file's angle columns are the layout's, in order, after TimeStamp.
        var angleCols = new int[model.AngleCount];
        for (int i = 0, f = 0; f < model.Fingers.Length; ++f)
            for (int j = 1; j <= 3; ++j)
                foreach (char axis in "xyz") angleCols[i++] = expected.Column("Joint" + j + model.Fingers[f] + axis);
        var e = new double[model.AngleCount];
        HandRetargetStream stream = model.CreateStream();
        if (smooth.Length > 0)
        {
            string[] v = smooth.Split(',');
            stream.EnableSmoothing(Number(v[0]), Number(v[1]));
        }
        stream.Mirror = mirror;
        // The frame times csv --smooth used: the TimeStamp column, or 0.05 s apart.
        int timeCol = Array.IndexOf(inputs.Header, "TimeStamp");
        var glove = new float[4];
        var angles = new float[model.AngleCount];
        double worst = 0, worstTriple = 0, worstIll = 0, worstIllScaled = 0, minR = double.PositiveInfinity;
        int worstRow = -1, worstJoint = -1, ill = 0;
        for (int r = 0; r < inputs.Count; ++r)
        {
            for (int i = 0; i < 4; ++i) glove[i] = (float)inputs.Get(r, inCols[i]);
            if (timeCol >= 0) stream.Predict(glove, angles, inputs.Get(r, timeCol));
            else stream.Predict(glove, angles);
            for (int a = 0; a < e.Length; ++a) e[a] = expected.Get(r, angleCols[a]);
            for (int j = 0; j < model.AngleCount / 3; ++j)
            {
                double g = GeodesicDegrees(UnityEulerToMatrix(angles[3 * j], angles[3 * j + 1], angles[3 * j + 2]),
                                           UnityEulerToMatrix(e[3 * j], e[3 * j + 1], e[3 * j + 2]));
                // Rounding differences of the two float computations (sums in another order) move
                // the decoded rotation by about rounding / length of the vector it is read from; a
                // barely trained model can put that vector near 0 (a (sin, cos) pair of norm 1e-3),
                // where no float computation defines the angle to 1e-3 deg. Such joints are held
                // to the same bound on the length-scaled difference instead.
                double cond = model.Decoder.Conditioning(stream.Encoded, j);
                minR = Math.Min(minR, cond);
                if (cond < WellConditioned)
                {
                    ++ill;
                    worstIll = Math.Max(worstIll, g);
                    worstIllScaled = Math.Max(worstIllScaled, g * cond);
                    Check(g * cond <= tolerance * WellConditioned, "row " + r + " joint " + j + ": difference " + g + " deg at conditioning " + cond);
                    continue;
                }
                if (!(g <= worst))
                {
                    worst = g;
                    worstRow = r;
                    worstJoint = j;
                }
                for (int a = 0; a < 3; ++a)
                {
                    double d = Math.Abs(angles[3 * j + a] - e[3 * j + a]);
                    worstTriple = Math.Max(worstTriple, Math.Min(d, 360 - d));
                }
            }
            for (int a = 0; a < model.AngleCount; ++a)
                Check(angles[a] > -180f && angles[a] <= 180f, "row " + r + " angle " + a + " = " + angles[a] + " is outside (-180, 180]");
        }
        Console.WriteLine(string.Format(CultureInfo.InvariantCulture,
            "parity {0} [{1}, {2}{13}]: {3} rows, worst geodesic difference {4:E2} deg (row {5}, joint {6}); largest Euler-angle difference {7:E2} deg; " +
            "{8} ill-conditioned joint rows (vector length < {9}, smallest {10:E1}): worst {11:E2} deg, x length {12:E2}",
            modelName, model.Summary, kernel, inputs.Count, worst, worstRow, worstJoint, worstTriple,
            ill, WellConditioned, minR, worstIll, worstIllScaled,
            (smooth.Length > 0 ? ", smooth " + smooth : "") + (mirror ? ", mirror" : "")));
        Check(worst <= tolerance, "worst geodesic difference " + worst + " deg exceeds " + tolerance);
        Check(stream.Frames == inputs.Count, "stream counted " + stream.Frames + " frames");
    }

    // ------------------------------------------------------------------------------ filters

    // The One Euro filter and mirroring on their own: the step response of the paper's formula
    // (as tests/serve/pose_filter_test.cpp), the wrap at +-180, the option ranges, mirror twice.
    static void Filters()
    {
        double alpha = 1.0 / (1.0 + 1.0 / (2.0 * Math.PI * 1.0 * 0.05));
        var f = new HandRetargetPoseFilter(1, 1.0, 0.0);
        var e = new float[3];
        f.Apply(e, 0.0);
        for (int n = 1; n <= 20; ++n)
        {
            e[0] = 40f; e[1] = 0f; e[2] = 0f;
            f.Apply(e, 0.05 * n);
            double want = 40.0 * (1.0 - Math.Pow(1.0 - alpha, n));
            Check(Math.Abs(e[0] - want) < 1e-4, "step frame " + n + ": " + e[0] + ", expected " + want);
        }
        var w = new HandRetargetPoseFilter(1, 1.0, 0.5);
        for (int n = 0; n < 40; ++n)
        {
            var a = new float[] { 10f, n % 2 == 0 ? 179f : -179f, 5f };
            w.Apply(a, 0.05 * n);
            double g = GeodesicDegrees(UnityEulerToMatrix(a[0], a[1], a[2]), UnityEulerToMatrix(10, 180, 5));
            Check(g <= 1.0 + 1e-5 && Math.Abs(a[1]) > 170f, "wrap frame " + n + ": " + a[0] + " " + a[1] + " " + a[2]);
        }
        foreach (double[] bad in new[] { new[] { 0.0, 0.3 }, new[] { 1.0, -0.1 }, new[] { double.NaN, 1.0 }, new[] { 2000.0, 1.0 } })
        {
            bool refused = false;
            try { new HandRetargetPoseFilter(3, bad[0], bad[1]); }
            catch (ArgumentOutOfRangeException ex) { refused = ex.Message.Contains(".."); }
            Check(refused, "smoothing " + bad[0] + "," + bad[1] + " accepted or refused without its range");
        }
        var m = new float[] { 30f, 40f, 50f, 12.5f, 180f, -33f };
        HandRetargetPoseFilter.Mirror(m, 6);
        Check(m[0] == 30f && m[1] == -40f && m[2] == -50f && m[4] == 180f && m[5] == 33f, "mirror (30, 40, 50), (12.5, 180, -33)");
        HandRetargetPoseFilter.Mirror(m, 6);
        Check(m[1] == 40f && m[2] == 50f && m[4] == 180f && m[5] == -33f, "mirror twice");
        Console.WriteLine("filters: step response, wrap at 180, option ranges, mirror checked");
    }

    // Vector lengths (sin/cos pair, rot6d column, quaternion) from which on a joint is held to
    // the plain bound: unscaled, a trained model's are near 1.
    const double WellConditioned = 0.05;

    // ------------------------------------------------------------------------------ bad files

    static uint U32(byte[] b, int at) { return BitConverter.ToUInt32(b, at); }

    static void PutU32(byte[] b, int at, uint v)
    {
        for (int i = 0; i < 4; ++i) b[at + i] = (byte)(v >> (8 * i));
    }

    // Independent of the runtime's CRC: bitwise, polynomial 0xEDB88320 (zlib's crc32).
    static uint Crc32(byte[] b, int offset, int count)
    {
        uint c = 0xFFFFFFFFu;
        for (int i = offset; i < offset + count; ++i)
        {
            c ^= b[i];
            for (int k = 0; k < 8; ++k) c = (c & 1) != 0 ? (c >> 1) ^ 0xEDB88320u : c >> 1;
        }
        return ~c;
    }

    sealed class Parts
    {
        public uint Version;
        public string Header;
        public byte[] Data;
    }

    static Parts Split(byte[] file)
    {
        int h = (int)BitConverter.ToUInt64(file, 16);
        var p = new Parts { Version = U32(file, 8), Header = Encoding.UTF8.GetString(file, 24, h), Data = new byte[file.Length - 24 - h] };
        Array.Copy(file, 24 + h, p.Data, 0, p.Data.Length);
        return p;
    }

    // Reassembles a file; fixData rewrites data_crc32 for the (possibly changed) data; version 2
    // gets its file CRC over bytes 16..end (docs/model-format.md, version 2).
    static byte[] Join(Parts p, bool fixData = true)
    {
        string header = p.Header;
        if (fixData)
            header = Regex.Replace(header, "\"data_crc32\": *[0-9]+", "\"data_crc32\": " + Crc32(p.Data, 0, p.Data.Length));
        byte[] h = Encoding.UTF8.GetBytes(header);
        var file = new byte[24 + h.Length + p.Data.Length];
        Encoding.ASCII.GetBytes("HRTMODEL").CopyTo(file, 0);
        PutU32(file, 8, p.Version);
        BitConverter.GetBytes((ulong)h.Length).CopyTo(file, 16);
        h.CopyTo(file, 24);
        p.Data.CopyTo(file, 24 + h.Length);
        if (p.Version >= 2) PutU32(file, 12, Crc32(file, 16, file.Length - 16));
        return file;
    }

    static byte[] ToVersion2(byte[] v1) { return ToVersion(v1, 2); }

    // Versions 2 and 3 share the container; 3 adds the plan section, which version 2 readers
    // (and this runtime) ignore.
    static byte[] ToVersion(byte[] v1, uint version)
    {
        var v = (byte[])v1.Clone();
        PutU32(v, 8, version);
        PutU32(v, 12, Crc32(v, 16, v.Length - 16));
        return v;
    }

    // Load must fail with a HandRetargetModelException whose message names the file and holds
    // every one of parts.
    static void Refused(byte[] bytes, string what, params string[] parts)
    {
        try
        {
            HandRetargetModel.Load(bytes, "bad.hrm", HandRetargetKernel.Plain);
            Check(false, what + ": loaded without an error");
        }
        catch (HandRetargetModelException e)
        {
            bool ok = e.Message.StartsWith("bad.hrm: ");
            foreach (string p in parts) ok = ok && e.Message.Contains(p);
            Check(ok, what + ": message \"" + e.Message + "\" lacks " + string.Join(" / ", parts));
            if (ok) Console.WriteLine("  refused " + what + ": " + e.Message);
        }
        catch (Exception e)
        {
            Check(false, what + ": " + e.GetType().Name + " instead of HandRetargetModelException: " + e.Message);
        }
    }

    // The file with its header text edited (checksums rewritten) must be refused.
    static void RefusedHeader(byte[] file, Func<string, string> edit, string what, params string[] parts)
    {
        Parts p = Split(file);
        string before = p.Header;
        p.Header = edit(p.Header);
        Check(p.Header != before, what + ": the edit changed nothing");
        Refused(Join(p), what, parts);
    }

    // Every prefix of file (lengths 0 .. n-1) must be refused, none with another exception type.
    static void Truncations(byte[] file, string label)
    {
        int refused = 0;
        var messages = new SortedDictionary<string, int>();
        for (int n = 0; n < file.Length; ++n)
        {
            var cut = new byte[n];
            Array.Copy(file, cut, n);
            try
            {
                HandRetargetModel.Load(cut, "cut.hrm", HandRetargetKernel.Plain);
                Check(false, label + " truncated to " + n + " bytes loaded");
            }
            catch (HandRetargetModelException e)
            {
                ++refused;
                // Group by the message's first words (the numbers differ per offset).
                string key = Regex.Replace(e.Message, "[0-9]+", "N");
                key = key.Length > 70 ? key.Substring(0, 70) : key;
                int c;
                messages.TryGetValue(key, out c);
                messages[key] = c + 1;
            }
            catch (Exception e)
            {
                Check(false, label + " truncated to " + n + " bytes: " + e.GetType().Name + ": " + e.Message);
                if (failures > 20) return;
            }
        }
        Console.WriteLine("  " + label + ": all " + refused + " truncations (0.." + (file.Length - 1) + " bytes) refused:");
        foreach (var kv in messages) Console.WriteLine("    " + kv.Value + " x " + kv.Key);
        Check(refused == file.Length, label + ": " + refused + " of " + file.Length + " truncations refused");
    }

    static void BadFiles(string[] args)
    {
        string path = Arg(args, "model");
        byte[] written = File.ReadAllBytes(path);
        Check(U32(written, 8) == 3, "the fixture is a version 3 file (what the C++ writer writes)");
        // The same model as a version 1 file (no file CRC, reserved field 0), as older writers made.
        byte[] v1 = (byte[])written.Clone();
        PutU32(v1, 8, 1);
        PutU32(v1, 12, 0);
        HandRetargetModel good = HandRetargetModel.Load(v1, path, HandRetargetKernel.Plain);
        Check(good.FormatVersion == 1 && good.Warning != null && good.Warning.Contains("unprotected header"), "version 1 warns of its unprotected header");
        byte[] v2 = ToVersion2(v1);
        Check(string.Join(",", ToVersion(v1, 3)) == string.Join(",", written), "the C++ writer's file CRC is the one this runtime computes");
        HandRetargetModel good3 = HandRetargetModel.Load(written, path, HandRetargetKernel.Plain);
        Check(good3.FormatVersion == 3 && good3.Warning == null, "version 3 (the C++ writer's, with its plan section) loads without a warning");
        HandRetargetModel good2 = HandRetargetModel.Load(v2, path, HandRetargetKernel.Plain);
        Check(good2.FormatVersion == 2 && good2.Warning == null, "version 2 loads without a warning");
        Console.WriteLine("fixture " + path + ": " + v1.Length + " bytes, " + good.Summary);
        var a = new float[good.AngleCount];
        var b = new float[good.AngleCount];
        good.CreateStream().Predict(new[] { 0.3f, 0.4f, 0.5f, 0.6f }, a);
        good2.CreateStream().Predict(new[] { 0.3f, 0.4f, 0.5f, 0.6f }, b);
        Check(string.Join(",", a) == string.Join(",", b), "version 1 and 2 of the same model predict the same");

        Truncations(v1, "version 1");
        Truncations(v2, "version 2");

        // Version 2: any flipped bit after the file CRC field is refused by the CRC, in the header
        // too (a version 1 file has no such protection for its header text).
        int flips = 0;
        for (int at = 16; at < v2.Length; ++at)
        {
            var f = (byte[])v2.Clone();
            f[at] ^= (byte)(1 << (at % 8));
            try
            {
                HandRetargetModel.Load(f, "bad.hrm", HandRetargetKernel.Plain);
                Check(false, "version 2 with byte " + at + " flipped loaded");
            }
            catch (HandRetargetModelException e)
            {
                if (e.Message.Contains("checksum mismatch: the file is corrupt (stored crc32")) ++flips;
                else Check(false, "flip at " + at + ": " + e.Message);
            }
        }
        Console.WriteLine("  version 2: all " + flips + " single-bit flips in bytes 16.." + (v2.Length - 1) + " refused by the file checksum");
        Check(flips == v2.Length - 16, "every flipped bit refused");
        var crcFlip = (byte[])v2.Clone();
        crcFlip[13] ^= 4;
        Refused(crcFlip, "version 2 with a flipped stored file crc", "checksum mismatch: the file is corrupt (stored crc32 ", ", computed ");
        int v1Silent = 0, headerLen = (int)BitConverter.ToUInt64(v1, 16);
        for (int at = 24; at < 24 + headerLen; ++at)
        {
            var f = (byte[])v1.Clone();
            f[at] ^= (byte)(1 << (at % 8));
            try
            {
                HandRetargetModel.Load(f, "bad.hrm", HandRetargetKernel.Plain);
                ++v1Silent;
            }
            catch (HandRetargetModelException) { }
        }
        Console.WriteLine("  version 1, for comparison: " + v1Silent + " of " + headerLen + " single-bit header flips load (text the loader does not read, e.g. training metadata)");

        // Data checksum, in both versions.
        Parts p = Split(v1);
        var flipped = Split(v1);
        flipped.Data[flipped.Data.Length / 2] ^= 0x10;
        Refused(Join(flipped, false), "a flipped data bit (version 1)", "data checksum mismatch (header.data_crc32 ", "the file is corrupt");
        flipped.Version = 2;
        Refused(Join(flipped, false), "a flipped data bit (version 2, file crc rewritten)", "data checksum mismatch");
        var crcField = Split(v1);
        crcField.Header = Regex.Replace(crcField.Header, "\"data_crc32\": *([0-9]+)", m => "\"data_crc32\": " + (uint.Parse(m.Groups[1].Value) ^ 1u));
        Refused(Join(crcField, false), "a flipped data_crc32 value", "data checksum mismatch");

        // Versions and magic.
        foreach (uint v in new uint[] { 0, 4, 7, 0xFFFFFFFF })
        {
            var f = (byte[])v1.Clone();
            PutU32(f, 8, v);
            Refused(f, "version " + v, "byte 8: format version " + v + ", this reader reads versions 1 to 3");
        }
        var reserved = (byte[])v1.Clone();
        reserved[14] = 1;
        Refused(reserved, "version 1 with a non-zero reserved field", "reserved field", "must be 0");
        var magic = (byte[])v1.Clone();
        magic[3] = (byte)'X';
        Refused(magic, "wrong magic", "wrong magic");

        // Header length.
        var big = (byte[])v1.Clone();
        BitConverter.GetBytes((ulong)(100 << 20) + 1).CopyTo(big, 16);
        Refused(big, "a header length over the cap", "exceeds the cap of 104857600 bytes");
        var past = (byte[])v1.Clone();
        BitConverter.GetBytes((ulong)v1.Length).CopyTo(past, 16);
        Refused(past, "a header length past the end", "runs past the end");
        var huge = (byte[])v1.Clone();
        BitConverter.GetBytes(ulong.MaxValue).CopyTo(huge, 16);
        Refused(huge, "header length 2^64-1", "exceeds the cap");

        // NaN and Inf weights, with valid checksums so that the value check is what refuses them.
        foreach (float bad in new[] { float.NaN, float.PositiveInfinity, float.NegativeInfinity })
        {
            foreach (uint version in new uint[] { 1, 2 })
            {
                var q = Split(v1);
                q.Version = version;
                BitConverter.GetBytes(bad).CopyTo(q.Data, 4 * 3);
                Refused(Join(q), bad + " weight (version " + version + ")", "holds NaN or Inf values");
            }
        }

        // Tensor records: shape, missing, extra, duplicate, overlap, bounds, overflow.
        Match first = Regex.Match(p.Header, "\"name\": \"([^\"]+)\",\\s*\"offset\": ([0-9]+),\\s*\"shape\": \\[\\s*([0-9]+),\\s*([0-9]+)\\s*\\]");
        Check(first.Success, "found a tensor record in the header");
        string tname = first.Groups[1].Value;
        int rows = int.Parse(first.Groups[3].Value), cols = int.Parse(first.Groups[4].Value);
        Func<string, string> swapShape = h => h.Replace(first.Value,
            first.Value.Substring(0, first.Groups[3].Index - first.Index) + cols + ", " + rows + "]");
        RefusedHeader(v1, swapShape, "wrong tensor shape (version 1)",
                      "tensor '" + tname + "' is [" + cols + "," + rows + "], the architecture expects [" + rows + "," + cols + "]");
        RefusedHeader(v2, swapShape, "wrong tensor shape (version 2)", "the architecture expects [" + rows + "," + cols + "]");
        RefusedHeader(v1, h => h.Replace("\"name\": \"" + tname + "\"", "\"name\": \"" + tname + "x\""), "an unknown tensor",
                      "tensor '" + tname + "x' is not part of the");
        string second = Regex.Match(p.Header, "\"name\": \"([^\"]+)\",\\s*\"offset\": [0-9]+,\\s*\"shape\"").NextMatch().Groups[1].Value;
        RefusedHeader(v1, h => h.Replace("\"name\": \"" + second + "\"", "\"name\": \"" + tname + "\""), "a tensor listed twice",
                      "tensor '" + tname + "' appears twice");
        Func<long, Func<string, string>> moveSecond = offset =>
            h => Regex.Replace(h, "(\"name\": \"" + Regex.Escape(second) + "\",\\s*\"offset\": )[0-9]+", "${1}" + offset);
        RefusedHeader(v1, moveSecond(4), "overlapping tensors", "data ranges overlap");
        RefusedHeader(v1, moveSecond(p.Data.Length - 4), "a tensor past the data section", "run past the data section of " + p.Data.Length + " bytes");
        RefusedHeader(v1, h => swapShape(h).Replace(cols + ", " + rows + "]", "4294967296, 4294967296]"), "a shape whose size overflows 64 bits",
                      "does not fit in the data section");
        RefusedHeader(v1, h => Regex.Replace(h, "\\{\\s*\"name\": \"" + Regex.Escape(tname) + "\",[^}]*\\},", ""), "a missing tensor",
                      "missing tensor '" + tname + "'");

        // Header fields.
        var padded = Split(v1);
        padded.Data = new byte[p.Data.Length + 4];
        p.Data.CopyTo(padded.Data, 0);
        Refused(Join(padded), "a padded data section", "header.data_bytes is " + p.Data.Length + " but the data section has " + (p.Data.Length + 4));
        RefusedHeader(v1, h => h.Substring(0, h.Length - 1) + ",}", "a header that is not JSON", "header is not valid JSON (at header byte");
        RefusedHeader(v1, h => h.Replace("\"handretarget-model\"", "\"other-model\""), "a wrong format name", "header.format is \"other-model\"");
        RefusedHeader(v1, h => Regex.Replace(h, "\"letters\": \"[A-Z]+\"", "\"letters\": \"TIX\""), "a bad layout", "header.layout.letters");
        RefusedHeader(v1, h => h.Replace("\"io\": {", "\"io\": {\"extra\": 1, "), "an unknown architecture.io key", "header.architecture.io: unknown key 'extra'");
        RefusedHeader(v1, h => Regex.Replace(h, "(\"scale\": \\[\\s*)[-0-9.e+]+", "${1}-1"), "a negative scale", "header.scaler.scale");
        RefusedHeader(v1, h => Regex.Replace(h, "\"outputs\": [0-9]+", "\"outputs\": 7"), "io.outputs disagreeing with the encoding", "the model has 7 outputs");
        RefusedHeader(v1, h => Regex.Replace(h, "\"context\": [0-9]+", "\"context\": 5000"), "a context past the runtime's limit",
                      "header.architecture.io.context: expected an integer in 1..256, got 5000");
        RefusedHeader(v1, h => Regex.Replace(h, "\"frame_inputs\": [0-9]+", "\"frame_inputs\": 3"), "3 inputs per frame",
                      "the model takes 3 inputs per frame; the glove protocol has 4");
        Console.WriteLine("bad files: " + (failures == 0 ? "all refused as expected" : failures + " failure(s)"));
    }

    // ---------------------------------------------------------------------------- allocation

    // --model M [--overflow Q]: Q (a quat model) is made to overflow as the loader test's
    // Overflows does, so that the finite-reply guard's replacement path is measured too.
    static void Alloc(string[] args)
    {
        string path = Arg(args, "model");
        // The counter must see an allocation, or a 0 below would prove nothing.
        long before = GC.GetAllocatedBytesForCurrentThread();
        var probe = new float[4];
        long probeBytes = GC.GetAllocatedBytesForCurrentThread() - before;
        Check(probeBytes >= 16 && probe.Length == 4, "GC.GetAllocatedBytesForCurrentThread sees a 4-float array (" + probeBytes + " bytes)");
        Console.WriteLine("alloc: the counter sees a 4-float array as " + probeBytes + " bytes");
        var files = new List<KeyValuePair<string, byte[]>> { new KeyValuePair<string, byte[]>(Path.GetFileName(path), File.ReadAllBytes(path)) };
        string overflow = Arg(args, "overflow", "");
        if (overflow.Length > 0) files.AddRange(Overflows(File.ReadAllBytes(overflow)));
        foreach (var file in files)
        {
            foreach (HandRetargetKernel kernel in new[] { HandRetargetKernel.Plain, HandRetargetKernel.Vector4 })
            {
                HandRetargetModel model = HandRetargetModel.Load(file.Value, file.Key, kernel);
                HandRetargetStream s = model.CreateStream();
                var glove = new float[4];
                var angles = new float[model.AngleCount];
                s.Predict(glove, angles);  // the first call may JIT-compile and allocate
                const int calls = 1000;
                long start = GC.GetAllocatedBytesForCurrentThread();
                for (int i = 0; i < calls; ++i)
                {
                    glove[0] = (i % 11) / 10f;
                    glove[1] = i % 7 == 0 ? float.NaN : (i % 5) / 4f;
                    glove[2] = (i % 3) * 0.7f;  // 1.4 is clamped
                    glove[3] = i % 13 == 0 ? float.NegativeInfinity : 0.5f;
                    s.Predict(glove, angles);
                    if (i == calls / 2) s.Reset();
                }
                long bytes = GC.GetAllocatedBytesForCurrentThread() - start;
                Console.WriteLine("alloc " + file.Key + " [" + kernel + "]: " + bytes + " bytes over " + calls + " Predict calls, " +
                                  s.NonFiniteOutputs + " non-finite replies replaced (" + model.Summary + ")");
                Check(bytes == 0, "Predict allocated " + bytes + " bytes over " + calls + " calls");
                if (file.Key != Path.GetFileName(path)) Check(s.NonFiniteOutputs > 0, file.Key + ": no reply was replaced");
            }
        }
    }

    // ---------------------------------------------------------------------------------- JSON

    static void Json()
    {
        JsonValue v = StrictJson.Parse("{\"a\": [1, -2, 3.5, 1e3, 18446744073709551615, -9223372036854775808], \"s\": \"x\\u00e9\\ud83d\\ude00\\n\", \"t\": true, \"n\": null}");
        Check(v.IsObject && v.Keys.Count == 4, "object with 4 keys");
        JsonValue a = v.Get("a");
        Check(a.Count == 6 && a[0].IsUnsigned && a[0].Unsigned == 1 && !a[1].IsUnsigned && a[1].Integer == -2, "integers");
        Check(!a[2].IsInteger && a[2].Number == 3.5 && !a[3].IsInteger && a[3].Number == 1000, "fraction and exponent are not integers");
        Check(a[4].IsUnsigned && a[4].Unsigned == ulong.MaxValue && !a[4].IsInteger, "uint64 max is exact");
        Check(a[5].IsInteger && a[5].Integer == long.MinValue && !a[5].IsUnsigned, "int64 min is exact");
        Check(v.Get("s").String == "x\u00e9\U0001F600\n", "escapes and surrogate pairs");
        Check(v.Get("t").Bool && v.Get("n").Kind == JsonKind.Null && v.Get("missing") == null, "literals");
        var utf8 = new byte[] { (byte)'"', 0xC3, 0xA9, 0xF0, 0x9F, 0x98, 0x80, (byte)'"' };
        Check(StrictJson.Parse(utf8, 0, utf8.Length).String == "\u00e9\U0001F600", "UTF-8 in strings");
        Check(StrictJson.Parse(" [] ").Count == 0, "surrounding whitespace");
        string deep = new string('[', StrictJson.MaxDepth) + new string(']', StrictJson.MaxDepth);
        Check(StrictJson.Parse(deep).IsArray, "nesting of MaxDepth levels");

        var bad = new Dictionary<string, string>
        {
            { "", "unexpected end" }, { "{", "expected a string key" }, { "[1,]", "unexpected character ']'" },
            { "{\"a\":1,}", "expected a string key" }, { "{\"a\" 1}", "expected ':'" }, { "[1 2]", "expected ',' or ']'" },
            { "01", "leading zero" }, { "1.", "digit after '.'" }, { "-", "expected a digit" }, { "1e", "exponent" },
            { "+1", "unexpected character '+'" }, { ".5", "unexpected character '.'" }, { "1e400", "out of the range of a double" },
            { "-1e400", "out of the range" }, { "NaN", "unexpected character 'N'" }, { "Infinity", "unexpected character 'I'" },
            { "tru", "invalid literal" }, { "nul", "invalid literal" }, { "\"abc", "unterminated string" },
            { "\"a\tb\"", "unescaped control character" }, { "\"\\x\"", "invalid escape" }, { "\"\\u12G4\"", "invalid hex digit" },
            { "\"\\ud800\"", "unpaired high surrogate" }, { "\"\\udc00\"", "unpaired low surrogate" }, { "\"\\u12\"", "truncated \\u escape" },
            { "{\"a\":1,\"a\":2}", "duplicate key \"a\"" }, { "[] []", "unexpected text after" }, { "{} x", "unexpected text after" },
            { "'a'", "unexpected character" }, { "[1,,2]", "unexpected character ','" },
        };
        bad.Add(new string('[', StrictJson.MaxDepth + 1) + new string(']', StrictJson.MaxDepth + 1), "nesting deeper than");
        bad.Add(new string('[', 100000), "nesting deeper than");
        foreach (var kv in bad) JsonRefused(Encoding.UTF8.GetBytes(kv.Key), kv.Key, kv.Value);
        // Bytes that are not UTF-8 inside a string.
        var badUtf8 = new Dictionary<string, byte[]>
        {
            { "lone continuation", new byte[] { 0x80 } }, { "overlong '/'", new byte[] { 0xC0, 0xAF } },
            { "overlong 3-byte", new byte[] { 0xE0, 0x80, 0xAF } }, { "surrogate", new byte[] { 0xED, 0xA0, 0x80 } },
            { "above U+10FFFF", new byte[] { 0xF4, 0x90, 0x80, 0x80 } }, { "truncated", new byte[] { 0xE2, 0x82 } },
            { "bad continuation", new byte[] { 0xE2, 0x28, 0xA1 } }, { "0xFF", new byte[] { 0xFF } },
        };
        foreach (var kv in badUtf8)
        {
            var s = new byte[kv.Value.Length + 2];
            s[0] = (byte)'"';
            kv.Value.CopyTo(s, 1);
            s[s.Length - 1] = (byte)'"';
            JsonRefused(s, kv.Key, "UTF-8");
        }
        try
        {
            StrictJson.Parse(Encoding.UTF8.GetBytes("[1, 2, x]"), 0, 9);
        }
        catch (StrictJson.ParseException e)
        {
            Check(e.Offset == 7, "the error offset points at the bad byte (" + e.Offset + ")");
        }
        Console.WriteLine("json: " + (bad.Count + badUtf8.Count) + " invalid texts refused, valid ones read");
    }

    static void JsonRefused(byte[] text, string label, string expected)
    {
        try
        {
            StrictJson.Parse(text, 0, text.Length);
            Check(false, "JSON " + label.Substring(0, Math.Min(30, label.Length)) + " was accepted");
        }
        catch (StrictJson.ParseException e)
        {
            Check(e.Message.Contains(expected), "JSON " + label.Substring(0, Math.Min(30, label.Length)) + ": \"" + e.Message + "\" lacks \"" + expected + "\"");
        }
    }
}
