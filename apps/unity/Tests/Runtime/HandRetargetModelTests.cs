// The in-process model and its asset against a small model file that handretarget-train wrote
// (TestModel.cs, generated with the C++ predictor's angles for the same inputs).
using System;
using NUnit.Framework;

namespace HandRetarget.Tests
{
    [TestFixture]
    public class HandRetargetModelTests
    {
        // Float rounding of sums taken in another order (apps/unity/README.md, "Parity").
        const float ToleranceDegrees = 1e-3f;

        static float AngleDifference(float a, float b)
        {
            double d = Math.IEEERemainder(a - b, 360.0);
            return (float)Math.Abs(d);
        }

        public static void AssertPredictsTheCppAngles(HandRetargetModel model)
        {
            HandRetargetStream stream = model.CreateStream();
            var angles = new float[model.AngleCount];
            for (int row = 0; row < TestModel.Inputs.Length; ++row)
            {
                stream.Predict(TestModel.Inputs[row], angles);
                for (int i = 0; i < angles.Length; ++i)
                {
                    float d = AngleDifference(angles[i], TestModel.Angles[row][i]);
                    if (!(d <= ToleranceDegrees))
                        Assert.Fail("row " + row + " angle " + i + ": " + angles[i] + " deg, the C++ predictor " + TestModel.Angles[row][i] + " deg");
                }
            }
        }

        [Test]
        public void LoadsTheFileAndPredictsTheCppAngles()
        {
            HandRetargetModel model = HandRetargetModel.Load(TestModel.Bytes(), TestModel.Name, HandRetargetModel.DefaultKernel);
            Assert.AreEqual(TestModel.Summary, model.Summary);
            Assert.AreEqual(TestModel.Fingers, model.Fingers);
            Assert.AreEqual(TestModel.Angles[0].Length, model.AngleCount);
            AssertPredictsTheCppAngles(model);
        }

        [Test]
        public void EveryTruncationIsRefusedNamingTheFile()
        {
            byte[] bytes = TestModel.Bytes();
            for (int n = 0; n < bytes.Length; n += 1 + n / 64)
            {
                var cut = new byte[n];
                Array.Copy(bytes, cut, n);
                var e = Assert.Throws<HandRetargetModelException>(() => HandRetargetModel.Load(cut, TestModel.Name, HandRetargetModel.DefaultKernel),
                                                                  "truncated at byte " + n);
                StringAssert.StartsWith(TestModel.Name + ": ", e.Message);
            }
        }

        [Test]
        public void AFlippedBitIsAChecksumMismatch()
        {
            byte[] bytes = TestModel.Bytes();
            bytes[bytes.Length - 5] ^= 0x10;
            var e = Assert.Throws<HandRetargetModelException>(() => HandRetargetModel.Load(bytes, TestModel.Name, HandRetargetModel.DefaultKernel));
            StringAssert.Contains("checksum", e.Message);
        }

        [Test]
        public void TheAssetHoldsTheFileAndItsSummary()
        {
            HandRetargetModelAsset asset = HandRetargetModelAsset.FromBytes(TestModel.Bytes(), TestModel.Name);
            Assert.AreEqual(TestModel.Summary, asset.Summary);
            Assert.AreEqual(TestModel.Fingers, asset.Fingers);
            Assert.AreEqual(TestModel.Angles[0].Length, asset.AngleCount);
            Assert.AreEqual(1, asset.Context);
            Assert.AreEqual(2, asset.FormatVersion);
            Assert.AreEqual(TestModel.Bytes().Length, asset.ByteCount);
            Assert.AreEqual("", asset.Warning);
            AssertPredictsTheCppAngles(asset.Load());
        }

        [Test]
        public void TheAssetKeepsItsOwnCopyOfTheBytes()
        {
            byte[] bytes = TestModel.Bytes();
            HandRetargetModelAsset asset = HandRetargetModelAsset.FromBytes(bytes, TestModel.Name);
            for (int i = 0; i < bytes.Length; ++i) bytes[i] = 0;
            AssertPredictsTheCppAngles(asset.Load());
        }

        [Test]
        public void NoAssetFromABadFile()
        {
            byte[] bytes = TestModel.Bytes();
            bytes[8] = 99;  // the format version
            var e = Assert.Throws<HandRetargetModelException>(() => HandRetargetModelAsset.FromBytes(bytes, "bad.hrm"));
            StringAssert.StartsWith("bad.hrm: byte 8: format version 99", e.Message);
        }
    }
}
