// The CSV schema handretarget-train reads, as the published 5-finger Unity logger writes it, with
// no UnityEngine dependency (HandDataLogger uses it; tests/unity checks the trainer reads its files).
//
//   TimeStamp, Joint1Tx,Joint1Ty,Joint1Tz,Joint2Tx,...,Joint3Pz,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction
//
// One space after the first comma only, as the published logger; the trainer trims names anyway.
// Angles: degrees relative to the palm, wrapped into (-180, 180], finger-major (thumb, index,
// middle, ring, pinky; joints 1..3; axes x, y, z). Numbers use InvariantCulture ('.' decimal point
// whatever the PC's language) and "R" round-trip formatting, so nothing is lost between Unity's
// floats and the trainer.
using System;
using System.Globalization;
using System.Text;

namespace HandRetarget
{
    public static class GloveCsvFormat
    {
        public const string AllFingers = "TIMRP";
        public static readonly string[] InputColumns = { "ThumbClosure", "IndexClosure", "MiddleClosure", "ThumbAbduction" };

        // fingers: a subsequence of "TIMRP" in that order (e.g. "TIM" or "TIMRP").
        public static int AngleCount(string fingers) { return CheckFingers(fingers).Length * 9; }

        // "Joint2Iy" for angle index i of the layout.
        public static string AngleColumn(string fingers, int i)
        {
            CheckFingers(fingers);
            int finger = i / 9, joint = (i % 9) / 3, axis = i % 3;
            return "Joint" + (joint + 1) + fingers[finger] + "xyz"[axis];
        }

        public static string Header(string fingers, bool withTimeStamp)
        {
            var sb = new StringBuilder();
            if (withTimeStamp) sb.Append("TimeStamp, ");
            int n = AngleCount(fingers);
            for (int i = 0; i < n; ++i) sb.Append(AngleColumn(fingers, i)).Append(',');
            sb.Append(string.Join(",", InputColumns));
            return sb.ToString();
        }

        // Unity's eulerAngles are in [0, 360): 350 -> -10, 180 stays 180, -180 -> 180.
        public static float WrapDegrees(float deg)
        {
            if (float.IsNaN(deg) || float.IsInfinity(deg)) return deg;
            double d = Math.IEEERemainder(deg, 360.0);  // [-180, 180]
            if (d <= -180.0) d += 360.0;
            float f = (float)d;
            return f <= -180.0f ? 180.0f : f;
        }

        // Appends one data row (no line end). angles are wrapped here; inputs are written as given.
        public static void AppendRow(StringBuilder sb, bool withTimeStamp, double timeStamp, float[] angles, int angleCount,
                                     float[] inputs)
        {
            if (angles.Length < angleCount || inputs.Length < 4) throw new ArgumentException("row is too short");
            if (withTimeStamp) sb.Append(timeStamp.ToString("R", CultureInfo.InvariantCulture)).Append(',');
            for (int i = 0; i < angleCount; ++i)
                sb.Append(WrapDegrees(angles[i]).ToString("R", CultureInfo.InvariantCulture)).Append(',');
            for (int k = 0; k < 4; ++k)
            {
                sb.Append(inputs[k].ToString("R", CultureInfo.InvariantCulture));
                if (k < 3) sb.Append(',');
            }
        }

        static string CheckFingers(string fingers)
        {
            if (string.IsNullOrEmpty(fingers)) throw new ArgumentException("fingers must be a subsequence of TIMRP");
            int at = 0;
            foreach (char c in fingers)
            {
                int k = AllFingers.IndexOf(c, at);
                if (k < 0) throw new ArgumentException("fingers '" + fingers + "' must be a subsequence of TIMRP, in that order");
                at = k + 1;
            }
            return fingers;
        }
    }
}
