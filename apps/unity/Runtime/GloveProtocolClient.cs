// The handretarget glove protocol for C# clients, with no UnityEngine dependency, so that it can be
// compiled and tested outside Unity (tests/unity builds it with Mono's mcs).
//
// Wire format (docs/wire-protocol.md): a request is 16 bytes, four little-endian IEEE-754 float32
// in the order ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction; the reply is n_angles
// little-endian float32 joint angles in degrees (45 floats = 180 bytes for 5 fingers, 27 = 108 for
// 3), joints thumb, index, middle, ring, pinky x 01, 02, 03, axes x, y, z, relative to the palm.
// There is no header: the client writes a request and blocks until it has read the whole reply.
//
// GloveProtocol: encode/decode without allocation. GloveConnection: one blocking TCP connection.
// Backoff: reconnect delays. GloveClientLoop: the background-thread loop (connect, request,
// publish the newest angles, reconnect with back-off) that HandRetargetClient runs.
using System;
using System.IO;
using System.Net;
using System.Net.Sockets;
using System.Threading;

namespace HandRetarget
{
    public static class GloveProtocol
    {
        public const int RequestBytes = 16;
        public const int InputCount = 4;
        public const int BytesPerFloat = 4;

        public static int ReplyBytes(int angleCount) { return angleCount * BytesPerFloat; }

        // inputs[0..3] -> dst[offset .. offset + 16), little-endian whatever the host's byte order.
        public static void EncodeRequest(float[] inputs, byte[] dst, int offset)
        {
            if (inputs == null || inputs.Length < InputCount) throw new ArgumentException("inputs needs 4 floats");
            if (dst == null || dst.Length - offset < RequestBytes) throw new ArgumentException("dst needs 16 bytes");
            Buffer.BlockCopy(inputs, 0, dst, offset, RequestBytes);
            if (!BitConverter.IsLittleEndian) SwapWords(dst, offset, InputCount);
        }

        // src[offset ..] holds count little-endian floats -> dst[0 .. count).
        public static void DecodeFloats(byte[] src, int offset, float[] dst, int count)
        {
            if (dst == null || dst.Length < count) throw new ArgumentException("dst is too short");
            if (src == null || src.Length - offset < count * BytesPerFloat) throw new ArgumentException("src is too short");
            if (!BitConverter.IsLittleEndian) SwapWords(src, offset, count);
            Buffer.BlockCopy(src, offset, dst, 0, count * BytesPerFloat);
            if (!BitConverter.IsLittleEndian) SwapWords(src, offset, count);  // leave src as received
        }

        static void SwapWords(byte[] b, int offset, int words)
        {
            for (int w = 0; w < words; ++w)
            {
                int i = offset + 4 * w;
                byte t = b[i]; b[i] = b[i + 3]; b[i + 3] = t;
                t = b[i + 1]; b[i + 1] = b[i + 2]; b[i + 2] = t;
            }
        }
    }

    // Exponential reconnect delay: initial, x2 each failure, capped; Reset() after a success.
    public sealed class Backoff
    {
        readonly int initialMs;
        readonly int maxMs;
        int nextMs;

        public Backoff(int initialMs, int maxMs)
        {
            if (initialMs < 1 || maxMs < initialMs) throw new ArgumentException("need 1 <= initialMs <= maxMs");
            this.initialMs = initialMs;
            this.maxMs = maxMs;
            nextMs = initialMs;
        }

        public int NextDelayMs()
        {
            int d = nextMs;
            nextMs = Math.Min(maxMs, nextMs * 2);
            return d;
        }

        public void Reset() { nextMs = initialMs; }
    }

    // One blocking TCP connection to handretarget-predict serve. Not thread-safe: one thread uses it.
    // Buffers are allocated once, so Request() allocates nothing.
    public sealed class GloveConnection : IDisposable
    {
        readonly string host;
        readonly int port;
        readonly int angleCount;
        readonly int timeoutMs;
        readonly byte[] request = new byte[GloveProtocol.RequestBytes];
        readonly byte[] reply;
        Socket socket;

