// A console client built from apps/unity/Runtime's plain C# classes (no UnityEngine), run by
// mono_client_test.sh against a real handretarget-predict server.
//
//   client.exe check --port P --inputs IN.csv --expected EXP.csv --log OUT.csv
//       One connection, one request per row of IN.csv (raw inputs, NaN and out-of-range included);
//       every reply must equal EXP.csv's angles (handretarget-predict csv on IN.csv) bit for bit.
//       Writes OUT.csv with GloveCsvFormat: the received angles and EXP.csv's (sanitised) inputs.
//       With --v2 left|right: over protocol v2 (a hello with that side, no other option); the
//       connection must be v2, the replies the same, and each status byte must say which inputs
//       were clamped or not finite.
//   client.exe recording --file REC.csv --inputs IN.csv
//       GloveRecording (what RecordedGloveInput plays) reads a `serve --record` file: one row per
//       row of IN.csv, the inputs as sent (NaN and Infinity included), times non-decreasing.
//   client.exe fallback --expected EXP.csv
//       Against a v1-only server (a stand-in in this process that answers every 16 bytes with
//       EXP.csv's first row): a v2 GloveConnection must fall back to v1 and get that row.
//   client.exe loop --port P --expected EXP.csv
//       GloveClientLoop, started while no server listens: prints "RETRYING" once a connect has
//       failed, must connect once the server comes up, print "RESTART-NOW", then survive the server going away and reconnect to the restarted one.
//       Every reply must equal EXP.csv's first row.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;
using System.Net;
using System.Net.Sockets;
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
            if (args[0] == "fallback") return Fallback(opts["expected"]);
            if (args[0] == "recording") return Recording(opts["file"], opts["inputs"]);
            int port = int.Parse(opts["port"], CultureInfo.InvariantCulture);
            if (args[0] == "check")
                return Check(port, opts["inputs"], opts["expected"], opts["log"], opts.ContainsKey("v2") ? opts["v2"] : null);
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

    static int Check(int port, string inputsPath, string expectedPath, string logPath, string v2Side)
    {
        GloveHello hello = null;
        if (v2Side != null)
            hello = new GloveHello { Side = v2Side == "left" ? GloveHandSide.Left : GloveHandSide.Right };
        string[] h;
        string fingers = FingersOf(expectedPath);
        List<float[]> raw = ReadColumns(inputsPath, GloveCsvFormat.InputColumns, out h);
        List<float[]> want = ReadColumns(expectedPath, AngleNames(fingers), out h);
        List<float[]> clean = ReadColumns(expectedPath, GloveCsvFormat.InputColumns, out h);
        if (raw.Count != want.Count) throw new InvalidDataException("inputs and expected differ in rows");
        int n = GloveCsvFormat.AngleCount(fingers);
        var got = new float[n];
        var log = new StringBuilder(GloveCsvFormat.Header(fingers, true)).Append('\n');
        using (var c = new GloveConnection("localhost", port, n, 5000, hello))
        {
            c.Connect();
            int wantVersion = hello != null ? 2 : 1;
            if (c.ProtocolVersion != wantVersion)
            {
                Console.Error.WriteLine("connected with protocol " + c.ProtocolVersion + ", expected " + wantVersion);
                return 1;
            }
            if (hello != null && !c.ServerSummary.Contains(n + " angles"))
            {
                Console.Error.WriteLine("server summary without the angle count: " + c.ServerSummary);
                return 1;
            }
            for (int r = 0; r < raw.Count; ++r)
            {
                c.Request(raw[r], got);
                if (hello != null)
                {
                    byte status = 0;
                    foreach (float v in raw[r])
                    {
                        if (float.IsNaN(v) || float.IsInfinity(v)) status |= GloveProtocol.StatusNotFinite;
                        else if (v < 0 || v > 1) status |= GloveProtocol.StatusClamped;
                    }
                    if (c.LastStatus != status)
                    {
                        Console.Error.WriteLine("row " + r + ": status " + c.LastStatus + ", expected " + status);
                        return 1;
                    }
                }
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
        Console.WriteLine("check: " + raw.Count + " replies of " + n + " angles" + (hello != null ? " over protocol v2 (status bytes as expected)" : "") +
                          " equal handretarget-predict csv bit for bit; wrote " + logPath);
        return 0;
    }

    static int Recording(string file, string inputsPath)
    {
        string[] h;
        List<float[]> raw = ReadColumns(inputsPath, GloveCsvFormat.InputColumns, out h);
        GloveRecording rec = GloveRecording.Load(file);
        if (rec.RowCount != raw.Count) { Console.Error.WriteLine("recording: " + rec.RowCount + " rows, sent " + raw.Count); return 1; }
        var got = new float[4];
        for (int r = 0; r < raw.Count; ++r)
        {
            rec.GetInputs(r, got);
            int at;
            if (!SameBits(got, raw[r], 4, out at)) { Console.Error.WriteLine("recording: row " + r + " input " + at + " differs"); return 1; }
            if (r > 0 && rec.TimeOf(r) < rec.TimeOf(r - 1)) { Console.Error.WriteLine("recording: time goes back at row " + r); return 1; }
        }
        Console.WriteLine("recording: GloveRecording reads " + Path.GetFileName(file) + ": " + rec.RowCount + " rows, inputs as sent");
        return 0;
    }

    // A v1-only server in this process: every 16 bytes get the row's angles, as an old server's would.
    static int Fallback(string expectedPath)
    {
        string[] h;
        string fingers = FingersOf(expectedPath);
        int n = GloveCsvFormat.AngleCount(fingers);
        float[] want = ReadColumns(expectedPath, AngleNames(fingers), out h)[0];
        var listener = new TcpListener(IPAddress.Loopback, 0);
        listener.Start();
        int port = ((IPEndPoint)listener.LocalEndpoint).Port;
        var replyBytes = new byte[GloveProtocol.ReplyBytes(n)];
        Buffer.BlockCopy(want, 0, replyBytes, 0, replyBytes.Length);
        int connections = 0;
        var server = new Thread(() =>
        {
            try
            {
                while (true)
                {
                    Socket s = listener.AcceptSocket();
                    Interlocked.Increment(ref connections);
                    new Thread(() =>
                    {
                        var buf = new byte[16];
                        try
                        {
                            while (true)
                            {
                                int got = 0;
                                while (got < 16) { int k = s.Receive(buf, got, 16 - got, SocketFlags.None); if (k == 0) return; got += k; }
                                s.Send(replyBytes);
                            }
                        }
                        catch (Exception) { }
                        finally { s.Close(); }
                    }) { IsBackground = true }.Start();
                }
            }
            catch (Exception) { }
        }) { IsBackground = true };
        server.Start();
        var got2 = new float[n];
        using (var c = new GloveConnection("127.0.0.1", port, n, 5000, new GloveHello { Side = GloveHandSide.Left, Mirror = true }))
        {
            c.Connect();
            if (c.ProtocolVersion != 1) { Console.Error.WriteLine("fallback: protocol " + c.ProtocolVersion + ", expected 1"); return 1; }
            c.Request(new float[] { 0.1f, 0.2f, 0.3f, 0.4f }, got2);
            int at;
            if (!SameBits(got2, want, n, out at)) { Console.Error.WriteLine("fallback: wrong angle " + at); return 1; }
        }
        listener.Stop();
        Console.WriteLine("fallback: a v2 client against a v1-only server reconnected as v1 (" + connections + " connections) and got its replies");
        return connections == 2 ? 0 : 1;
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
