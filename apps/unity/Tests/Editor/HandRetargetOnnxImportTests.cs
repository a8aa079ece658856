// The ONNX metadata kept as a HandRetargetOnnxMetadata sub-asset when an export is imported.
using System.Collections.Generic;
using NUnit.Framework;
using HandRetarget.Editor;
using HandRetarget.Tests;

namespace HandRetarget.EditorTests
{
    [TestFixture]
    public class HandRetargetOnnxImportTests
    {
        [Test]
        public void OurExportGetsItsMetadataAsASubAsset()
        {
            var ctx = new RecordingImportTarget("Assets/hand.onnx");
            HandRetargetOnnxMetadata meta = HandRetargetOnnxImport.AddMetadata(ctx, "handretarget", HandRetargetOnnxInfoTests.Props("TIMRP", 4, true));
            Assert.IsNotNull(meta);
            Assert.AreEqual(1, ctx.Added.Count);
            Assert.AreSame(meta, ctx.Added[0].Value);
            Assert.IsNull(ctx.mainObject);  // the ModelAsset stays the main object
            Assert.AreEqual(15, meta.JointCount);
            Assert.AreEqual("Thumb01", meta.JointNames[0]);
            Assert.AreEqual("Pinky03", meta.JointNames[14]);
            Assert.AreEqual(4, meta.Context);
            Assert.IsTrue(meta.Mirror);
            Assert.AreEqual("TIMRP", meta.Layout);
            Assert.AreEqual("hand handretarget metadata", meta.name);
            Assert.IsEmpty(ctx.Warnings);
        }

        [Test]
        public void ARealExportsMetadata()
        {
            var ctx = new RecordingImportTarget("Assets/tiny.onnx");
            HandRetargetOnnxMetadata meta = HandRetargetOnnxImport.AddMetadata(ctx, TestModel.OnnxProducer, TestModel.OnnxMetadata());
            Assert.IsNotNull(meta);
            Assert.AreEqual(9, meta.JointCount);
            Assert.AreEqual(1, meta.Context);
            Assert.AreEqual(TestModel.Summary, meta.Summary);
            Assert.IsEmpty(ctx.Warnings);
        }

        [Test]
        public void OtherExportersFilesAreLeftAlone()
        {
            var ctx = new RecordingImportTarget("Assets/other.onnx");
            Assert.IsNull(HandRetargetOnnxImport.AddMetadata(ctx, "pytorch", new Dictionary<string, string>()));
            Assert.IsEmpty(ctx.Added);
            Assert.IsEmpty(ctx.Warnings);
        }

        [Test]
        public void BadMetadataIsAWarningNamingTheKey()
        {
            Dictionary<string, string> props = HandRetargetOnnxInfoTests.Props("TIM", 1, false);
            props.Remove("joint_names");
            var ctx = new RecordingImportTarget("Assets/hand.onnx");
            Assert.IsNull(HandRetargetOnnxImport.AddMetadata(ctx, "handretarget", props));
            Assert.IsEmpty(ctx.Added);
            Assert.AreEqual(1, ctx.Warnings.Count);
            StringAssert.StartsWith("hand.onnx: the ONNX metadata has no 'joint_names'", ctx.Warnings[0]);
        }
    }
}