        // timeoutMs bounds connect, each send and each receive: a server that stops answering is
        // detected and the caller can reconnect.
        public GloveConnection(string host, int port, int angleCount, int timeoutMs)
        {
            if (angleCount < 1) throw new ArgumentException("angleCount must be positive");
            if (port < 1 || port > 65535) throw new ArgumentException("port must be in 1..65535");
            this.host = host;
            this.port = port;
            this.angleCount = angleCount;
            this.timeoutMs = timeoutMs;
            reply = new byte[GloveProtocol.ReplyBytes(angleCount)];
        }

        public int AngleCount { get { return angleCount; } }
        public bool IsConnected { get { return socket != null; } }

        // Throws SocketException or TimeoutException when the server is not there.
        public void Connect()
        {
            Close();
            IPAddress address = Resolve(host);
            var s = new Socket(address.AddressFamily, SocketType.Stream, ProtocolType.Tcp);
            try
            {
                s.NoDelay = true;  // 16-byte requests: Nagle would hold each one back for an ACK
                s.SendTimeout = timeoutMs;
                s.ReceiveTimeout = timeoutMs;
                IAsyncResult r = s.BeginConnect(new IPEndPoint(address, port), null, null);
                if (!r.AsyncWaitHandle.WaitOne(timeoutMs))
                    throw new TimeoutException("connect to " + host + ":" + port + " timed out");
                s.EndConnect(r);
            }
            catch
            {
                s.Close();
                throw;
            }
            socket = s;
        }

        // Sends inputs[0..3], reads the whole reply into anglesOut[0 .. AngleCount). On any failure
        // (reset, server closed, timeout) the connection is closed and the exception propagates.
        public void Request(float[] inputs, float[] anglesOut)
        {
            Socket s = socket;  // Close() from another thread (GloveClientLoop.Stop) may clear the field
            if (s == null) throw new InvalidOperationException("not connected");
            try
            {
                GloveProtocol.EncodeRequest(inputs, request, 0);
                int sent = 0;
                while (sent < request.Length) sent += s.Send(request, sent, request.Length - sent, SocketFlags.None);
                int got = 0;
                while (got < reply.Length)
                {
                    int n = s.Receive(reply, got, reply.Length - got, SocketFlags.None);
                    if (n == 0) throw new IOException("the server closed the connection");
                    got += n;
                }
                GloveProtocol.DecodeFloats(reply, 0, anglesOut, angleCount);
            }
            catch
            {
                Close();
                throw;
            }
        }

        public void Close()
        {
            Socket s = socket;
            socket = null;
            if (s == null) return;
            try { s.Shutdown(SocketShutdown.Both); } catch (SocketException) { } catch (ObjectDisposedException) { }
            s.Close();
        }

        public void Dispose() { Close(); }

        // "localhost" may resolve to ::1 first while the server listens on 127.0.0.1: prefer IPv4.
        static IPAddress Resolve(string host)
        {
            IPAddress a;
            if (IPAddress.TryParse(host, out a)) return a;
            IPAddress[] all = Dns.GetHostAddresses(host);
            foreach (IPAddress x in all) if (x.AddressFamily == AddressFamily.InterNetwork) return x;
            if (all.Length > 0) return all[0];
            throw new SocketException((int)SocketError.HostNotFound);
        }
    }

    // The client loop, meant for a background thread: Run() connects, then repeatedly takes the
    // newest inputs (SetInputs, from any thread), sends them and publishes the reply, which any
    // thread can copy with TryGetLatest. When the server is down or goes away it reconnects after
    // a back-off delay (250 ms doubling to 5 s by default). Stop() ends Run() promptly, also while
    // it waits in a back-off or a blocking receive.
    public sealed class GloveClientLoop
    {
        public string Host = "127.0.0.1";
        public int Port = 65432;
        public int TimeoutMs = 2000;
        public int BackoffInitialMs = 250;
        public int BackoffMaxMs = 5000;
        // 0: back-to-back requests, as the published client; otherwise the least time between them.
        public int RequestIntervalMs = 0;

