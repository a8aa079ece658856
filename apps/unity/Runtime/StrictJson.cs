// A small strict JSON reader (RFC 8259) for the model file's header, with no UnityEngine or
// System.Text.Json dependency: Mono's default profile has no JSON parser and Unity's JsonUtility
// cannot read arbitrary objects. The header is hostile input, so the reader is strict and bounded:
// - UTF-8 is validated (overlong forms, surrogates and code points above U+10FFFF are refused),
//   control characters must be escaped, \u escapes must pair surrogates;
// - numbers follow the JSON grammar exactly; one that overflows a double is refused (the C++
//   reader refuses it too), integers without fraction or exponent that fit in 64 bits keep their
//   exact value (tensor offsets and shapes are read from these);
// - nesting deeper than MaxDepth is refused instead of recursing until the stack overflows (a
//   StackOverflowException cannot be caught in .NET), and duplicate object keys are refused;
// - nothing but whitespace may follow the top-level value;
// - with a JsonKeepPolicy, only the values it keeps are built (with limits on their number and
//   characters): the rest is checked as it is read and dropped, so a reader that needs a few
//   records of a large text uses memory for those records alone.
// Errors are StrictJson.ParseException with the byte offset into the parsed range.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.Text;

namespace HandRetarget
{
    public enum JsonKind { Null, Bool, Number, String, Array, Object }

    public sealed class JsonValue
    {
        public JsonKind Kind { get; private set; }
        public bool Bool { get; private set; }
        public double Number { get; private set; }
        // Set for a number written without fraction or exponent whose value fits the type.
        public bool IsUnsigned { get; private set; }
        public ulong Unsigned { get; private set; }
        public bool IsInteger { get; private set; }
        public long Integer { get; private set; }
        public string String { get; private set; }

        readonly List<JsonValue> items;
        readonly List<string> keys;
        readonly Dictionary<string, JsonValue> members;

        JsonValue(JsonKind kind)
        {
            Kind = kind;
            if (kind == JsonKind.Array) items = new List<JsonValue>();
            if (kind == JsonKind.Object)
            {
                keys = new List<string>();
                members = new Dictionary<string, JsonValue>(StringComparer.Ordinal);
            }
        }

        internal static JsonValue MakeNull() { return new JsonValue(JsonKind.Null); }
        internal static JsonValue MakeBool(bool b) { return new JsonValue(JsonKind.Bool) { Bool = b }; }
        internal static JsonValue MakeString(string s) { return new JsonValue(JsonKind.String) { String = s }; }
        internal static JsonValue MakeArray() { return new JsonValue(JsonKind.Array); }
        internal static JsonValue MakeObject() { return new JsonValue(JsonKind.Object); }
        internal static JsonValue MakeNumber(double d, bool isUnsigned, ulong u, bool isInteger, long i)
        {
            return new JsonValue(JsonKind.Number) { Number = d, IsUnsigned = isUnsigned, Unsigned = u, IsInteger = isInteger, Integer = i };
        }

        internal bool TryAdd(string key, JsonValue v)
        {
            if (members.ContainsKey(key)) return false;
            keys.Add(key);
            members.Add(key, v);
            return true;
        }
        internal void Add(JsonValue v) { items.Add(v); }

        public bool IsObject { get { return Kind == JsonKind.Object; } }
        public bool IsArray { get { return Kind == JsonKind.Array; } }
        public bool IsString { get { return Kind == JsonKind.String; } }
        public bool IsNumber { get { return Kind == JsonKind.Number; } }

        // Array length (0 for other kinds).
        public int Count { get { return items != null ? items.Count : 0; } }
        public JsonValue this[int i] { get { return items[i]; } }

        // Object members in file order (empty for other kinds).
        public IList<string> Keys { get { return keys != null ? (IList<string>)keys.AsReadOnly() : new string[0]; } }
        public bool Has(string key) { return members != null && members.ContainsKey(key); }
        // The member's value, or null when absent or when this is not an object.
        public JsonValue Get(string key)
        {
            JsonValue v;
            if (members != null && members.TryGetValue(key, out v)) return v;
            return null;
        }

