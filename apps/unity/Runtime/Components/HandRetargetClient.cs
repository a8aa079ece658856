// Drives a Unity hand from handretarget-predict serve: each frame it hands the glove's newest
// inputs to a background thread that runs the request/reply loop (GloveClientLoop: reconnects
// with back-off while the server is down), and applies the newest reply to the joints
// (HandPoseDriver). The main thread never touches the socket, so a slow or absent server never
// stalls a frame; the hand just keeps its last pose. HandRetargetLocal is the in-process twin.
using System.Threading;
using UnityEngine;

namespace HandRetarget
{
    public sealed class HandRetargetClient : HandPoseDriver
    {
        [Tooltip("Address of handretarget-predict serve (it binds 127.0.0.1 by default)")]
        public string host = "127.0.0.1";
        public int port = 65432;
        [Tooltip("Fingers of the model's layout, a subsequence of TIMRP; 3 joints each")]
        public string fingers = "TIMRP";
        [Tooltip("0 = back-to-back requests (as the published client); else least ms between them")]
        public int requestIntervalMs = 0;
        [Tooltip("Protocol v2: the options below are this hand's own on a shared server; falls back to v1 against an old server")]
        public bool protocolV2 = true;
        [Tooltip("Which hand this glove is (v2): named in the server's recordings")]
        public GloveHandSide side = GloveHandSide.Unspecified;
        [Tooltip("v2: mirror the model's pose for the other hand")]
        public bool mirror = false;
        [Tooltip("v2: One Euro smoothing on the server")]
        public bool smooth = false;
        [Tooltip("v2 smoothing: cut-off at rest, Hz (0.001..1000)")]
        public float minCutoffHz = 4f;
        [Tooltip("v2 smoothing: Hz per rad/s of joint speed (0..1000)")]
        public float beta = 3f;

        GloveClientLoop loop;
        Thread thread;
        float[] inputs = new float[4];
        float[] angles;
        long applied;
        string lastStatus = "";

        void OnEnable()
        {
            int n = GloveCsvFormat.AngleCount(fingers);
            if (joints.Length * 3 != n)
                Debug.LogWarning("HandRetargetClient: " + joints.Length + " joints for " + n + " angles; extra angles are ignored");
            angles = new float[n];
            applied = 0;
            GloveHello hello = null;
            if (protocolV2)
                hello = new GloveHello { Side = side, Mirror = mirror, Smooth = smooth, MinCutoffHz = minCutoffHz, Beta = beta };
            loop = new GloveClientLoop(n) { Host = host, Port = port, RequestIntervalMs = requestIntervalMs, Hello = hello };
            thread = new Thread(() => loop.Run(0)) { IsBackground = true, Name = "HandRetargetClient" };
            thread.Start();
        }

        // Play/Stop in the editor disables the component: stop the thread and close the socket,
        // so no connection is leaked across sessions (the server's idle timeout is the backstop).
        void OnDisable()
        {
            if (loop != null) loop.Stop();
            if (thread != null && !thread.Join(3000)) Debug.LogWarning("HandRetargetClient: socket thread did not stop");
            thread = null;
            loop = null;
        }

        void Update()
        {
            if (loop == null) return;
            if (input != null && input.TryRead(inputs)) loop.SetInputs(inputs[0], inputs[1], inputs[2], inputs[3]);
            string status = loop.Status;
            if (status != lastStatus)
            {
                Debug.Log("HandRetargetClient: " + status);
                lastStatus = status;
            }
        }

        // After Update and animation, so the retargeted pose wins over an Animator's.
        void LateUpdate()
        {
            if (loop == null || palm == null) return;
            long count = loop.TryGetLatest(angles);
            if (count == 0 || count == applied) return;
            applied = count;
            ApplyAngles(angles);
        }
    }
}