        readonly int angleCount;
        readonly object gate = new object();
        readonly float[] sharedInputs = new float[GloveProtocol.InputCount];
        readonly float[] sharedAngles;
        readonly ManualResetEvent stop = new ManualResetEvent(false);
        bool haveInputs;
        long published;       // replies published so far
        long connects;        // successful connects so far
        string status = "not started";
        GloveConnection connection;

        public GloveClientLoop(int angleCount)
        {
            if (angleCount < 1) throw new ArgumentException("angleCount must be positive");
            this.angleCount = angleCount;
            sharedAngles = new float[angleCount];
        }

        public int AngleCount { get { return angleCount; } }
        public long Published { get { lock (gate) return published; } }
        public long Connects { get { lock (gate) return connects; } }
        public string Status { get { lock (gate) return status; } }

        // The newest glove inputs; until the first call Run() sends nothing.
        public void SetInputs(float thumbClosure, float indexClosure, float middleClosure, float thumbAbduction)
        {
            lock (gate)
            {
                sharedInputs[0] = thumbClosure;
                sharedInputs[1] = indexClosure;
                sharedInputs[2] = middleClosure;
                sharedInputs[3] = thumbAbduction;
                haveInputs = true;
            }
        }

        // Copies the newest angles into dst and returns how many replies have been published (0:
        // none yet, dst untouched). Compare with the previous count to see whether they are new.
        public long TryGetLatest(float[] dst)
        {
            lock (gate)
            {
                if (published > 0) Array.Copy(sharedAngles, dst, angleCount);
                return published;
            }
        }

        public void Stop()
        {
            stop.Set();
            GloveConnection c;
            lock (gate) c = connection;
            // Closing from another thread makes a blocked Receive return at once with an error.
            if (c != null) { try { c.Close(); } catch (Exception) { } }
        }

        // Runs until Stop() or until maxRequests replies have been published (0: no limit).
        public void Run(long maxRequests)
        {
            var backoff = new Backoff(BackoffInitialMs, BackoffMaxMs);
            var inputs = new float[GloveProtocol.InputCount];
            var angles = new float[angleCount];
            var conn = new GloveConnection(Host, Port, angleCount, TimeoutMs);
            lock (gate) connection = conn;
            long done = 0;
            try
            {
                while (!stop.WaitOne(0) && (maxRequests == 0 || done < maxRequests))
                {
                    if (!conn.IsConnected)
                    {
                        try
                        {
                            conn.Connect();
                            backoff.Reset();
                            lock (gate) { ++connects; status = "connected to " + Host + ":" + Port; }
                        }
                        catch (Exception e)
                        {
                            int wait = backoff.NextDelayMs();
                            SetStatus("cannot connect to " + Host + ":" + Port + " (" + e.Message + "); retry in " + wait + " ms");
                            stop.WaitOne(wait);
                            continue;
                        }
                    }
                    bool ready;
                    lock (gate)
                    {
                        ready = haveInputs;
                        Array.Copy(sharedInputs, inputs, GloveProtocol.InputCount);
                    }
                    if (!ready)
                    {
                        stop.WaitOne(5);
                        continue;
                    }
                    try
                    {
                        conn.Request(inputs, angles);
                    }
                    catch (Exception e)
                    {
                        if (stop.WaitOne(0)) break;
                        int wait = backoff.NextDelayMs();
                        SetStatus("connection lost (" + e.Message + "); reconnecting in " + wait + " ms");
                        stop.WaitOne(wait);
                        continue;
                    }
                    lock (gate)
                    {
                        Array.Copy(angles, sharedAngles, angleCount);
                        ++published;
                    }
                    ++done;
                    if (RequestIntervalMs > 0) stop.WaitOne(RequestIntervalMs);
                }
            }
            finally
            {
                conn.Close();
                lock (gate) { connection = null; status = "stopped"; }
            }
        }

        void SetStatus(string s) { lock (gate) status = s; }
    }
}
