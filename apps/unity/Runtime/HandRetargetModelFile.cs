// The .hrm container (docs/model-format.md), read as hostile input exactly like the C++ reader
// (lib/src/io/model_file.cpp): magic, version, file checksum (versions 2, 3), header length and cap,
// strict JSON, data_bytes and data_crc32, every tensor range in bounds, free of integer overflow
// and not overlapping another, and every value finite. Any failure is a HandRetargetModelException
// naming the file and what is wrong, so a truncated or corrupt file can never become a model.
// Every size is checked against the bytes there are before anything of that size is allocated,
// and of the header only the records the loader reads are kept (HeaderPolicy).
//
// Layout, all integers little-endian:
//   0..7    magic "HRTMODEL"
//   8..11   uint32 format version: 1, 2 or 3 (3 adds the plan section: header "plan" and the
//           "plan." tensors, which HandRetargetModel runs: HandRetargetPlan.cs)
//   12..15  version 1: uint32 reserved = 0; versions 2, 3: CRC-32 of bytes 16..end
//   16..23  uint64 header length H (at most 100 MiB)
//   24..    H bytes of UTF-8 JSON, then the data section (row-major float32 tensors)
using System;
using System.Collections.Generic;

namespace HandRetarget
{
    // Every problem with a model file's bytes or contents (a file that cannot be read at all is
    // an IOException instead).
    public sealed class HandRetargetModelException : Exception
    {
        public HandRetargetModelException(string message) : base(message) { }
    }

    internal sealed class ModelTensor
    {
        public string Name;
        public int Rows, Cols;
        public float[] Values;  // Rows * Cols, row-major
    }

    internal sealed class ModelFile
    {
        public const int PrefixBytes = 24;
        public const ulong MaxHeaderBytes = 100UL << 20;  // as the C++ reader (and safetensors')
        public const uint NewestVersion = 3;
        static readonly byte[] Magic = { (byte)'H', (byte)'R', (byte)'T', (byte)'M', (byte)'O', (byte)'D', (byte)'E', (byte)'L' };

        // What the header reader keeps in memory: a header may be 100 MiB (the C++ cap), but
        // prediction reads a few records of it. The largest valid model (256 encoder layers and
        // an autoencoder of 256 hidden layers: about 5,200 tensor records, a 90 x 90 PCA) has
        // under 50,000 values and 400,000 characters there; the limits bound the tree at about
        // 30 MB whatever the file holds.
        public const int MaxKeptValues = 1 << 18;
        public const int MaxKeptChars = 1 << 21;
        internal const string OutsideFloat = "outside the float32 range prediction computes in (magnitude at most 3.40282347e+38)";

        // Keeps the records prediction reads (as the C++ loader reads them, lib/src/io): of the
        // records whose other keys C++ ignores, only the keys read are kept, the rest are checked
        // (syntax; float range where C++'s check_float_range walks them) and dropped; "training"
        // and unknown top-level keys are checked for syntax only. Records whose unknown keys are
        // refused (layout, encoding, architecture, the autoencoder) are kept whole for the
        // refusal to name the key; the value limits bound them.
        sealed class HeaderPolicy : JsonKeepPolicy
        {
            public static readonly HeaderPolicy Instance = new HeaderPolicy();

            static readonly Dictionary<string, string[]> Read = new Dictionary<string, string[]>(StringComparer.Ordinal)
            {
                { "", new[] { "format", "layout", "encoding", "scaler", "architecture", "synergy", "preprocessing", "tensors", "data_bytes", "data_crc32", "plan" } },
                { "scaler", new[] { "type", "mean", "scale" } },
                { "synergy", new[] { "mode", "pca", "autoencoder" } },
                { "synergy.pca", new[] { "type", "n_components", "n_features", "mean", "components", "explained_variance", "full_variance_ratio" } },
                { "preprocessing", new[] { "context" } },
                { "tensors[]", new[] { "name", "shape", "offset" } },
            };

            // check_float_range walks these records whole; the top level and tensor records it does not.
            static bool FloatChecked(string path) { return path == "scaler" || path == "synergy" || path == "synergy.pca" || path == "preprocessing"; }

            public override JsonKeep Member(string path, string key)
            {
                string[] keys;
                if (!Read.TryGetValue(path, out keys)) return JsonKeep.Keep;
                if (key != null && Array.IndexOf(keys, key) >= 0) return JsonKeep.Keep;
                return FloatChecked(path) ? JsonKeep.SkipCheckFloat : JsonKeep.Skip;
            }

