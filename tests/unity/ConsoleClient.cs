// A console client built from apps/unity/Runtime's plain C# classes (no UnityEngine), run by
// mono_client_test.sh against a real handretarget-predict server.
//
//   client.exe check --port P --inputs IN.csv --expected EXP.csv --log OUT.csv
//       One connection, one request per row of IN.csv (raw inputs, NaN and out-of-range included);
//       every reply must equal EXP.csv's angles (handretarget-predict csv on IN.csv) bit for bit.
//       Writes OUT.csv with GloveCsvFormat: the received angles and EXP.csv's (sanitised) inputs.
//   client.exe loop --port P --expected EXP.csv
//       GloveClientLoop, started while no server listens: prints "RETRYING" once a connect has
//       failed, must connect once the server comes up, print "RESTART-NOW", then survive the server going away and reconnect to the restarted one.
//       Every reply must equal EXP.csv's first row.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;
using System.Text;
using System.Threading;
using HandRetarget;

static class ConsoleClient
{
    static int Main(string[] args)
    {
        try
        {
            var opts = new Dictionary<string, string>();
            for (int i = 1; i + 1 < args.Length; i += 2) opts[args[i].TrimStart('-')] = args[i + 1];
            if (args.Length < 1) throw new ArgumentException("usage: client.exe check|loop --port P ...");
            int port = int.Parse(opts["port"], CultureInfo.InvariantCulture);
            if (args[0] == "check") return Check(port, opts["inputs"], opts["expected"], opts["log"]);
            if (args[0] == "loop") return Loop(port, opts["expected"]);
            throw new ArgumentException("unknown mode " + args[0]);
        }
        catch (Exception e)
        {
            Console.Error.WriteLine("client: " + e);
            return 1;
        }
    }

    // Rows of a CSV file as floats, columns picked by trimmed header name.
    static List<float[]> ReadColumns(string path, string[] names, out string[] header)
    {
        string[] lines = File.ReadAllLines(path);
        header = lines[0].Split(',');
        for (int c = 0; c < header.Length; ++c) header[c] = header[c].Trim();
        var idx = new int[names.Length];
        for (int k = 0; k < names.Length; ++k)
        {
            idx[k] = Array.IndexOf(header, names[k]);
            if (idx[k] < 0) throw new InvalidDataException(path + ": no column " + names[k]);
        }
        var rows = new List<float[]>();
        for (int l = 1; l < lines.Length; ++l)
        {
            if (lines[l].Trim().Length == 0) continue;
            string[] cells = lines[l].Split(',');
            var r = new float[names.Length];
            // Parsed as double, then rounded to float: the files hold floats printed exactly.
            for (int k = 0; k < names.Length; ++k)
                r[k] = (float)double.Parse(cells[idx[k]].Trim(), NumberStyles.Float, CultureInfo.InvariantCulture);
            rows.Add(r);
        }
        return rows;
    }

    static string[] AngleNames(string fingers)
    {
        var names = new string[GloveCsvFormat.AngleCount(fingers)];
        for (int i = 0; i < names.Length; ++i) names[i] = GloveCsvFormat.AngleColumn(fingers, i);
        return names;
    }

    // The layout's finger letters, from the expected file's header (e.g. "TIMRP").
    static string FingersOf(string path)
    {
        string header = File.ReadAllLines(path)[0];
        var sb = new StringBuilder();
        foreach (char f in GloveCsvFormat.AllFingers)
            if (header.Contains("Joint1" + f + "x")) sb.Append(f);
        return sb.ToString();
    }

    static bool SameBits(float[] a, float[] b, int n, out int at)
    {
        for (at = 0; at < n; ++at)
            if (BitConverter.ToInt32(BitConverter.GetBytes(a[at]), 0) != BitConverter.ToInt32(BitConverter.GetBytes(b[at]), 0))
                return false;
        return true;
    }

