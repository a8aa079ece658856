// com.unity.ai.inference (2.2 and later) calls every IONNXMetadataImportCallbackReceiver while it
// imports an .onnx file, with the file's metadata props: the one moment they are readable in a
// Unity project. This assembly compiles only when that package is installed (its asmdef's
// versionDefines and defineConstraints).
using Unity.InferenceEngine;
using UnityEditor.AssetImporters;

namespace HandRetarget.Editor
{
    public sealed class HandRetargetOnnxMetadataReceiver : IONNXMetadataImportCallbackReceiver
    {
        public void OnMetadataImported(AssetImportContext ctx, ONNXModelMetadata metadata)
        {
            HandRetargetOnnxImport.AddMetadata(new ContextImportTarget(ctx), metadata.ProducerName, metadata.MetadataProps);
        }
    }
}
