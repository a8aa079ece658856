// Drives a Unity hand with the model running in process (HandRetargetModel): no server, no
// network, no native plugin, so it works on a standalone headset, a Mac or a Windows build.
// The twin of HandRetargetClient, with the same glove input, palm and joints fields: each Update
// it reads the glove and predicts on the main thread (one pass takes well under a millisecond,
// see apps/unity/README.md), and LateUpdate applies the newest angles, after any Animator.
//
// The model: a .hrm file dropped into Assets, which the Editor imports as a HandRetargetModelAsset
// (its bytes ship inside the build, so it works on every platform), or modelPath, a file read
// with File.ReadAllBytes (absolute, or relative to Application.streamingAssetsPath; not inside an
// Android APK, where StreamingAssets is not a directory: use the asset there). A file that fails
// to load is logged once and the component disables itself.
using System;
using System.Diagnostics;
using System.IO;
using UnityEngine;

namespace HandRetarget
{
    public sealed class HandRetargetLocal : HandPoseDriver
    {
        [Tooltip("A .hrm model file from Assets (imported as a HandRetargetModelAsset)")]
        public HandRetargetModelAsset model;
        [Tooltip("Used when model is empty: a .hrm path, absolute or relative to StreamingAssets")]
        public string modelPath = "";
        [Tooltip("0 = predict every frame; else least ms between predictions. Models with context > 1 learned 20 Hz rows (50 ms)")]
        public int predictIntervalMs = 0;
        [Tooltip("Mirror the model's hand: a model recorded on a left hand drives a right-hand rig (docs/rotations.md)")]
        public bool mirror = false;
        [Tooltip("One Euro smoothing of each joint's rotation, as handretarget-predict --smooth (docs/prediction.md)")]
        public bool smooth = false;
        [Tooltip("Cut-off at rest, Hz (0.001..1000): lower is steadier and lags more; measured recommendation 4")]
        public float smoothMinCutoff = 4f;
        [Tooltip("Hz per rad/s of joint speed (0..1000): higher follows fast motion with less lag; measured recommendation 3")]
        public float smoothBeta = 3f;

        HandRetargetModel loaded;
        HandRetargetStream stream;
        readonly float[] inputs = new float[4];
        float[] angles;
        bool havePose;
        readonly Stopwatch clock = new Stopwatch();
        long lastPredictMs = long.MinValue;

        // The loaded model (null before OnEnable or after a failed load), e.g. to share it with
        // code that makes its own streams.
        public HandRetargetModel Model { get { return loaded; } }

        void OnEnable()
        {
            try
            {
                if (loaded == null) loaded = LoadModel();
            }
            catch (Exception e)
            {
                // HandRetargetModelException, IOException or a missing asset: the message names it.
                UnityEngine.Debug.LogError("HandRetargetLocal: " + e.Message);
                enabled = false;
                return;
            }
            if (joints.Length * 3 != loaded.AngleCount)
            {
                UnityEngine.Debug.LogWarning("HandRetargetLocal: " + joints.Length + " joints for the model's " + loaded.AngleCount +
                                             " angles (" + loaded.Fingers + "); extra angles or joints are ignored");
            }
            UnityEngine.Debug.Log("HandRetargetLocal: " + loaded.Summary);
            stream = loaded.CreateStream();
            stream.Mirror = mirror;
            if (smooth)
            {
                try
                {
                    stream.EnableSmoothing(smoothMinCutoff, smoothBeta);
                }
                catch (ArgumentOutOfRangeException e)
                {
                    UnityEngine.Debug.LogError("HandRetargetLocal: smoothing off: " + e.Message);
                }
            }
            angles = new float[loaded.AngleCount];
            havePose = false;
            lastPredictMs = long.MinValue;
            clock.Reset();
            clock.Start();
        }

        HandRetargetModel LoadModel()
        {
            if (model != null) return model.Load();
            if (string.IsNullOrEmpty(modelPath)) throw new ArgumentException("no model: drop a .hrm file into Assets and set it as the model, or set modelPath");
            string full = Path.IsPathRooted(modelPath) ? modelPath : Path.Combine(Application.streamingAssetsPath, modelPath);
            return HandRetargetModel.Load(full);
        }

        void OnDisable()
        {
            // A new sequence after re-enabling: the history of a context > 1 model is stale by then.
            stream = null;
            clock.Stop();
        }

        void Update()
        {
            if (stream == null || input == null || !input.TryRead(inputs)) return;
            long now = clock.ElapsedMilliseconds;
            if (predictIntervalMs > 0 && lastPredictMs != long.MinValue && now - lastPredictMs < predictIntervalMs) return;
            lastPredictMs = now;
            // The frame time for the smoothing filter: when the glove was read.
            stream.Predict(inputs, angles, now / 1000.0);
            havePose = true;
        }

        // Every frame, not only after a new prediction: an Animator writing the same joints
        // would otherwise win on the frames in between.
        void LateUpdate()
        {
            if (havePose) ApplyAngles(angles);
        }
    }
}
