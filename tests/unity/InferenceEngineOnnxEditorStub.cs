// Stand-in for com.unity.ai.inference 2.2-2.4's ONNX import hook (assembly
// Unity.InferenceEngine.ONNX.Editor): ONNXModelMetadata and IONNXMetadataImportCallbackReceiver,
// which the importer calls with an .onnx file's metadata props while importing it. Signatures as
// in the package's Editor/ONNX sources. Compiled against UnityEngineStub.cs and UnityEditorStub.cs.
using System;
using System.Collections.Generic;
using UnityEditor.AssetImporters;
using UnityEngine;

namespace Unity.InferenceEngine
{
    [Serializable]
    public struct ONNXModelMetadata : ISerializationCallbackReceiver
    {
        public string DocString;
        public string Domain;
        public long IRVersion;
        [NonSerialized] public Dictionary<string, string> MetadataProps;
        public string ProducerName;
        public string ProducerVersion;
        public long ModelVersion;
        public void OnBeforeSerialize() { }
        public void OnAfterDeserialize() { }
    }

    public interface IONNXMetadataImportCallbackReceiver
    {
        void OnMetadataImported(AssetImportContext ctx, ONNXModelMetadata metadata);
    }
}