        // Compact JSON text, cut after maxChars characters (for error messages).
        public string Dump(int maxChars = 80)
        {
            var sb = new StringBuilder();
            Write(sb, maxChars);
            if (sb.Length > maxChars) { sb.Length = maxChars; sb.Append("..."); }
            return sb.ToString();
        }

        void Write(StringBuilder sb, int maxChars)
        {
            if (sb.Length > maxChars) return;
            switch (Kind)
            {
                case JsonKind.Null: sb.Append("null"); break;
                case JsonKind.Bool: sb.Append(Bool ? "true" : "false"); break;
                case JsonKind.Number:
                    if (IsUnsigned) sb.Append(Unsigned.ToString(CultureInfo.InvariantCulture));
                    else if (IsInteger) sb.Append(Integer.ToString(CultureInfo.InvariantCulture));
                    else sb.Append(Number.ToString("R", CultureInfo.InvariantCulture));
                    break;
                case JsonKind.String: WriteString(sb, String); break;
                case JsonKind.Array:
                    sb.Append('[');
                    for (int i = 0; i < items.Count && sb.Length <= maxChars; ++i)
                    {
                        if (i > 0) sb.Append(',');
                        items[i].Write(sb, maxChars);
                    }
                    sb.Append(']');
                    break;
                default:
                    sb.Append('{');
                    for (int i = 0; i < keys.Count && sb.Length <= maxChars; ++i)
                    {
                        if (i > 0) sb.Append(',');
                        WriteString(sb, keys[i]);
                        sb.Append(':');
                        members[keys[i]].Write(sb, maxChars);
                    }
                    sb.Append('}');
                    break;
            }
        }

        static void WriteString(StringBuilder sb, string s)
        {
            sb.Append('"');
            foreach (char c in s)
            {
                if (c == '"' || c == '\\') sb.Append('\\').Append(c);
                else if (c < 0x20) sb.Append("\\u").Append(((int)c).ToString("x4", CultureInfo.InvariantCulture));
                else sb.Append(c);
            }
            sb.Append('"');
        }
    }

    // What Parse does with one value, chosen by its path: keep it in the tree, or only check it
    // (its syntax, its numbers' double range, and with SkipCheckFloat their float range too) and
    // drop it, so that parts of a text nobody reads cost no memory.
    public enum JsonKeep { Keep, Skip, SkipCheckFloat }

    // Chooses, per value, whether Parse keeps it. Paths are "" for the top level, then
    // "scaler", "scaler.mean", "tensors[]" (any element of "tensors"), "tensors[].name", ...
    public abstract class JsonKeepPolicy
    {
        // The value of member key of the object at path; key is null when longer than the
        // parser's MaxKeyChars (so it cannot be any key a reader looks up).
        public abstract JsonKeep Member(string path, string key);
        // An element of the array at path.
        public abstract JsonKeep Element(string path);
    }

    public static class StrictJson
    {
        // As the C++ loader's limit (kMaxHeaderDepth in lib/src/io/model_file.cpp).
        public const int MaxDepth = 64;

        public class ParseException : FormatException
        {
            // Byte offset into the parsed range where the problem is.
            public long Offset { get; private set; }
            public ParseException(string message, long offset) : base(message) { Offset = offset; }
        }

        // A kept part of the text is larger than the limits Parse was given.
        public sealed class LimitException : ParseException
        {
            public LimitException(string message, long offset) : base(message, offset) { }
        }

        // A number in a SkipCheckFloat part is finite in double but beyond float's range.
        public sealed class FloatRangeException : ParseException
        {
            public string Path { get; private set; }  // "scaler.extra[2]"
            public string Text { get; private set; }  // the number as written
            public FloatRangeException(string path, string text, long offset)
                : base(path + " is " + text + ", outside float's range", offset)
            {
                Path = path;
                Text = text;
            }
        }

