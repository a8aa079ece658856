// HandRetargetOnnxInfo: the metadata props `handretarget-predict export` writes (docs/onnx.md).
using System.Collections.Generic;
using NUnit.Framework;

namespace HandRetarget.Tests
{
    [TestFixture]
    public class HandRetargetOnnxInfoTests
    {
        static readonly string[] Titles = { "Thumb", "Index", "Middle", "Ring", "Pinky" };

        // The props the exporter writes for a model of layout `fingers`.
        public static Dictionary<string, string> Props(string fingers, int context, bool mirror)
        {
            var joints = new List<string>();
            foreach (char f in fingers)
                for (int j = 1; j <= 3; ++j) joints.Add(Titles[GloveCsvFormat.AllFingers.IndexOf(f)] + "0" + j);
            var angles = new List<string>();
            for (int i = 0; i < GloveCsvFormat.AngleCount(fingers); ++i) angles.Add(GloveCsvFormat.AngleColumn(fingers, i));
            return new Dictionary<string, string>
            {
                { "layout", fingers }, { "joint_names", string.Join(",", joints.ToArray()) },
                { "angle_columns", string.Join(",", angles.ToArray()) }, { "context", context.ToString() },
                { "mirror", mirror ? "true" : "false" }, { "model_kind", "fcnn" }, { "encoding", "{\"name\":\"rot6d\"}" },
                { "synergy_mode", "none" }, { "model_format_version", "2" }, { "model_sha256", new string('a', 64) },
                { "summary", "fcnn 4-8-54, 100 parameters" },
            };
        }

        [Test]
        public void ReadsWhatTheExporterWrites()
        {
            HandRetargetOnnxInfo info = HandRetargetOnnxInfo.FromMetadata(Props("TIM", 4, true), "hand.onnx");
            Assert.AreEqual("TIM", info.Layout);
            Assert.AreEqual(9, info.JointCount);
            Assert.AreEqual("Thumb01", info.JointNames[0]);
            Assert.AreEqual("Middle03", info.JointNames[8]);
            Assert.AreEqual(27, info.AngleColumns.Length);
            Assert.AreEqual("Joint3Mz", info.AngleColumns[26]);
            Assert.AreEqual(4, info.Context);
            Assert.IsTrue(info.Mirror);
            Assert.AreEqual("fcnn", info.ModelKind);
            Assert.AreEqual(new string('a', 64), info.ModelSha256);
            Assert.AreEqual("fcnn 4-8-54, 100 parameters", info.Summary);

            HandRetargetOnnxInfo five = HandRetargetOnnxInfo.FromMetadata(Props("TIMRP", 1, false), "hand.onnx");
            Assert.AreEqual(15, five.JointCount);
            Assert.AreEqual("Pinky03", five.JointNames[14]);
            Assert.IsFalse(five.Mirror);
        }

        [Test]
        public void ReadsARealExport()
        {
            // TestModel's ONNX export, as handretarget-predict export wrote it.
            Assert.IsTrue(HandRetargetOnnxInfo.IsOurs(TestModel.OnnxProducer));
            HandRetargetOnnxInfo info = HandRetargetOnnxInfo.FromMetadata(TestModel.OnnxMetadata(), "tiny.onnx");
            Assert.AreEqual(TestModel.Fingers, info.Layout);
            Assert.AreEqual(TestModel.Angles[0].Length / 3, info.JointCount);
            Assert.AreEqual(new[] { "Thumb01", "Thumb02", "Thumb03", "Index01", "Index02", "Index03", "Middle01", "Middle02", "Middle03" },
                            info.JointNames);
            Assert.AreEqual(1, info.Context);
            Assert.IsFalse(info.Mirror);
            Assert.AreEqual("fcnn", info.ModelKind);
            Assert.AreEqual(TestModel.Summary, info.Summary);
            Assert.AreEqual(64, info.ModelSha256.Length);
        }

        [Test]
        public void OnlyOurProducerIsOurs()
        {
            Assert.IsTrue(HandRetargetOnnxInfo.IsOurs("handretarget"));
            Assert.IsFalse(HandRetargetOnnxInfo.IsOurs("pytorch"));
            Assert.IsFalse(HandRetargetOnnxInfo.IsOurs(null));
        }

        [TestCase("layout", null, "hand.onnx: the ONNX metadata has no 'layout'")]
        [TestCase("joint_names", null, "hand.onnx: the ONNX metadata has no 'joint_names'")]
        [TestCase("context", null, "hand.onnx: the ONNX metadata has no 'context'")]
        [TestCase("mirror", null, "hand.onnx: the ONNX metadata has no 'mirror'")]
        [TestCase("context", "0", "hand.onnx: context is '0', expected a whole number of frames >= 1")]
        [TestCase("context", "-1", "hand.onnx: context is '-1', expected a whole number of frames >= 1")]
        [TestCase("context", "2.5", "hand.onnx: context is '2.5', expected a whole number of frames >= 1")]
        [TestCase("mirror", "yes", "hand.onnx: mirror is 'yes', expected true or false")]
        [TestCase("layout", "TIMRP", "hand.onnx: joint_names has 9 names, layout 'TIMRP' has 15 joints")]
        [TestCase("layout", "MIT", "hand.onnx: layout: fingers 'MIT' must be a subsequence of TIMRP, in that order")]
        [TestCase("joint_names", "Thumb01", "hand.onnx: joint_names has 1 names, layout 'TIM' has 9 joints")]
        [TestCase("angle_columns", "Joint1Tx", "hand.onnx: angle_columns has 1 names, layout 'TIM' has 27 angles")]
        public void RefusesNamingTheKey(string key, string value, string message)
        {
            Dictionary<string, string> props = Props("TIM", 1, false);
            if (value == null) props.Remove(key); else props[key] = value;
            var e = Assert.Throws<HandRetargetOnnxException>(() => HandRetargetOnnxInfo.FromMetadata(props, "hand.onnx"));
            StringAssert.StartsWith(message, e.Message);
        }

        [Test]
        public void AngleColumnsMustBeInTheLayoutsOrder()
        {
            Dictionary<string, string> props = Props("TIM", 1, false);
            props["angle_columns"] = props["angle_columns"].Replace("Joint1Tx,Joint1Ty", "Joint1Ty,Joint1Tx");
            var e = Assert.Throws<HandRetargetOnnxException>(() => HandRetargetOnnxInfo.FromMetadata(props, "hand.onnx"));
            Assert.AreEqual("hand.onnx: angle_columns[0] is 'Joint1Ty', layout 'TIM' has 'Joint1Tx' there", e.Message);
        }

        [Test]
        public void NoPropsAtAll()
        {
            var e = Assert.Throws<HandRetargetOnnxException>(() => HandRetargetOnnxInfo.FromMetadata(null, "x.onnx"));
            StringAssert.StartsWith("x.onnx: the ONNX file has no metadata props", e.Message);
        }
    }
}
