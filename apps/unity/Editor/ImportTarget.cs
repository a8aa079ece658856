// Where an importer's results go: Unity's AssetImportContext during an import, or a recorder in
// the tests (AssetImportContext has no public constructor, so tests cannot make one).
using UnityEditor.AssetImporters;

namespace HandRetarget.Editor
{
    public interface IImportTarget
    {
        // The imported file, e.g. "Assets/Models/hand.hrm".
        string AssetPath { get; }
        void AddObject(string identifier, UnityEngine.Object obj);
        void SetMainObject(UnityEngine.Object obj);
        void LogError(string message);
        void LogWarning(string message);
    }

    public sealed class ContextImportTarget : IImportTarget
    {
        readonly AssetImportContext ctx;

        public ContextImportTarget(AssetImportContext ctx) { this.ctx = ctx; }

        public string AssetPath { get { return ctx.assetPath; } }
        public void AddObject(string identifier, UnityEngine.Object obj) { ctx.AddObjectToAsset(identifier, obj); }
        public void SetMainObject(UnityEngine.Object obj) { ctx.SetMainObject(obj); }
        public void LogError(string message) { ctx.LogImportError(message); }
        public void LogWarning(string message) { ctx.LogImportWarning(message); }
    }
}