        public static JsonValue Parse(string text)
        {
            byte[] b = new UTF8Encoding(false, true).GetBytes(text);
            return Parse(b, 0, b.Length);
        }

        // Parses bytes[offset .. offset + count) as one JSON value.
        public static JsonValue Parse(byte[] bytes, int offset, int count)
        {
            return Parse(bytes, offset, count, null, int.MaxValue, int.MaxValue);
        }

        // The same, keeping only what policy (null: everything) keeps, and at most maxValues
        // values and maxChars characters of strings and keys in all (LimitException past them;
        // a kept key or string longer than MaxKeyChars is one too). Memory is then bounded by
        // the limits, whatever the text's size.
        public static JsonValue Parse(byte[] bytes, int offset, int count, JsonKeepPolicy policy, int maxValues, int maxChars)
        {
            if (bytes == null) throw new ArgumentNullException("bytes");
            if (offset < 0 || count < 0 || count > bytes.Length - offset) throw new ArgumentOutOfRangeException("count");
            var p = new Parser(bytes, offset, offset + count, policy, maxValues, maxChars);
            p.SkipSpace();
            JsonValue v = p.Value(0, "");
            p.SkipSpace();
            if (p.pos != p.end) throw p.Fail("unexpected text after the JSON value");
            return v;
        }

        // Longest key or string kept when a policy is given (a header's longest legitimate one,
        // a tensor name, has under 64 characters).
        public const int MaxKeyChars = 1024;

        sealed class Parser
        {
            readonly byte[] b;
            readonly int start;
            internal readonly int end;
            internal int pos;
            readonly StringBuilder sb = new StringBuilder();
            readonly JsonKeepPolicy policy;
            readonly int maxStringChars;
            int valuesLeft, charsLeft;
            // Inside a skipped value: per nesting level, where its key starts (-1: an array
            // element) and the element index, to name a number that fails the float check.
            readonly int[] skipKeyAt = new int[MaxDepth + 2];
            readonly int[] skipIndex = new int[MaxDepth + 2];
            // The skipped root: the member whose key starts at skipBaseKeyAt of the object at
            // skipBase, or element skipBaseIndex of the array at skipBase.
            string skipBase;
            int skipBaseKeyAt, skipBaseIndex;

            internal Parser(byte[] bytes, int start, int end, JsonKeepPolicy policy, int maxValues, int maxChars)
            {
                b = bytes;
                this.start = start;
                this.end = end;
                pos = start;
                this.policy = policy;
                valuesLeft = maxValues;
                charsLeft = maxChars;
                maxStringChars = policy != null ? MaxKeyChars : int.MaxValue;
            }

            internal ParseException Fail(string what) { return Fail(what, pos); }
            ParseException Fail(string what, int at) { return new ParseException(what, at - start); }

            internal void SkipSpace()
            {
                while (pos < end && (b[pos] == ' ' || b[pos] == '\t' || b[pos] == '\n' || b[pos] == '\r')) ++pos;
            }

            void Count()
            {
                if (--valuesLeft < 0) throw new LimitException("more JSON values than the reader keeps", pos - start);
            }

            string Kept(string s, int at)
            {
                if (s == null) throw new LimitException("a string longer than " + maxStringChars + " characters", at - start);
                charsLeft -= s.Length;
                if (charsLeft < 0) throw new LimitException("more characters of strings than the reader keeps", at - start);
                return s;
            }

