// An import target that records what an importer adds and logs, for the importer tests (Unity's
// AssetImportContext cannot be made outside an import).
using System.Collections.Generic;
using HandRetarget.Editor;

namespace HandRetarget.EditorTests
{
    public sealed class RecordingImportTarget : IImportTarget
    {
        public RecordingImportTarget(string assetPath) { AssetPath = assetPath; }

        public string AssetPath { get; private set; }
        public UnityEngine.Object mainObject { get; private set; }
        public readonly List<KeyValuePair<string, UnityEngine.Object>> Added = new List<KeyValuePair<string, UnityEngine.Object>>();
        public readonly List<string> Errors = new List<string>();
        public readonly List<string> Warnings = new List<string>();

        public void AddObject(string identifier, UnityEngine.Object obj) { Added.Add(new KeyValuePair<string, UnityEngine.Object>(identifier, obj)); }
        public void SetMainObject(UnityEngine.Object obj) { mainObject = obj; }
        public void LogError(string message) { Errors.Add(message); }
        public void LogWarning(string message) { Warnings.Add(message); }
    }
}
