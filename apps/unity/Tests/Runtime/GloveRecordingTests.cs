// GloveRecording: the logger CSV read back for replay (RecordedGloveInput).
using System;
using NUnit.Framework;

namespace HandRetarget.Tests
{
    [TestFixture]
    public class GloveRecordingTests
    {
        const string Header = "TimeStamp, Joint1Tx,Joint1Ty,Joint1Tz,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction";

        [Test]
        public void ReadsInputsAndTimesFromTheFirstRow()
        {
            GloveRecording r = GloveRecording.Parse(Header + "\n10,1,2,3,0.1,0.2,0.3,0.4\n10.05,1,2,3,0.5,0.6,NaN,Infinity\n", "a.csv");
            Assert.AreEqual(2, r.RowCount);
            Assert.IsTrue(r.HasTimeStamps);
            Assert.AreEqual(0.0, r.TimeOf(0));
            Assert.AreEqual(0.05, r.TimeOf(1), 1e-12);
            var inputs = new float[4];
            r.GetInputs(0, inputs);
            Assert.AreEqual(new[] { 0.1f, 0.2f, 0.3f, 0.4f }, inputs);
            r.GetInputs(1, inputs);
            Assert.AreEqual(0.5f, inputs[0]);
            Assert.AreEqual(0.6f, inputs[1]);
            Assert.IsTrue(float.IsNaN(inputs[2]));
            Assert.IsTrue(float.IsPositiveInfinity(inputs[3]));
        }

        [Test]
        public void ColumnsMayComeInAnyOrderWithoutTimeStampsAndWithWindowsLineEnds()
        {
            string text = "\uFEFFThumbAbduction,MiddleClosure,IndexClosure,ThumbClosure\r\n4,3,2,1\r\n8,7,6,5\r\n\r\n";
            GloveRecording r = GloveRecording.Parse(text, "b.csv");
            Assert.AreEqual(2, r.RowCount);
            Assert.IsFalse(r.HasTimeStamps);
            Assert.AreEqual(GloveRecording.DefaultRowInterval, r.TimeOf(1), 1e-12);
            var inputs = new float[4];
            r.GetInputs(1, inputs);
            Assert.AreEqual(new[] { 5f, 6f, 7f, 8f }, inputs);
        }

        [Test]
        public void RowAtIsTheLastRowAtOrBeforeTheTime()
        {
            GloveRecording r = GloveRecording.Parse("TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n" +
                                                    "0,0,0,0,0\n0.1,1,1,1,1\n0.1,2,2,2,2\n0.3,3,3,3,3\n", "c.csv");
            Assert.AreEqual(0, r.RowAt(-1));
            Assert.AreEqual(0, r.RowAt(double.NaN));
            Assert.AreEqual(0, r.RowAt(0.0999));
            Assert.AreEqual(2, r.RowAt(0.1));   // equal stamps: the later row
            Assert.AreEqual(2, r.RowAt(0.2999));
            Assert.AreEqual(3, r.RowAt(0.3));
            Assert.AreEqual(3, r.RowAt(100));
            Assert.AreEqual(0.3, r.Duration, 1e-12);
        }

        [Test]
        public void ALoopedReplayHoldsTheLastRowOneIntervalThenStartsAgain()
        {
            GloveRecording r = GloveRecording.Parse("TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n" +
                                                    "5,0,0,0,0\n5.1,1,1,1,1\n5.2,2,2,2,2\n", "loop.csv");
            Assert.AreEqual(0.3, r.LoopPeriod, 1e-12);  // 0.2 s of rows + their 0.1 s spacing
            Assert.AreEqual(2, r.PlaybackRow(0.25, true));
            Assert.AreEqual(0, r.PlaybackRow(0.3001, true));
            Assert.AreEqual(1, r.PlaybackRow(0.3 + 0.15, true));
            Assert.AreEqual(2, r.PlaybackRow(0.3001, false));  // without loop: the last row stays
            Assert.AreEqual(0, r.PlaybackRow(-1, true));

            GloveRecording one = GloveRecording.Parse("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4\n", "one.csv");
            Assert.AreEqual(GloveRecording.DefaultRowInterval, one.LoopPeriod, 1e-12);
            Assert.AreEqual(0, one.PlaybackRow(7.77, true));
        }

        [TestCase("ThumbClosure,IndexClosure,MiddleClosure\n1,2,3\n", "r.csv: line 1: no 'ThumbAbduction' column")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction,ThumbClosure\n1,2,3,4,5\n", "r.csv: line 1: column 'ThumbClosure' appears twice (columns 1 and 5)")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4\n1,2,3\n", "r.csv: line 3: 3 cells, the header has 4")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4\n1,2,x,4\n", "r.csv: line 3: column 3 (MiddleClosure): 'x' is not a number")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4,5\n", "r.csv: line 2: 5 cells, the header has 4")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4.5e\n", "r.csv: line 2: column 4 (ThumbAbduction): '4.5e' is not a number")]
        [TestCase("TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,1,2,3,4\n0.5,1,2,3,4\n", "r.csv: line 3: column 1 (TimeStamp): 0.5 is earlier than the row before")]
        [TestCase("TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\nNaN,1,2,3,4\n", "r.csv: line 2: column 1 (TimeStamp): 'NaN' is not a finite time")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n\n", "r.csv: the file has a header but no rows")]
        [TestCase("\n\r\n", "r.csv: the file is empty (expected a header line)")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4\n\n1,2,3,4\n", "r.csv: line 3: 1 cells, the header has 4")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1;2;3;4\n", "r.csv: line 2: 1 cells, the header has 4")]
        [TestCase("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,\"4\"\n", "r.csv: line 2: column 4 (ThumbAbduction): '\"4\"' is not a number")]
        public void RefusesWithTheFileLineAndColumn(string text, string message)
        {
            var e = Assert.Throws<GloveRecordingException>(() => GloveRecording.Parse(text, "r.csv"));
            StringAssert.StartsWith(message, e.Message);
        }

        [Test]
        public void RowsOutOfRangeAndShortBuffersAreArgumentErrors()
        {
            GloveRecording r = GloveRecording.Parse("ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n1,2,3,4\n", "d.csv");
            Assert.Throws<ArgumentOutOfRangeException>(() => r.TimeOf(1));
            Assert.Throws<ArgumentOutOfRangeException>(() => r.GetInputs(-1, new float[4]));
            Assert.Throws<ArgumentException>(() => r.GetInputs(0, new float[3]));
        }
    }
}
