// HandRetargetRig (apps/unity/Runtime/HandRetargetRig.cs) against `handretarget-predict retarget`:
// the same rig file and angle rows must give the same POSES.csv, every joint of every row.
// usage: mono RigParity.exe [--time] RIG.json ANGLES.csv POSES.csv [RIG.json ANGLES.csv POSES.csv ...]
// Prints, per triple, the largest position difference (rig units) and rotation difference (degrees,
// geodesic, root-relative or local, as POSES.csv has); exit 1 if any is over 1e-4. --time also
// prints the cost of Apply on the last row of the first 8 triples (one per shipped rig and side).
using System;
using System.Diagnostics;
using System.Globalization;
using System.IO;
using HandRetarget;

static class RigParity
{
    static double Geodesic(double[] a, int i, double[] b, int k)
    {
        double d = Math.Abs(a[i] * b[k] + a[i + 1] * b[k + 1] + a[i + 2] * b[k + 2] + a[i + 3] * b[k + 3]);
        return 2.0 * Math.Acos(Math.Min(1.0, d)) * 180.0 / Math.PI;
    }

    static int Main(string[] args)
    {
        bool time = args.Length > 0 && args[0] == "--time";
        int failed = 0, passed = 0;
        for (int i = time ? 1 : 0; i + 2 < args.Length; i += 3)
        {
            if (Check(args[i], args[i + 1], args[i + 2], time && passed + failed < 8)) passed++; else failed++;
        }
        Console.WriteLine(passed + " passed, " + failed + " failed");
        return failed == 0 ? 0 : 1;
    }

    static bool Check(string rigPath, string anglesPath, string posesPath, bool time)
    {
        string[] lines = File.ReadAllLines(anglesPath);
        string[] head = lines[0].Split(',');
        for (int i = 0; i < head.Length; ++i) head[i] = head[i].Trim();
        string letters = "";
        foreach (char f in "TIMRP")
            if (Array.IndexOf(head, "Joint1" + f + "x") >= 0) letters += f;
        var cols = new int[9 * letters.Length];
        for (int fi = 0; fi < letters.Length; ++fi)
            for (int k = 0; k < 3; ++k)
                for (int a = 0; a < 3; ++a)
                    cols[9 * fi + 3 * k + a] = Array.IndexOf(head, "Joint" + (k + 1) + letters[fi] + "xyz"[a]);
        HandRetargetRig rig = HandRetargetRig.Load(File.ReadAllText(rigPath), rigPath, letters);
        HandRetargetRigPoses poses = rig.MakePoses();
        string[] expected = File.ReadAllLines(posesPath);
        bool local = expected[0].Split(',').Length == 1 + 4 * rig.Joints;
        int rows = lines.Length - 1;
        if (expected.Length != rows + 1) { Console.WriteLine("FAIL row count " + (expected.Length - 1) + " vs " + rows); return false; }
        var angles = new double[cols.Length];
        double worstPos = 0.0, worstRot = 0.0;
        var want = new double[7];
        for (int r = 0; r < rows; ++r)
        {
            string[] cells = lines[r + 1].Split(',');
            for (int c = 0; c < cols.Length; ++c) angles[c] = double.Parse(cells[cols[c]], CultureInfo.InvariantCulture);
            rig.Apply(angles, poses);
            string[] e = expected[r + 1].Split(',');
            for (int j = 0; j < rig.Joints; ++j)
            {
                if (local)
                {
                    for (int a = 0; a < 4; ++a) want[a] = double.Parse(e[1 + 4 * j + a], CultureInfo.InvariantCulture);
                    worstRot = Math.Max(worstRot, Geodesic(poses.Local, 4 * j, want, 0));
                }
                else
                {
                    for (int a = 0; a < 7; ++a) want[a] = double.Parse(e[1 + 7 * j + a], CultureInfo.InvariantCulture);
                    for (int a = 0; a < 3; ++a) worstPos = Math.Max(worstPos, Math.Abs(poses.Position[3 * j + a] - want[a]));
                    worstRot = Math.Max(worstRot, Geodesic(poses.Rotation, 4 * j, want, 3));
                }
            }
        }
        bool ok = worstPos <= 1e-4 && worstRot <= 1e-4;
        Console.WriteLine((ok ? "ok " : "FAIL ") + rig.Name + (local ? " local" : "") + ": " + rows + " rows, " +
                          rig.Joints + " joints; largest position difference " + worstPos.ToString("G3", CultureInfo.InvariantCulture) +
                          ", rotation " + worstRot.ToString("G3", CultureInfo.InvariantCulture) + " deg");
        if (time)
        {
            const int n = 100000;
            for (int i = 0; i < 1000; ++i) rig.Apply(angles, poses);
            var sw = Stopwatch.StartNew();
            for (int i = 0; i < n; ++i) rig.Apply(angles, poses);
            sw.Stop();
            Console.WriteLine("time " + rig.Name + ": " + (sw.Elapsed.TotalMilliseconds * 1000.0 / n).ToString("F2", CultureInfo.InvariantCulture) + " us per Apply");
        }
        return ok;
    }
}