    static int Check(int port, string inputsPath, string expectedPath, string logPath)
    {
        string[] h;
        string fingers = FingersOf(expectedPath);
        List<float[]> raw = ReadColumns(inputsPath, GloveCsvFormat.InputColumns, out h);
        List<float[]> want = ReadColumns(expectedPath, AngleNames(fingers), out h);
        List<float[]> clean = ReadColumns(expectedPath, GloveCsvFormat.InputColumns, out h);
        if (raw.Count != want.Count) throw new InvalidDataException("inputs and expected differ in rows");
        int n = GloveCsvFormat.AngleCount(fingers);
        var got = new float[n];
        var log = new StringBuilder(GloveCsvFormat.Header(fingers, true)).Append('\n');
        using (var c = new GloveConnection("localhost", port, n, 5000))
        {
            c.Connect();
            for (int r = 0; r < raw.Count; ++r)
            {
                c.Request(raw[r], got);
                int at;
                if (!SameBits(got, want[r], n, out at))
                {
                    Console.Error.WriteLine("row " + r + " angle " + at + ": got " + got[at].ToString("R", CultureInfo.InvariantCulture) +
                                            ", expected " + want[r][at].ToString("R", CultureInfo.InvariantCulture));
                    return 1;
                }
                GloveCsvFormat.AppendRow(log, true, 0.05 * r, got, n, clean[r]);
                log.Append('\n');
            }
        }
        File.WriteAllText(logPath, log.ToString(), new UTF8Encoding(false));
        Console.WriteLine("check: " + raw.Count + " replies of " + n + " angles equal handretarget-predict csv bit for bit; wrote " + logPath);
        return 0;
    }

    static bool WaitFor(Func<bool> cond, int ms)
    {
        var deadline = DateTime.UtcNow.AddMilliseconds(ms);
        while (!cond())
        {
            if (DateTime.UtcNow > deadline) return false;
            Thread.Sleep(10);
        }
        return true;
    }

    static int Loop(int port, string expectedPath)
    {
        string[] h;
        string fingers = FingersOf(expectedPath);
        int n = GloveCsvFormat.AngleCount(fingers);
        float[] want = ReadColumns(expectedPath, AngleNames(fingers), out h)[0];
        float[] input = ReadColumns(expectedPath, GloveCsvFormat.InputColumns, out h)[0];
        var loop = new GloveClientLoop(n) { Host = "127.0.0.1", Port = port, BackoffInitialMs = 50, BackoffMaxMs = 400,
                                            RequestIntervalMs = 1 };
        loop.SetInputs(input[0], input[1], input[2], input[3]);
        var thread = new Thread(() => loop.Run(0)) { IsBackground = true };
        thread.Start();
        var got = new float[n];
        int at;
        // The script starts the server only after this line, so the loop must have retried.
        if (!WaitFor(() => loop.Status.StartsWith("cannot connect"), 30000))
        {
            Console.Error.WriteLine("loop: no failed connect while the server is down: " + loop.Status);
            return 1;
        }
        Console.WriteLine("RETRYING (" + loop.Status + ")");
        Console.Out.Flush();
        if (!WaitFor(() => loop.TryGetLatest(got) > 0, 30000)) { Console.Error.WriteLine("loop: never connected: " + loop.Status); return 1; }
        if (!SameBits(got, want, n, out at)) { Console.Error.WriteLine("loop: wrong angle " + at); return 1; }
        Console.WriteLine("RESTART-NOW");
        Console.Out.Flush();
        if (!WaitFor(() => loop.Connects >= 2, 30000)) { Console.Error.WriteLine("loop: did not reconnect: " + loop.Status); return 1; }
        long seen = loop.Published;
        if (!WaitFor(() => loop.TryGetLatest(got) > seen, 10000)) { Console.Error.WriteLine("loop: no replies after reconnecting"); return 1; }
        if (!SameBits(got, want, n, out at)) { Console.Error.WriteLine("loop: wrong angle " + at + " after reconnecting"); return 1; }
        loop.Stop();
        if (!thread.Join(5000)) { Console.Error.WriteLine("loop: Stop() did not end Run()"); return 1; }
        Console.WriteLine("loop: connected after retries, reconnected after the server restarted, " + loop.Published +
                          " replies, all equal to handretarget-predict csv; status " + loop.Status);
        return 0;
    }
}