            public override JsonKeep Element(string path)
            {
                // Such a record as an array: C++ refuses it (or, for preprocessing, only walks it).
                if (!Read.ContainsKey(path)) return JsonKeep.Keep;
                return FloatChecked(path) ? JsonKeep.SkipCheckFloat : JsonKeep.Skip;
            }
        }

        public uint Version;
        public JsonValue Header;
        public List<ModelTensor> Tensors = new List<ModelTensor>();  // in header order

        static readonly uint[] CrcTable = MakeCrcTable();

        static uint[] MakeCrcTable()
        {
            var t = new uint[256];
            for (uint i = 0; i < 256; ++i)
            {
                uint c = i;
                for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
                t[i] = c;
            }
            return t;
        }

        // IEEE CRC-32 (as zlib's crc32) of bytes[offset .. offset + count).
        public static uint Crc32(byte[] bytes, long offset, long count)
        {
            uint c = 0xFFFFFFFFu;
            long end = offset + count;
            for (long i = offset; i < end; ++i) c = CrcTable[(c ^ bytes[i]) & 0xFFu] ^ (c >> 8);
            return c ^ 0xFFFFFFFFu;
        }

        static uint U32(byte[] b, int at)
        {
            return (uint)b[at] | (uint)b[at + 1] << 8 | (uint)b[at + 2] << 16 | (uint)b[at + 3] << 24;
        }

        static ulong U64(byte[] b, int at) { return U32(b, at) | (ulong)U32(b, at + 4) << 32; }

        static HandRetargetModelException Fail(string name, string what)
        {
            return new HandRetargetModelException(name + ": " + what);
        }