            // A kept value at path.
            internal JsonValue Value(int depth, string path)
            {
                if (pos >= end) throw Fail("unexpected end of the JSON text");
                Count();
                byte c = b[pos];
                switch (c)
                {
                    case (byte)'{': return Object(depth + 1, path);
                    case (byte)'[': return Array(depth + 1, path);
                    case (byte)'"': { int at = pos; return JsonValue.MakeString(Kept(String(true), at)); }
                    case (byte)'t': Literal("true"); return JsonValue.MakeBool(true);
                    case (byte)'f': Literal("false"); return JsonValue.MakeBool(false);
                    case (byte)'n': Literal("null"); return JsonValue.MakeNull();
                    default:
                        if (c == '-' || (c >= '0' && c <= '9')) return Number(true, false, 0);
                        throw Fail("unexpected character '" + Printable(c) + "'");
                }
            }

            // A value at path that policy chose for the member (its key at keyAt) or the element
            // index of the container at parent: kept, or checked and dropped.
            JsonValue Child(JsonKeep keep, int depth, string path, string parent, int keyAt, int index)
            {
                if (keep == JsonKeep.Keep) return Value(depth, path);
                skipBase = parent;
                skipBaseKeyAt = keyAt;
                skipBaseIndex = index;
                Skip(depth, 0, keep == JsonKeep.SkipCheckFloat);
                return null;
            }

            static string Printable(byte c)
            {
                return c >= 0x20 && c < 0x7f ? ((char)c).ToString() : "\\x" + c.ToString("x2", CultureInfo.InvariantCulture);
            }

            void Literal(string word)
            {
                for (int i = 0; i < word.Length; ++i)
                {
                    if (pos + i >= end || b[pos + i] != word[i]) throw Fail("invalid literal (expected " + word + ")");
                }
                pos += word.Length;
            }

            JsonValue Object(int depth, string path)
            {
                if (depth > MaxDepth) throw Fail("nesting deeper than " + MaxDepth + " levels");
                ++pos;  // '{'
                JsonValue o = JsonValue.MakeObject();
                HashSet<string> skippedKeys = null;
                SkipSpace();
                if (pos < end && b[pos] == '}') { ++pos; return o; }
                for (;;)
                {
                    SkipSpace();
                    if (pos >= end || b[pos] != '"') throw Fail("expected a string key");
                    int keyAt = pos;
                    string key = String(true);
                    SkipSpace();
                    if (pos >= end || b[pos] != ':') throw Fail("expected ':' after an object key");
                    ++pos;
                    SkipSpace();
                    JsonKeep keep = policy == null ? JsonKeep.Keep : policy.Member(path, key);
                    if (keep == JsonKeep.Keep)
                    {
                        Kept(key, keyAt);
                        string child = path.Length == 0 ? key : path + "." + key;
                        JsonValue v = Value(depth, child);
                        if (!o.TryAdd(key, v)) throw Fail("duplicate key \"" + key + "\"", keyAt);
                    }
                    else
                    {
                        // A dropped member's key must be unique too, as the C++ reader requires
                        // of every key; the policy decides by key, so a duplicate of a dropped
                        // key is dropped too and is found here.
                        NoteKey(ref skippedKeys, key, keyAt);
                        Child(keep, depth, null, path, keyAt, -1);
                    }
                    SkipSpace();
                    if (pos >= end) throw Fail("unexpected end inside an object");
                    if (b[pos] == ',') { ++pos; continue; }
                    if (b[pos] == '}') { ++pos; return o; }
                    throw Fail("expected ',' or '}' in an object");
                }
            }

            JsonValue Array(int depth, string path)
            {
                if (depth > MaxDepth) throw Fail("nesting deeper than " + MaxDepth + " levels");
                ++pos;  // '['
                JsonValue a = JsonValue.MakeArray();
                SkipSpace();
                if (pos < end && b[pos] == ']') { ++pos; return a; }
                JsonKeep keep = policy == null ? JsonKeep.Keep : policy.Element(path);
                string child = keep == JsonKeep.Keep && policy != null ? path + "[]" : path;
                for (int i = 0; ; ++i)
                {
                    SkipSpace();
                    JsonValue v = Child(keep, depth, child, path, -1, i);
                    if (v != null) a.Add(v);
                    SkipSpace();
                    if (pos >= end) throw Fail("unexpected end inside an array");
                    if (b[pos] == ',') { ++pos; continue; }
                    if (b[pos] == ']') { ++pos; return a; }
                    throw Fail("expected ',' or ']' in an array");
                }
            }

