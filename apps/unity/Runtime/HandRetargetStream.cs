// One hand's sequence of glove frames through a HandRetargetModel: what one connection to
// `handretarget-predict serve` computes, in process.
//
// Predict applies the server's input policy (docs/wire-protocol.md; InputSanitizer in
// lib/src/serve/protocol.cpp): finite values are clamped to [0, 1], NaN and +-Infinity take the
// last valid value of the same input on this stream (0 before any). With context T > 1 the
// network sees the last T frames, oldest first; until T frames have been seen the first frame
// fills the older slots, as training windows do at a recording's start (Predictor::Stream).
//
// Every reply is finite, as the C++ Predictor::Stream's (docs/reliability.md, "Prediction: every
// reply is finite"): a reply with any NaN or +-Infinity angle (a finite model can still overflow
// for some inputs) is replaced whole by this stream's last good reply, or before the first one
// and after Reset by the model's neutral pose; NonFiniteOutputs counts the replacements.
//
// Smoothing and mirroring (HandRetargetFilters.cs): off unless EnableSmoothing / Mirror are set;
// the same as handretarget-predict's --smooth and --mirror. Frame times: Predict's timeSeconds,
// or frame n at n * 0.05 s without one.
//
// Not thread-safe: use one stream per hand and thread. After the first call Predict allocates
// nothing (tests/unity checks it with GC.GetAllocatedBytesForCurrentThread).
using System;

namespace HandRetarget
{
    public sealed class HandRetargetStream
    {
        readonly HandRetargetModel model;
        readonly Workspace ws;        // versions 1, 2: the network's scratch
        readonly PlanWorkspace planWs; // version 3: the plan's buffers
        readonly float[] window;      // [4 * context], oldest frame first
        readonly float[] outputs;     // model outputs, then scaled in place
        readonly float[] components;  // pca-output: the k components the network predicts
        readonly double[] matrix = new double[9];
        readonly float[] lastValid = new float[HandRetargetModel.GloveInputs];
        readonly float[] frame = new float[HandRetargetModel.GloveInputs];
        readonly float[] lastGood;    // [AngleCount]: the last finite reply, or the neutral pose

        HandRetargetPoseFilter smoother;

        // Mirror every joint across the palm's sagittal plane: a model of one hand drives the other.
        public bool Mirror { get; set; }
        public HandRetargetPoseFilter Smoothing { get { return smoother; } }

        // One Euro smoothing of each joint's rotation (minCutoff Hz, beta Hz per rad/s, dCutoff Hz);
        // ArgumentOutOfRangeException outside the ranges --smooth accepts.
        public void EnableSmoothing(double minCutoff, double beta, double dCutoff = 1.0)
        {
            smoother = new HandRetargetPoseFilter(model.AngleCount / 3, minCutoff, beta, dCutoff);
        }

        public void DisableSmoothing() { smoother = null; }

        // Frames since creation or Reset(), and how many input values the policy changed.
        public long Frames { get; private set; }
        public long InputsClamped { get; private set; }
        public long InputsReplaced { get; private set; }
        // Replies replaced because they were not finite (HandRetargetModel.NonFiniteOutputs sums
        // them over all of the model's streams).
        public long NonFiniteOutputs { get; private set; }
        public HandRetargetModel Model { get { return model; } }

        // For tests: the last Predict's encoded values after the scaler (what was decoded).
        internal float[] Encoded { get { return model.Plan != null ? model.Plan.LastInput(planWs, outputs) : outputs; } }

        internal HandRetargetStream(HandRetargetModel model)
        {
            this.model = model;
            window = new float[model.InputSize];
            if (model.Plan != null)
            {
                planWs = model.Plan.CreateWorkspace();
                outputs = new float[model.Scaler.Count];
            }
            else
            {
                ws = model.Net.CreateWorkspace();
                outputs = new float[Math.Max(model.Net.OutputSize, model.Scaler.Count)];
                if (model.Pca != null) components = new float[model.Pca.Components];
            }
            lastGood = new float[model.AngleCount];
            if (model.Neutral != null) Array.Copy(model.Neutral, lastGood, lastGood.Length);
        }

        // glove: ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction (read, not changed)
        // -> angles: AngleCount joint angles in degrees, (-180, 180], finger-major, x y z per joint.
        public void Predict(float[] glove, float[] angles)
        {
            Predict(glove, angles, Frames * HandRetargetPoseFilter.DefaultFrameInterval);
        }

        // The same with the frame's time in seconds (for the smoothing filter).
        public void Predict(float[] glove, float[] angles, double timeSeconds)
        {
            if (glove == null || glove.Length < HandRetargetModel.GloveInputs)
                throw new ArgumentException("glove needs " + HandRetargetModel.GloveInputs + " floats (ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction)", "glove");
            if (angles == null || angles.Length < model.AngleCount)
                throw new ArgumentException("angles needs " + model.AngleCount + " floats for layout " + model.Fingers, "angles");
            for (int i = 0; i < frame.Length; ++i)
            {
                float v = glove[i];
                if (float.IsNaN(v) || float.IsInfinity(v))
                {
                    v = lastValid[i];
                    ++InputsReplaced;
                }
                else
                {
                    if (v < 0f || v > 1f)
                    {
                        v = v < 0f ? 0f : 1f;
                        ++InputsClamped;
                    }
                    lastValid[i] = v;
                }
                frame[i] = v;
            }
            int f = frame.Length, slots = model.Context;
            if (Frames == 0)
            {
                for (int s = 0; s < slots; ++s) Array.Copy(frame, 0, window, s * f, f);
            }
            else
            {
                // T is a handful of frames: shifting beats ring indexing, and the network wants
                // one contiguous oldest-first window anyway.
                if (slots > 1) Array.Copy(window, f, window, 0, (slots - 1) * f);
                Array.Copy(frame, 0, window, (slots - 1) * f, f);
            }
            ++Frames;
            Compute(window, angles);
            // x * 0 is 0 for every finite x and NaN for NaN and +-Infinity: one multiply-add
            // per angle, no branch.
            int n = model.AngleCount;
            float probe = 0f;
            for (int i = 0; i < n; ++i) probe += angles[i] * 0f;
            if (probe == 0f)
            {
                Array.Copy(angles, lastGood, n);
            }
            else
            {
                // The whole reply: angles of two different predictions would make a pose neither gave.
                Array.Copy(lastGood, angles, n);
                ++NonFiniteOutputs;
                model.CountNonFinite();
            }
            // After the guard, so the filter only ever sees finite poses.
            if (smoother != null) smoother.Apply(angles, timeSeconds);
            if (Mirror) HandRetargetPoseFilter.Mirror(angles, model.AngleCount);
        }

        // The unguarded reply for one window (oldest frame first).
        internal void Compute(float[] win, float[] angles)
        {
            if (planWs != null)
            {
                model.Plan.Run(win, angles, planWs);
                return;
            }
            if (components != null)
            {
                model.Net.Run(win, components, ws);
                model.Pca.Inverse(components, outputs);
            }
            else
            {
                model.Net.Run(win, outputs, ws);
            }
            model.Scaler.InverseInPlace(outputs);
            model.Decoder.Decode(outputs, angles, matrix);
        }

        // Forgets the history, the input policy's last valid values and the last good reply:
        // the next frame starts a new sequence, as a new connection to the server would.
        public void Reset()
        {
            Frames = 0;
            for (int i = 0; i < lastValid.Length; ++i) lastValid[i] = 0f;
            Array.Copy(model.Neutral, lastGood, lastGood.Length);
            if (smoother != null) smoother.Reset();
        }
    }
}
