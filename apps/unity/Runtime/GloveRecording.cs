// A glove recording read back for replay: the four inputs (and the TimeStamp, when the file has
// one) of every row of a CSV in the schema GloveCsvFormat writes and handretarget-train reads.
// The angle columns are not needed to replay and are skipped. No UnityEngine dependency, so the
// Unity sample's RecordedGloveInput and the Mono tests share it.
//
// Strict, like the trainer's reader: a missing input column, a row with another number of cells
// or a cell that is not a number is a GloveRecordingException naming the file, the line and the
// column. Numbers are InvariantCulture ('.' decimal point); NaN and Infinity are kept (the model's
// input policy handles them, as the server's does). Windows (CRLF) and Unix line ends; a UTF-8
// byte order mark and empty lines at the end are ignored.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;

namespace HandRetarget
{
    public sealed class GloveRecordingException : Exception
    {
        public GloveRecordingException(string message) : base(message) { }
    }

    public sealed class GloveRecording
    {
        // Rows without a TimeStamp column are this far apart (the logger's 20 Hz).
        public const double DefaultRowInterval = 0.05;

        readonly double[] times;   // seconds from the first row, non-decreasing
        readonly float[] inputs;   // 4 per row: ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction

        GloveRecording(double[] times, float[] inputs, bool hadTimeStamps)
        {
            this.times = times;
            this.inputs = inputs;
            HasTimeStamps = hadTimeStamps;
        }

        public int RowCount { get { return times.Length; } }
        public bool HasTimeStamps { get; private set; }
        // Seconds from the first row to the last.
        public double Duration { get { return times.Length == 0 ? 0 : times[times.Length - 1]; } }

        public double TimeOf(int row) { return times[CheckRow(row)]; }

        // Copies row's four inputs into inputs[0..3].
        public void GetInputs(int row, float[] destination)
        {
            CheckRow(row);
            if (destination == null || destination.Length < 4) throw new ArgumentException("destination must hold 4 inputs");
            Array.Copy(inputs, 4 * row, destination, 0, 4);
        }

        // The last row recorded at or before t seconds from the first row (0 before it, the last
        // row after the end): what a glove would have reported at that moment.
        public int RowAt(double t)
        {
            if (times.Length == 0) throw new InvalidOperationException("the recording has no rows");
            int lo = 0, hi = times.Length - 1;
            if (!(t >= times[0])) return 0;  // also NaN
            while (lo < hi)
            {
                int mid = lo + (hi - lo + 1) / 2;
                if (times[mid] <= t) lo = mid; else hi = mid - 1;
            }
            return lo;
        }

        // One turn of a looped replay: the recording plus one row interval (the mean spacing of
        // its rows; DefaultRowInterval for a single row), so the last row is held about as long
        // as the others before the first comes back.
        public double LoopPeriod
        {
            get { return Duration + (times.Length > 1 ? Duration / (times.Length - 1) : DefaultRowInterval); }
        }

        // The row a replay shows t seconds after it started: RowAt(t), or with loop the row of
        // the recording repeated every LoopPeriod.
        public int PlaybackRow(double t, bool loop)
        {
            double period = LoopPeriod;
            if (loop && period > 0 && t >= 0) t %= period;
            return RowAt(t);
        }

        public static GloveRecording Load(string path)
        {
            return Parse(File.ReadAllText(path), Path.GetFileName(path));
        }

        // name appears in error messages.
        public static GloveRecording Parse(string text, string name)
        {
            if (text == null) throw new ArgumentNullException("text");
            if (text.Length > 0 && text[0] == '\uFEFF') text = text.Substring(1);
            string[] lines = text.Split('\n');
            int last = lines.Length - 1;
            while (last >= 0 && lines[last].TrimEnd('\r').Trim().Length == 0) --last;
            if (last < 0) throw new GloveRecordingException(name + ": the file is empty (expected a header line)");

            string[] header = SplitCells(lines[0]);
            int timeColumn = -1;
            var inputColumns = new int[4];
            for (int k = 0; k < 4; ++k) inputColumns[k] = -1;
            for (int c = 0; c < header.Length; ++c)
            {
                string h = header[c].Trim();
                if (h == "TimeStamp") timeColumn = c;
                int k = Array.IndexOf(GloveCsvFormat.InputColumns, h);
                if (k < 0) continue;
                if (inputColumns[k] >= 0)
                    throw new GloveRecordingException(name + ": line 1: column '" + h + "' appears twice (columns " + (inputColumns[k] + 1) + " and " + (c + 1) + ")");
                inputColumns[k] = c;
            }
            for (int k = 0; k < 4; ++k)
                if (inputColumns[k] < 0)
                    throw new GloveRecordingException(name + ": line 1: no '" + GloveCsvFormat.InputColumns[k] + "' column (a recording needs " +
                                                      string.Join(", ", GloveCsvFormat.InputColumns) + ")");

            var timeList = new List<double>(last);
            var inputList = new List<float>(4 * last);
            double first = 0;
            for (int i = 1; i <= last; ++i)
            {
                int lineNumber = i + 1;
                string[] cells = SplitCells(lines[i]);
                if (cells.Length != header.Length)
                    throw new GloveRecordingException(name + ": line " + lineNumber + ": " + cells.Length + " cells, the header has " + header.Length);
                double t = (timeList.Count) * DefaultRowInterval;
                if (timeColumn >= 0)
                {
                    double stamp = Number(cells[timeColumn], name, lineNumber, timeColumn, "TimeStamp");
                    if (double.IsNaN(stamp) || double.IsInfinity(stamp))
                        throw new GloveRecordingException(name + ": line " + lineNumber + ": column " + (timeColumn + 1) + " (TimeStamp): '" + cells[timeColumn].Trim() + "' is not a finite time");
                    if (timeList.Count == 0) first = stamp;
                    t = stamp - first;
                    if (timeList.Count > 0 && t < timeList[timeList.Count - 1])
                        throw new GloveRecordingException(name + ": line " + lineNumber + ": column " + (timeColumn + 1) + " (TimeStamp): " +
                                                          cells[timeColumn].Trim() + " is earlier than the row before");
                }
                timeList.Add(t);
                for (int k = 0; k < 4; ++k)
                    inputList.Add((float)Number(cells[inputColumns[k]], name, lineNumber, inputColumns[k], GloveCsvFormat.InputColumns[k]));
            }
            if (timeList.Count == 0) throw new GloveRecordingException(name + ": the file has a header but no rows");
            return new GloveRecording(timeList.ToArray(), inputList.ToArray(), timeColumn >= 0);
        }

        static string[] SplitCells(string line) { return line.TrimEnd('\r').Split(','); }

        static double Number(string cell, string name, int line, int column, string columnName)
        {
            double v;
            string s = cell.Trim();
            if (!double.TryParse(s, NumberStyles.Float, CultureInfo.InvariantCulture, out v))
                throw new GloveRecordingException(name + ": line " + line + ": column " + (column + 1) + " (" + columnName + "): '" + s + "' is not a number");
            return v;
        }

        int CheckRow(int row)
        {
            if (row < 0 || row >= times.Length)
                throw new ArgumentOutOfRangeException("row", row, "the recording has rows 0.." + (times.Length - 1));
            return row;
        }
    }
}
