// Keeps a handretarget ONNX export's metadata (joint order, context, mirror; docs/onnx.md) as a
// HandRetargetOnnxMetadata sub-asset of the imported .onnx. Called by the com.unity.ai.inference
// import hook (InferenceEngine/HandRetargetOnnxMetadataReceiver.cs, compiled only with that
// package); here, with no dependency on it, so that it is tested without the package.
using System.Collections.Generic;
using System.IO;

namespace HandRetarget.Editor
{
    public static class HandRetargetOnnxImport
    {
        // producer: the ONNX file's producer_name; files from other exporters are left alone
        // (null). Metadata that our exporter would not write is a warning naming the key (the
        // graph itself still imports), and no sub-asset.
        public static HandRetargetOnnxMetadata AddMetadata(IImportTarget ctx, string producer, IDictionary<string, string> props)
        {
            if (!HandRetargetOnnxInfo.IsOurs(producer)) return null;
            HandRetargetOnnxInfo info;
            try
            {
                info = HandRetargetOnnxInfo.FromMetadata(props, Path.GetFileName(ctx.AssetPath));
            }
            catch (HandRetargetOnnxException e)
            {
                ctx.LogWarning(e.Message + "; no HandRetargetOnnxMetadata was made");
                return null;
            }
            var asset = HandRetargetOnnxMetadata.FromInfo(info, Path.GetFileNameWithoutExtension(ctx.AssetPath) + " handretarget metadata");
            ctx.AddObject("handretarget metadata", asset);
            return asset;
        }
    }
}
