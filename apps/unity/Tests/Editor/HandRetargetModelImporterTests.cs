// The .hrm importer and its Inspector, given an import target that records what the importer
// adds and logs (in an import, Unity's AssetImportContext takes its place).
using NUnit.Framework;
using HandRetarget.Editor;
using HandRetarget.Tests;

namespace HandRetarget.EditorTests
{
    [TestFixture]
    public class HandRetargetModelImporterTests
    {
        [Test]
        public void AModelFileBecomesTheMainAsset()
        {
            var ctx = new RecordingImportTarget("Assets/Models/hand.hrm");
            HandRetargetModelAsset asset = HandRetargetModelImporter.Import(ctx, TestModel.Bytes());
            Assert.IsNotNull(asset);
            Assert.AreSame(asset, ctx.mainObject);
            Assert.AreEqual(1, ctx.Added.Count);
            Assert.AreSame(asset, ctx.Added[0].Value);
            Assert.AreEqual("hand", asset.name);
            Assert.AreEqual(TestModel.Summary, asset.Summary);
            Assert.IsEmpty(ctx.Errors);
            Assert.IsEmpty(ctx.Warnings);
            HandRetargetModelTests.AssertPredictsTheCppAngles(asset.Load());
        }

        [Test]
        public void ABadFileIsRefusedWithTheReadersMessage()
        {
            byte[] bytes = TestModel.Bytes();
            bytes[bytes.Length - 5] ^= 0x10;
            var ctx = new RecordingImportTarget("Assets/Models/broken.hrm");
            Assert.IsNull(HandRetargetModelImporter.Import(ctx, bytes));
            Assert.IsNull(ctx.mainObject);
            Assert.IsEmpty(ctx.Added);
            Assert.AreEqual(1, ctx.Errors.Count);
            StringAssert.StartsWith("broken.hrm: checksum mismatch", ctx.Errors[0]);
        }

        [Test]
        public void AnEmptyFileIsRefused()
        {
            var ctx = new RecordingImportTarget("Assets/empty.hrm");
            Assert.IsNull(HandRetargetModelImporter.Import(ctx, new byte[0]));
            Assert.AreEqual(1, ctx.Errors.Count);
            StringAssert.StartsWith("empty.hrm: ", ctx.Errors[0]);
        }

        [Test]
        public void TheInspectorShowsTheSummary()
        {
            HandRetargetModelAsset asset = HandRetargetModelAsset.FromBytes(TestModel.Bytes(), TestModel.Name);
            string[][] rows = HandRetargetModelInspector.Rows(asset);
            Assert.AreEqual("Summary", rows[0][0]);
            Assert.AreEqual(TestModel.Summary, rows[0][1]);
            Assert.AreEqual(TestModel.Fingers, rows[1][1]);
            Assert.AreEqual(TestModel.Angles[0].Length.ToString(), rows[2][1]);
            Assert.AreEqual("version 2, " + TestModel.Bytes().Length + " bytes", rows[4][1]);
        }
    }
}
