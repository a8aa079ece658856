// The handretarget metadata of an ONNX export (HandRetargetOnnxInfo), kept beside the model when
// the Editor imports the .onnx file with com.unity.ai.inference (Sentis / Inference Engine): an
// ONNX runtime sees the graph only, and the metadata props (which joint each output row is, the
// window length T, whether the graph mirrors) are readable at import time alone. The Editor adds
// one as a sub-asset of the imported .onnx (HandRetarget.Editor.InferenceEngine); the Sentis
// sample reads it.
using UnityEngine;

namespace HandRetarget
{
    public sealed class HandRetargetOnnxMetadata : ScriptableObject
    {
        [SerializeField] string layout = "";
        [SerializeField] string[] jointNames = new string[0];
        [SerializeField] int context = 1;
        [SerializeField] bool mirror;
        [SerializeField] string modelKind = "";
        [SerializeField] string modelSha256 = "";
        [SerializeField] string summary = "";

        public string Layout { get { return layout; } }
        // The joints in the order of the `angles` and `rotations` outputs ("Thumb01", ...).
        public string[] JointNames { get { return (string[])jointNames.Clone(); } }
        public int JointCount { get { return jointNames.Length; } }
        // Frames per input window: the `glove` input is [N, Context, 4].
        public int Context { get { return context; } }
        public bool Mirror { get { return mirror; } }
        public string ModelKind { get { return modelKind; } }
        public string ModelSha256 { get { return modelSha256; } }
        public string Summary { get { return summary; } }

        public static HandRetargetOnnxMetadata FromInfo(HandRetargetOnnxInfo info, string name)
        {
            var asset = CreateInstance<HandRetargetOnnxMetadata>();
            asset.name = name;
            asset.layout = info.Layout;
            asset.jointNames = (string[])info.JointNames.Clone();
            asset.context = info.Context;
            asset.mirror = info.Mirror;
            asset.modelKind = info.ModelKind;
            asset.modelSha256 = info.ModelSha256;
            asset.summary = info.Summary;
            return asset;
        }
    }
}