            // A dropped value: the same grammar, nothing built. level counts the nesting below
            // the skipped value's root, for naming a number that fails the float check.
            void Skip(int depth, int level, bool checkFloat)
            {
                if (pos >= end) throw Fail("unexpected end of the JSON text");
                byte c = b[pos];
                if (c == '{' || c == '[')
                {
                    bool obj = c == '{';
                    if (depth + 1 > MaxDepth) throw Fail("nesting deeper than " + MaxDepth + " levels");
                    ++pos;
                    SkipSpace();
                    byte close = obj ? (byte)'}' : (byte)']';
                    if (pos < end && b[pos] == close) { ++pos; return; }
                    HashSet<string> keys = null;
                    for (int i = 0; ; ++i)
                    {
                        SkipSpace();
                        skipIndex[level] = i;
                        skipKeyAt[level] = -1;
                        if (obj)
                        {
                            if (pos >= end || b[pos] != '"') throw Fail("expected a string key");
                            int keyAt = pos;
                            skipKeyAt[level] = keyAt;
                            NoteKey(ref keys, String(true), keyAt);
                            SkipSpace();
                            if (pos >= end || b[pos] != ':') throw Fail("expected ':' after an object key");
                            ++pos;
                            SkipSpace();
                        }
                        Skip(depth + 1, level + 1, checkFloat);
                        SkipSpace();
                        if (pos >= end) throw Fail(obj ? "unexpected end inside an object" : "unexpected end inside an array");
                        if (b[pos] == ',') { ++pos; continue; }
                        if (b[pos] == close) { ++pos; return; }
                        throw Fail(obj ? "expected ',' or '}' in an object" : "expected ',' or ']' in an array");
                    }
                }
                switch (c)
                {
                    case (byte)'"': String(false); return;
                    case (byte)'t': Literal("true"); return;
                    case (byte)'f': Literal("false"); return;
                    case (byte)'n': Literal("null"); return;
                    default:
                        if (c == '-' || (c >= '0' && c <= '9')) { Number(false, checkFloat, level); return; }
                        throw Fail("unexpected character '" + Printable(c) + "'");
                }
            }

            // Records the key of a dropped member (its opening quote at keyAt) in keys, made on
            // first use; a key seen before is refused. Each counts against the reader's limits,
            // so what a header of dropped objects can make the reader hold stays bounded.
            void NoteKey(ref HashSet<string> keys, string key, int keyAt)
            {
                Count();
                Kept(key, keyAt);
                if (keys == null) keys = new HashSet<string>(StringComparer.Ordinal);
                if (!keys.Add(key)) throw Fail("duplicate key \"" + key + "\"", keyAt);
            }

            // The key whose opening quote is at at, decoded (pos is left where it was).
            string DecodeKey(int at)
            {
                int saved = pos;
                pos = at;
                string s = String(true);
                pos = saved;
                return s ?? "<key of more than " + maxStringChars + " characters>";
            }

            // The path of the number being skipped at nesting level levels below the skip root.
            string SkipPath(int levels)
            {
                var p = new StringBuilder(skipBase);
                if (skipBaseKeyAt >= 0) p.Append(p.Length > 0 ? "." : "").Append(DecodeKey(skipBaseKeyAt));
                else p.Append('[').Append(skipBaseIndex).Append(']');
                for (int l = 0; l < levels; ++l)
                {
                    if (skipKeyAt[l] >= 0) p.Append('.').Append(DecodeKey(skipKeyAt[l]));
                    else p.Append('[').Append(skipIndex[l]).Append(']');
                }
                return p.ToString();
            }

