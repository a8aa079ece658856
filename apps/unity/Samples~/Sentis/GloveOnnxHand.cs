// Drives a hand with a handretarget ONNX export (handretarget-predict export) run by
// com.unity.ai.inference 2.x (namespace Unity.InferenceEngine) instead of HandRetargetLocal: drop
// hand.onnx into Assets (the package imports it as a ModelAsset, and this package's import hook
// adds its HandRetargetOnnxMetadata as a sub-asset), set model and metadata, the glove input, the
// palm and the joints in the metadata's joint order. Each Update runs one window of the last T
// glove frames (GloveWindow: T = metadata.Context; the first frame fills the older slots, as the
// server's stream does) and sets joint.rotation = palm.rotation * rotations[j], the same pose
// HandPoseDriver gives from the angles. Compiled only when com.unity.ai.inference is installed.
using Unity.InferenceEngine;
using UnityEngine;

namespace HandRetarget.Samples
{
    public sealed class GloveOnnxHand : MonoBehaviour
    {
        [Tooltip("hand.onnx from handretarget-predict export, imported as a ModelAsset")]
        public ModelAsset model;
        [Tooltip("The HandRetargetOnnxMetadata sub-asset of the same .onnx (unfold it in the Project window)")]
        public HandRetargetOnnxMetadata metadata;
        public GloveInputSource input;
        public Transform palm;
        [Tooltip("In the order of the metadata's joint names: Thumb01, Thumb02, ..., Pinky03")]
        public Transform[] joints = new Transform[15];
        public BackendType backend = BackendType.CPU;

        Worker worker;
        Tensor<float> tensor;
        GloveWindow window;
        readonly float[] glove = new float[4];

        void OnEnable()
        {
            if (model == null || metadata == null)
            {
                Debug.LogError("GloveOnnxHand: set model (the .onnx) and metadata (its HandRetargetOnnxMetadata sub-asset)");
                enabled = false;
                return;
            }
            if (joints.Length != metadata.JointCount)
                Debug.LogWarning("GloveOnnxHand: " + joints.Length + " joints for the model's " + metadata.JointCount + " (" +
                                 string.Join(", ", metadata.JointNames) + "); extra joints or rotations are ignored");
            worker = new Worker(ModelLoader.Load(model), backend);
            window = new GloveWindow(metadata.Context);
            tensor = new Tensor<float>(new TensorShape(1, metadata.Context, 4), window.Frames);
        }

        void OnDisable()
        {
            if (tensor != null) tensor.Dispose();
            if (worker != null) worker.Dispose();
            tensor = null;
            worker = null;
        }

        void Update()
        {
            if (worker == null || input == null || palm == null || !input.TryRead(glove)) return;
            window.Push(glove);
            tensor.Upload(window.Frames);
            worker.Schedule(tensor);
            var rotations = worker.PeekOutput("rotations") as Tensor<float>;   // [1, joints, 4], (x, y, z, w)
            float[] q = rotations.DownloadToArray();
            Quaternion p = palm.rotation;
            int n = Mathf.Min(joints.Length, metadata.JointCount);
            for (int j = 0; j < n; ++j)
            {
                if (joints[j] == null) continue;
                joints[j].rotation = p * new Quaternion(q[4 * j], q[4 * j + 1], q[4 * j + 2], q[4 * j + 3]);
            }
        }
    }
}
