// Where the four glove inputs come from. Subclass it for your glove SDK (e.g. read the Weart
// thimbles' closure and the thumb's abduction in TryRead); ManualGloveInput is a stand-in with
// inspector sliders for trying the server without a glove.
using UnityEngine;

namespace HandRetarget
{
    public abstract class GloveInputSource : MonoBehaviour
    {
        // Fills inputs[0..3] = ThumbClosure, IndexClosure, MiddleClosure, ThumbAbduction, each in
        // [0, 1]; returns false while no reading is available (glove not connected yet).
        public abstract bool TryRead(float[] inputs);
    }

    public sealed class ManualGloveInput : GloveInputSource
    {
        [Range(0, 1)] public float thumbClosure;
        [Range(0, 1)] public float indexClosure;
        [Range(0, 1)] public float middleClosure;
        [Range(0, 1)] public float thumbAbduction = 0.5f;

        public override bool TryRead(float[] inputs)
        {
            inputs[0] = thumbClosure;
            inputs[1] = indexClosure;
            inputs[2] = middleClosure;
            inputs[3] = thumbAbduction;
            return true;
        }
    }
}