            int Hex4()
            {
                if (end - pos < 4) throw Fail("truncated \\u escape");
                int v = 0;
                for (int i = 0; i < 4; ++i)
                {
                    byte c = b[pos++];
                    int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
                    if (d < 0) throw Fail("invalid hex digit in a \\u escape", pos - 1);
                    v = v * 16 + d;
                }
                return v;
            }

            // The string at pos, validated; build: its text, or null if longer than
            // maxStringChars (then nothing past that is stored, but all of it is validated).
            string String(bool build)
            {
                ++pos;  // '"'
                sb.Length = 0;
                bool keep = build;
                for (;;)
                {
                    if (keep && sb.Length > maxStringChars)
                    {
                        keep = false;
                        sb.Length = 0;
                    }
                    if (pos >= end) throw Fail("unterminated string");
                    byte c = b[pos];
                    if (c == '"')
                    {
                        ++pos;
                        return keep ? sb.ToString() : null;
                    }
                    if (c < 0x20) throw Fail("unescaped control character in a string");
                    if (c == '\\')
                    {
                        ++pos;
                        if (pos >= end) throw Fail("unterminated string");
                        byte e = b[pos++];
                        char ch;
                        switch (e)
                        {
                            case (byte)'"': ch = '"'; break;
                            case (byte)'\\': ch = '\\'; break;
                            case (byte)'/': ch = '/'; break;
                            case (byte)'b': ch = '\b'; break;
                            case (byte)'f': ch = '\f'; break;
                            case (byte)'n': ch = '\n'; break;
                            case (byte)'r': ch = '\r'; break;
                            case (byte)'t': ch = '\t'; break;
                            case (byte)'u':
                            {
                                int at = pos - 2;
                                int u = Hex4();
                                if (u >= 0xD800 && u <= 0xDBFF)
                                {
                                    if (end - pos < 2 || b[pos] != '\\' || b[pos + 1] != 'u') throw Fail("unpaired high surrogate escape", at);
                                    pos += 2;
                                    int lo = Hex4();
                                    if (lo < 0xDC00 || lo > 0xDFFF) throw Fail("unpaired high surrogate escape", at);
                                    if (keep) sb.Append((char)u).Append((char)lo);
                                    continue;
                                }
                                if (u >= 0xDC00 && u <= 0xDFFF) throw Fail("unpaired low surrogate escape", at);
                                ch = (char)u;
                                break;
                            }
                            default: throw Fail("invalid escape '\\" + Printable(e) + "'", pos - 2);
                        }
                        if (keep) sb.Append(ch);
                        continue;
                    }
                    if (c < 0x80)
                    {
                        if (keep) sb.Append((char)c);
                        ++pos;
                        continue;
                    }
                    Utf8(keep);
                }
            }

            // One multi-byte UTF-8 sequence at pos, validated (RFC 3629).
            void Utf8(bool keep)
            {
                int at = pos;
                byte c = b[pos];
                int n, cp, min;
                if (c >= 0xC2 && c <= 0xDF) { n = 1; cp = c & 0x1F; min = 0x80; }
                else if (c >= 0xE0 && c <= 0xEF) { n = 2; cp = c & 0x0F; min = 0x800; }
                else if (c >= 0xF0 && c <= 0xF4) { n = 3; cp = c & 0x07; min = 0x10000; }
                else throw Fail("invalid UTF-8 byte 0x" + c.ToString("x2", CultureInfo.InvariantCulture));
                if (end - pos < n + 1) throw Fail("truncated UTF-8 sequence");
                for (int i = 1; i <= n; ++i)
                {
                    byte t = b[pos + i];
                    if ((t & 0xC0) != 0x80) throw Fail("invalid UTF-8 continuation byte", pos + i);
                    cp = (cp << 6) | (t & 0x3F);
                }
                if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) throw Fail("invalid UTF-8 sequence", at);
                pos += n + 1;
                if (!keep) return;
                if (cp >= 0x10000)
                {
                    cp -= 0x10000;
                    sb.Append((char)(0xD800 + (cp >> 10))).Append((char)(0xDC00 + (cp & 0x3FF)));
                }
                else
                {
                    sb.Append((char)cp);
                }
            }

