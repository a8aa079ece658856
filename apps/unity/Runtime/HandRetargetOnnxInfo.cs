// What `handretarget-predict export` writes into an ONNX file's metadata props (docs/onnx.md,
// "Metadata props"), read and checked: the joints in the order of the `angles` and `rotations`
// outputs, the context T of the `glove` input [N, T, 4], whether the graph mirrors the hand.
// An ONNX runtime gives the graph, not these: in Unity the Editor reads them when it imports the
// file (HandRetarget.Editor.InferenceEngine) and keeps them in a HandRetargetOnnxMetadata asset.
// No UnityEngine dependency.
//
// FromMetadata throws HandRetargetOnnxException naming the file and the key: a missing key, a
// context that is not a positive integer, joint names that disagree with the layout.
using System;
using System.Collections.Generic;
using System.Globalization;

namespace HandRetarget
{
    public sealed class HandRetargetOnnxException : Exception
    {
        public HandRetargetOnnxException(string message) : base(message) { }
    }

    public sealed class HandRetargetOnnxInfo
    {
        // The exporter's ModelProto.producer_name.
        public const string Producer = "handretarget";

        public string Layout { get; private set; }          // finger letters, e.g. "TIMRP"
        public string[] JointNames { get; private set; }    // "Thumb01", ...: the order of the outputs
        public string[] AngleColumns { get; private set; }  // "Joint1Tx", ...: 3 per joint
        public int Context { get; private set; }            // frames T per input window
        public bool Mirror { get; private set; }
        public string ModelKind { get; private set; }
        public string Encoding { get; private set; }
        public string SynergyMode { get; private set; }
        public string ModelSha256 { get; private set; }
        public string Summary { get; private set; }

        public int JointCount { get { return JointNames.Length; } }

        // True when producer (ModelProto.producer_name) says the file came from our exporter.
        public static bool IsOurs(string producer) { return producer == Producer; }

        public static HandRetargetOnnxInfo FromMetadata(IDictionary<string, string> props, string name)
        {
            if (props == null) throw new HandRetargetOnnxException(name + ": the ONNX file has no metadata props (export it with handretarget-predict export)");
            var info = new HandRetargetOnnxInfo();
            info.Layout = Required(props, "layout", name);
            CheckLayout(info.Layout, name);
            info.JointNames = Required(props, "joint_names", name).Split(',');
            info.AngleColumns = Required(props, "angle_columns", name).Split(',');
            int joints = info.Layout.Length * 3;
            if (info.JointNames.Length != joints)
                throw new HandRetargetOnnxException(name + ": joint_names has " + info.JointNames.Length + " names, layout '" + info.Layout + "' has " + joints + " joints");
            if (info.AngleColumns.Length != 3 * joints)
                throw new HandRetargetOnnxException(name + ": angle_columns has " + info.AngleColumns.Length + " names, layout '" + info.Layout + "' has " + 3 * joints + " angles");
            for (int i = 0; i < info.AngleColumns.Length; ++i)
            {
                string expected = GloveCsvFormat.AngleColumn(info.Layout, i);
                if (info.AngleColumns[i] != expected)
                    throw new HandRetargetOnnxException(name + ": angle_columns[" + i + "] is '" + info.AngleColumns[i] + "', layout '" + info.Layout + "' has '" + expected + "' there");
            }
            string context = Required(props, "context", name);
            int t;
            if (!int.TryParse(context, NumberStyles.None, CultureInfo.InvariantCulture, out t) || t < 1)
                throw new HandRetargetOnnxException(name + ": context is '" + context + "', expected a whole number of frames >= 1");
            info.Context = t;
            string mirror = Required(props, "mirror", name);
            if (mirror != "true" && mirror != "false")
                throw new HandRetargetOnnxException(name + ": mirror is '" + mirror + "', expected true or false");
            info.Mirror = mirror == "true";
            info.ModelKind = Optional(props, "model_kind");
            info.Encoding = Optional(props, "encoding");
            info.SynergyMode = Optional(props, "synergy_mode");
            info.ModelSha256 = Optional(props, "model_sha256");
            info.Summary = Optional(props, "summary");
            return info;
        }

        static void CheckLayout(string layout, string name)
        {
            try
            {
                GloveCsvFormat.AngleCount(layout);
            }
            catch (ArgumentException e)
            {
                throw new HandRetargetOnnxException(name + ": layout: " + e.Message);
            }
        }

        static string Required(IDictionary<string, string> props, string key, string name)
        {
            string v;
            if (!props.TryGetValue(key, out v) || v == null)
                throw new HandRetargetOnnxException(name + ": the ONNX metadata has no '" + key + "' (export it with handretarget-predict export)");
            return v;
        }

        static string Optional(IDictionary<string, string> props, string key)
        {
            string v;
            return props.TryGetValue(key, out v) && v != null ? v : "";
        }
    }
}
