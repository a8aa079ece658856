// GloveWindow: the ONNX export's input window, filled at the start as the server's stream is.
using System;
using NUnit.Framework;

namespace HandRetarget.Tests
{
    [TestFixture]
    public class GloveWindowTests
    {
        static float[] Frame(int k) { return new float[] { k, k + 0.25f, k + 0.5f, k + 0.75f }; }

        // docs/onnx.md: frame k's window holds frames max(0, k - (T-1) + t), t = 0 (oldest) .. T-1.
        static void AssertWindow(GloveWindow w, int k)
        {
            int t = w.Context;
            for (int s = 0; s < t; ++s)
            {
                float[] expected = Frame(Math.Max(0, k - (t - 1) + s));
                for (int i = 0; i < 4; ++i)
                    Assert.AreEqual(expected[i], w.Frames[4 * s + i], "frame " + k + ", slot " + s + ", input " + i);
            }
        }

        [TestCase(1)]
        [TestCase(2)]
        [TestCase(4)]
        [TestCase(7)]
        public void EachWindowHoldsTheLastFramesAndTheFirstFillsTheStart(int context)
        {
            var w = new GloveWindow(context);
            float[] array = w.Frames;
            for (int k = 0; k < 3 * context + 2; ++k)
            {
                w.Push(Frame(k));
                AssertWindow(w, k);
            }
            Assert.AreSame(array, w.Frames);
        }

        [Test]
        public void ResetStartsANewSequence()
        {
            var w = new GloveWindow(3);
            for (int k = 0; k < 5; ++k) w.Push(Frame(k));
            w.Reset();
            w.Push(Frame(9));
            for (int s = 0; s < 3; ++s) Assert.AreEqual(9f, w.Frames[4 * s]);
        }

        [Test]
        public void RefusesBadSizes()
        {
            Assert.Throws<ArgumentOutOfRangeException>(() => new GloveWindow(0));
            Assert.Throws<ArgumentOutOfRangeException>(() => new GloveWindow(HandRetargetModel.MaxContext + 1));
            Assert.Throws<ArgumentException>(() => new GloveWindow(2).Push(new float[3]));
        }
    }
}
