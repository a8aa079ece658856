// The last T glove frames, oldest first, as the ONNX export's `glove` input [1, T, 4] wants
// them: until T frames have arrived the first frame fills the older slots, as the server's stream
// does (docs/onnx.md, "Windows for context T > 1"); frame k's window is then frames
// max(0, k - (T-1) + t) for t = 0..T-1. No UnityEngine dependency; no allocation per Push.
using System;

namespace HandRetarget
{
    public sealed class GloveWindow
    {
        readonly float[] frames;
        int pushed;

        public GloveWindow(int context)
        {
            if (context < 1 || context > HandRetargetModel.MaxContext)
                throw new ArgumentOutOfRangeException("context", context, "a window holds 1.." + HandRetargetModel.MaxContext + " frames");
            Context = context;
            frames = new float[4 * context];
        }

        public int Context { get; private set; }
        // [T, 4] row-major, oldest frame first. The same array after every Push: hand it to the
        // tensor as it is.
        public float[] Frames { get { return frames; } }

        // Adds the newest frame (frame[0..3]: ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction).
        public void Push(float[] frame)
        {
            if (frame == null || frame.Length < 4) throw new ArgumentException("a frame has 4 inputs");
            int t = Context;
            if (pushed == 0)
            {
                for (int s = 0; s < t; ++s) Array.Copy(frame, 0, frames, 4 * s, 4);
            }
            else
            {
                Array.Copy(frames, 4, frames, 0, 4 * (t - 1));
                Array.Copy(frame, 0, frames, 4 * (t - 1), 4);
            }
            if (pushed < int.MaxValue) ++pushed;
        }

        // A new sequence: the next Push fills the whole window again.
        public void Reset() { pushed = 0; }
    }
}
