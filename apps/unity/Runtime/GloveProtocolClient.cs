// The handretarget glove protocol for C# clients, with no UnityEngine dependency, so that it can be
// compiled and tested outside Unity (tests/unity builds it with Mono's mcs).
//
// Wire format (docs/wire-protocol.md): a request is 16 bytes, four little-endian IEEE-754 float32
// in the order ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction; the reply is n_angles
// little-endian float32 joint angles in degrees (45 floats = 180 bytes for 5 fingers, 27 = 108 for
// 3), joints thumb, index, middle, ring, pinky x 01, 02, 03, axes x, y, z, relative to the palm.
// There is no header: the client writes a request and blocks until it has read the whole reply.
//
// Protocol v2 (docs/wire-protocol.md, "Protocol v2"): with a GloveHello the connection begins with
// a 32-byte hello (hand side, mirroring, smoothing); the server answers with its own hello, and
// every reply then has a status byte and 3 zero bytes before the angles. A server that speaks
// only v1 answers the hello with poses instead: the connection then reconnects and speaks v1.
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

        // Protocol v2.
        public const int HelloBytes = 32;
        public const int ServerHelloFixedBytes = 36;
        public const int ReplyHeaderBytes = 4;
        public const ushort Version = 2;
        public static readonly byte[] HelloMagic = { 0x48, 0x52, 0xFF, 0xFF, 0x67, 0x6C, 0x6F, 0x76 };   // "HR" FF FF "glov"
        public static readonly byte[] ServerMagic = { 0x48, 0x52, 0xFF, 0xFF, 0x73, 0x65, 0x72, 0x76 };  // "HR" FF FF "serv"
        // Bits of a v2 reply's status byte.
        public const byte StatusClamped = 1, StatusNotFinite = 2, StatusUnfinished = 4, StatusReplyHeld = 8;

        public static int V2ReplyBytes(int angleCount) { return ReplyHeaderBytes + ReplyBytes(angleCount); }

        // hello -> dst[0 .. 32): the v2 hello's bytes, little-endian.
        public static void EncodeHello(GloveHello hello, byte[] dst)
        {
            if (dst == null || dst.Length < HelloBytes) throw new ArgumentException("dst needs 32 bytes");
            Array.Clear(dst, 0, HelloBytes);
            Array.Copy(HelloMagic, dst, HelloMagic.Length);
            PutLE(dst, 8, Version, 2);
            PutLE(dst, 10, (ulong)hello.Flags, 2);
            dst[12] = (byte)hello.Side;
            dst[13] = 0;  // rig: plain angles
            double minCutoff = hello.Smooth ? hello.MinCutoffHz : 0.0, beta = hello.Smooth ? hello.Beta : 0.0;
            PutLE(dst, 16, (ulong)BitConverter.DoubleToInt64Bits(minCutoff), 8);
            PutLE(dst, 24, (ulong)BitConverter.DoubleToInt64Bits(beta), 8);
        }

        public static bool IsServerMessage(byte[] b, int offset)
        {
            for (int i = 0; i < ServerMagic.Length; ++i) if (b[offset + i] != ServerMagic[i]) return false;
            return true;
        }

        // The fixed part of a server hello -> how many text bytes follow it.
        public static int ServerHelloTextBytes(byte[] b) { return Math.Min(1024, (int)GetLE(b, 18, 2)); }

        static void PutLE(byte[] b, int offset, ulong v, int n)
        {
            for (int i = 0; i < n; ++i) b[offset + i] = (byte)(v >> (8 * i));
        }

        internal static ulong GetLE(byte[] b, int offset, int n)
        {
            ulong v = 0;
            for (int i = 0; i < n; ++i) v |= (ulong)b[offset + i] << (8 * i);
            return v;
        }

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

    public enum GloveHandSide { Unspecified = 0, Left = 1, Right = 2 }

    // What a v2 connection asks for in its hello (docs/wire-protocol.md): the hand side, mirroring,
    // and One Euro smoothing with its two parameters (the server's ranges: min cut-off 0.001..1000
    // Hz, beta 0..1000; a value outside them makes the server refuse the hello, naming the field).
    public sealed class GloveHello
    {
        public GloveHandSide Side = GloveHandSide.Unspecified;
        public bool Mirror;
        public bool Smooth;
        public double MinCutoffHz = 4.0;
        public double Beta = 3.0;

        public ushort Flags { get { return (ushort)((Mirror ? 1 : 0) | (Smooth ? 2 : 0)); } }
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
        readonly byte[] replyV2;
        readonly GloveHello hello;
        Socket socket;
        int version;

        // timeoutMs bounds connect, each send and each receive: a server that stops answering is
        // detected and the caller can reconnect.
        public GloveConnection(string host, int port, int angleCount, int timeoutMs) : this(host, port, angleCount, timeoutMs, null) { }

        // hello: speak v2 with these options (null: v1 only, as the published client).
        public GloveConnection(string host, int port, int angleCount, int timeoutMs, GloveHello hello)
        {
            if (angleCount < 1) throw new ArgumentException("angleCount must be positive");
            if (port < 1 || port > 65535) throw new ArgumentException("port must be in 1..65535");
            this.host = host;
            this.port = port;
            this.angleCount = angleCount;
            this.timeoutMs = timeoutMs;
            reply = new byte[GloveProtocol.ReplyBytes(angleCount)];
            replyV2 = new byte[GloveProtocol.V2ReplyBytes(angleCount)];
            this.hello = hello;
        }

        public int AngleCount { get { return angleCount; } }
        public bool IsConnected { get { return socket != null; } }
        // The protocol of the current connection: 2 after an accepted hello, 1 without a hello or
        // against a v1-only server, 0 when not connected.
        public int ProtocolVersion { get { return socket != null ? version : 0; } }
        // v2: the status byte of the last reply (GloveProtocol.Status*), 0 in v1.
        public byte LastStatus { get; private set; }
        // v2: the server's model summary from its hello; "" in v1.
        public string ServerSummary { get; private set; }

        // Throws SocketException or TimeoutException when the server is not there, IOException when
        // it refuses the hello (the message is the server's reason, naming the field).
        public void Connect()
        {
            Close();
            ServerSummary = "";
            LastStatus = 0;
            socket = Open();
            version = 1;
            if (hello == null) return;
            try
            {
                var h = new byte[GloveProtocol.HelloBytes];
                GloveProtocol.EncodeHello(hello, h);
                SendAll(socket, h);
                // A v2 server's hello is at least 36 bytes; a v1 server answers the 32 hello bytes
                // with two replies of finite angles, which never begin with the server magic.
                var head = new byte[GloveProtocol.ServerHelloFixedBytes];
                ReceiveAll(socket, head, head.Length);
                if (!GloveProtocol.IsServerMessage(head, 0))
                {
                    Close();
                    socket = Open();  // a fresh v1 connection: the old one's stream saw the hello as poses
                    version = 1;
                    return;
                }
                var text = new byte[GloveProtocol.ServerHelloTextBytes(head)];
                ReceiveAll(socket, text, text.Length);
                string message = System.Text.Encoding.UTF8.GetString(text);
                if (head[10] != 0) throw new IOException("the server refused the hello: " + message);
                int n = (int)GloveProtocol.GetLE(head, 12, 2);
                if (n != angleCount)
                    throw new IOException("the server replies " + n + " angles, this client expects " + angleCount + " (" + message + ")");
                ServerSummary = message;
                version = 2;
            }
            catch
            {
                Close();
                throw;
            }
        }

        Socket Open()
        {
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
            return s;
        }

        static void SendAll(Socket s, byte[] b)
        {
            int sent = 0;
            while (sent < b.Length) sent += s.Send(b, sent, b.Length - sent, SocketFlags.None);
        }

        static void ReceiveAll(Socket s, byte[] b, int count)
        {
            int got = 0;
            while (got < count)
            {
                int n = s.Receive(b, got, count - got, SocketFlags.None);
                if (n == 0) throw new IOException("the server closed the connection");
                got += n;
            }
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
                SendAll(s, request);
                if (version == 2)
                {
                    ReceiveAll(s, replyV2, replyV2.Length);
                    if (replyV2[0] == GloveProtocol.ServerMagic[0])
                        throw new IOException("the server sent an error instead of a reply");
                    LastStatus = replyV2[0];
                    GloveProtocol.DecodeFloats(replyV2, GloveProtocol.ReplyHeaderBytes, anglesOut, angleCount);
                }
                else
                {
                    ReceiveAll(s, reply, reply.Length);
                    GloveProtocol.DecodeFloats(reply, 0, anglesOut, angleCount);
                }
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
        // Protocol v2 with these options (side, mirroring, smoothing), falling back to v1 against a
        // server that speaks only v1; null: v1, as the published client.
        public GloveHello Hello;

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
        // The protocol of the current connection (GloveConnection.ProtocolVersion), 0 when none.
        public int ProtocolVersion { get { GloveConnection c; lock (gate) c = connection; return c != null ? c.ProtocolVersion : 0; } }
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
            var conn = new GloveConnection(Host, Port, angleCount, TimeoutMs, Hello);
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
                            string how = conn.ProtocolVersion == 2
                                ? " (protocol v2, " + Hello.Side.ToString().ToLowerInvariant() + " hand: " + conn.ServerSummary + ")"
                                : Hello != null ? " (protocol v1: the server does not speak v2)" : "";
                            lock (gate) { ++connects; status = "connected to " + Host + ":" + Port + how; }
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
