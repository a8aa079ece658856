// Imports a .hrm model file dropped into Assets as a HandRetargetModelAsset: no renaming, and a
// file the runtime's reader refuses (truncated, corrupt, an unknown format version, a wrong
// tensor shape) fails to import with the reader's message in the Console, naming the file, so the
// problem shows when the file arrives rather than when a scene plays.
using System.IO;
using UnityEditor.AssetImporters;

namespace HandRetarget.Editor
{
    [ScriptedImporter(1, "hrm")]
    public sealed class HandRetargetModelImporter : ScriptedImporter
    {
        public override void OnImportAsset(AssetImportContext ctx)
        {
            byte[] bytes;
            try
            {
                bytes = File.ReadAllBytes(ctx.assetPath);
            }
            catch (IOException e)
            {
                ctx.LogImportError(ctx.assetPath + ": " + e.Message);
                return;
            }
            Import(new ContextImportTarget(ctx), bytes);
        }

        // The import itself, given the file's bytes: the asset (also set as the import's main
        // object), or null after logging the reader's error.
        public static HandRetargetModelAsset Import(IImportTarget ctx, byte[] bytes)
        {
            string file = Path.GetFileName(ctx.AssetPath);
            HandRetargetModelAsset asset;
            try
            {
                asset = HandRetargetModelAsset.FromBytes(bytes, file);
            }
            catch (HandRetargetModelException e)
            {
                ctx.LogError(e.Message);
                return null;
            }
            asset.name = Path.GetFileNameWithoutExtension(ctx.AssetPath);
            ctx.AddObject("model", asset);
            ctx.SetMainObject(asset);
            if (asset.Warning.Length > 0) ctx.LogWarning(file + ": " + asset.Warning);
            return asset;
        }
    }
}