        public static ModelFile Parse(byte[] bytes, string name)
        {
            if (bytes == null) throw new ArgumentNullException("bytes");
            if (bytes.Length < PrefixBytes)
            {
                throw Fail(name, "file is " + bytes.Length + " bytes, shorter than the 24-byte model-file prefix (truncated or not a model file)");
            }
            for (int i = 0; i < Magic.Length; ++i)
            {
                if (bytes[i] != Magic[i]) throw Fail(name, "bytes 0-7: wrong magic, expected \"HRTMODEL\" (not a handretarget model file)");
            }
            var file = new ModelFile { Version = U32(bytes, 8) };
            uint stored = U32(bytes, 12);
            if (file.Version == 1)
            {
                if (stored != 0) throw Fail(name, "bytes 12-15: reserved field is " + stored + ", must be 0 in a version 1 file (corrupt file)");
            }
            else if (file.Version == 2 || file.Version == 3)
            {
                // Checked first: it covers the header length and the header, so no corrupt byte
                // after offset 15 gets as far as being interpreted.
                uint computed = Crc32(bytes, 16, bytes.Length - 16);
                if (computed != stored)
                {
                    throw Fail(name, "checksum mismatch: the file is corrupt (stored crc32 " + stored + ", computed " + computed + ")");
                }
            }
            else
            {
                throw Fail(name, "byte 8: format version " + file.Version + ", this reader reads versions 1 to 3");
            }
            ulong headerLen = U64(bytes, 16);
            if (headerLen > MaxHeaderBytes)
            {
                throw Fail(name, "byte 16: header length " + headerLen + " exceeds the cap of " + MaxHeaderBytes + " bytes");
            }
            if (headerLen > (ulong)(bytes.Length - PrefixBytes))
            {
                throw Fail(name, "byte 16: header length " + headerLen + " runs past the end of the " + bytes.Length + "-byte file (truncated)");
            }
            int h = (int)headerLen;
            try
            {
                file.Header = StrictJson.Parse(bytes, PrefixBytes, h, HeaderPolicy.Instance, MaxKeptValues, MaxKeptChars);
            }
            catch (StrictJson.FloatRangeException e)
            {
                throw Fail(name, "header." + e.Path + " is " + e.Text + ", " + OutsideFloat);
            }
            catch (StrictJson.LimitException e)
            {
                throw Fail(name, "header byte " + e.Offset + ": " + e.Message + " (of the records prediction reads, this reader keeps at most " +
                                 MaxKeptValues + " JSON values and " + MaxKeptChars + " characters; the largest valid model has under 50,000 values)");
            }
            catch (StrictJson.ParseException e)
            {
                throw Fail(name, "header is not valid JSON (at header byte " + e.Offset + ": " + e.Message + ")");
            }
            if (!file.Header.IsObject) throw Fail(name, "header: expected a JSON object");
            int dataStart = PrefixBytes + h;
            long dataLen = bytes.Length - dataStart;
            JsonValue dataBytes = Field(file.Header, "data_bytes", name);
            if (!dataBytes.IsUnsigned || dataBytes.Unsigned != (ulong)dataLen)
            {
                throw Fail(name, "header.data_bytes is " + dataBytes.Dump() + " but the data section has " + dataLen + " bytes (truncated or padded file)");
            }
            JsonValue crc = Field(file.Header, "data_crc32", name);
            uint dataCrc = Crc32(bytes, dataStart, dataLen);
            if (!crc.IsUnsigned || crc.Unsigned != dataCrc)
            {
                throw Fail(name, "data checksum mismatch (header.data_crc32 " + crc.Dump() + ", data has " + dataCrc + "): the file is corrupt");
            }
            JsonValue list = Field(file.Header, "tensors", name);
            if (!list.IsArray) throw Fail(name, "header.tensors: expected an array");
            var ranges = new List<KeyValuePair<ulong, ulong>>();
            ulong limit = (ulong)dataLen / 4;
            for (int i = 0; i < list.Count; ++i)
            {
                JsonValue t = list[i];
                string where = "header.tensors[" + i + "]";
                JsonValue tn = t.Get("name"), shape = t.Get("shape"), off = t.Get("offset");
                if (!t.IsObject || tn == null || !tn.IsString || shape == null || !shape.IsArray || shape.Count != 2 ||
                    !shape[0].IsUnsigned || !shape[1].IsUnsigned || off == null || !off.IsUnsigned)
                {
                    throw Fail(name, where + ": expected {name: string, shape: [rows, cols], offset: bytes}");
                }
                ulong r = shape[0].Unsigned, c = shape[1].Unsigned, o = off.Unsigned;
                if ((c != 0 && r > limit / c) || r * c > limit)
                {
                    throw Fail(name, where + " ('" + tn.String + "'): shape [" + r + "," + c + "] does not fit in the data section");
                }
                ulong len = r * c * 4;
                if (o > (ulong)dataLen || len > (ulong)dataLen - o)
                {
                    throw Fail(name, where + " ('" + tn.String + "'): bytes " + o + "+" + len + " run past the data section of " + dataLen + " bytes");
                }
                ranges.Add(new KeyValuePair<ulong, ulong>(o, o + len));
                var m = new ModelTensor { Name = tn.String, Rows = (int)r, Cols = (int)c, Values = new float[r * c] };
                CopyFloats(bytes, dataStart + (int)o, m.Values);
                foreach (float v in m.Values)
                {
                    if (float.IsNaN(v) || float.IsInfinity(v)) throw Fail(name, "tensor '" + m.Name + "' holds NaN or Inf values");
                }
                file.Tensors.Add(m);
            }
            ranges.Sort((a, b) => a.Key != b.Key ? a.Key.CompareTo(b.Key) : a.Value.CompareTo(b.Value));
            for (int i = 1; i < ranges.Count; ++i)
            {
                if (ranges[i].Key < ranges[i - 1].Value) throw Fail(name, "header.tensors: data ranges overlap");
            }
            return file;
        }

        static JsonValue Field(JsonValue header, string key, string name)
        {
            JsonValue v = header.Get(key);
            if (v == null) throw Fail(name, "header: missing field '" + key + "'");
            return v;
        }

        // Little-endian float32 at bytes[at ..] -> dst, whatever the host's byte order.
        static void CopyFloats(byte[] bytes, int at, float[] dst)
        {
            int n = dst.Length * 4;
            if (BitConverter.IsLittleEndian)
            {
                Buffer.BlockCopy(bytes, at, dst, 0, n);
                return;
            }
            var tmp = new byte[4];
            for (int i = 0; i < dst.Length; ++i)
            {
                for (int k = 0; k < 4; ++k) tmp[k] = bytes[at + 4 * i + 3 - k];
                dst[i] = BitConverter.ToSingle(tmp, 0);
            }
        }
    }
}