            // The number at pos. build: its value; otherwise only checked (checkFloat: also
            // within float's range, else a FloatRangeException naming it, level levels below
            // the skipped root).
            JsonValue Number(bool build, bool checkFloat, int level)
            {
                int s = pos;
                bool negative = false;
                if (b[pos] == '-') { negative = true; ++pos; }
                if (pos >= end || b[pos] < '0' || b[pos] > '9') throw Fail("expected a digit");
                if (b[pos] == '0')
                {
                    ++pos;
                    if (pos < end && b[pos] >= '0' && b[pos] <= '9') throw Fail("leading zero in a number");
                }
                else
                {
                    while (pos < end && b[pos] >= '0' && b[pos] <= '9') ++pos;
                }
                // The decimal exponent of the leading digit, for a skipped number: below 38 it is
                // within float's range (and double's) and is not parsed.
                // (long.MinValue: every digit so far is 0.)
                int intStart = s + (negative ? 1 : 0);
                long magnitude = b[intStart] == '0' ? long.MinValue : pos - intStart - 1;
                bool integral = true;
                if (pos < end && b[pos] == '.')
                {
                    integral = false;
                    ++pos;
                    if (pos >= end || b[pos] < '0' || b[pos] > '9') throw Fail("expected a digit after '.'");
                    int fracStart = pos;
                    while (pos < end && b[pos] >= '0' && b[pos] <= '9') ++pos;
                    if (magnitude == long.MinValue)
                    {
                        // 0.000ddd: the first non-zero fraction digit leads.
                        for (int k = fracStart; k < pos; ++k)
                        {
                            if (b[k] != '0') { magnitude = -(k - fracStart + 1); break; }
                        }
                    }
                }
                if (pos < end && (b[pos] == 'e' || b[pos] == 'E'))
                {
                    integral = false;
                    ++pos;
                    bool minus = pos < end && b[pos] == '-';
                    if (pos < end && (b[pos] == '+' || b[pos] == '-')) ++pos;
                    if (pos >= end || b[pos] < '0' || b[pos] > '9') throw Fail("expected a digit in the exponent");
                    long e = 0;
                    while (pos < end && b[pos] >= '0' && b[pos] <= '9')
                    {
                        if (e < 1000000000L) e = e * 10 + (b[pos] - '0');
                        ++pos;
                    }
                    if (magnitude != long.MinValue) magnitude += minus ? -e : e;
                }
                if (!build && magnitude < 38) return null;
                string text = Encoding.ASCII.GetString(b, s, pos - s);
                double d;
                // .NET Framework's parser throws OverflowException past double's range, .NET Core
                // returns infinity: refuse both ways.
                try
                {
                    d = double.Parse(text, NumberStyles.Float, CultureInfo.InvariantCulture);
                }
                catch (OverflowException)
                {
                    throw Fail("number " + text + " is out of the range of a double", s);
                }
                if (double.IsInfinity(d) || double.IsNaN(d)) throw Fail("number " + text + " is out of the range of a double", s);
                if (!build)
                {
                    if (checkFloat && !(Math.Abs(d) <= float.MaxValue)) throw new FloatRangeException(SkipPath(level), text, s - start);
                    return null;
                }
                bool isUnsigned = false, isInteger = false;
                ulong u = 0;
                long i = 0;
                if (integral)
                {
                    isUnsigned = !negative && ulong.TryParse(text, NumberStyles.None, CultureInfo.InvariantCulture, out u);
                    isInteger = long.TryParse(text, NumberStyles.AllowLeadingSign, CultureInfo.InvariantCulture, out i);
                }
                return JsonValue.MakeNumber(d, isUnsigned, u, isInteger, i);
            }
        }
    }
}
