// What the Inspector shows for an imported .hrm: the model's summary (architecture, sizes,
// parameter count), its fingers, angles, context and file format, and the reader's warning for
// an old file. The importer has no settings, so there is nothing to apply or revert.
using UnityEditor;
using UnityEditor.AssetImporters;

namespace HandRetarget.Editor
{
    [CustomEditor(typeof(HandRetargetModelImporter))]
    public sealed class HandRetargetModelImporterEditor : ScriptedImporterEditor
    {
        protected override bool needsApplyRevert { get { return false; } }

        public override void OnInspectorGUI()
        {
            var asset = assetTarget as HandRetargetModelAsset;
            if (asset == null)
                EditorGUILayout.HelpBox("Not imported: the Console has the reader's error for this file.", MessageType.Error);
            else
                HandRetargetModelInspector.Draw(asset);
        }
    }

    [CustomEditor(typeof(HandRetargetModelAsset))]
    public sealed class HandRetargetModelInspector : UnityEditor.Editor
    {
        public override void OnInspectorGUI()
        {
            Draw((HandRetargetModelAsset)target);
        }

        public static void Draw(HandRetargetModelAsset asset)
        {
            foreach (string[] row in Rows(asset)) EditorGUILayout.LabelField(row[0], row[1]);
            if (asset.Warning.Length > 0) EditorGUILayout.HelpBox(asset.Warning, MessageType.Warning);
        }

        // The label/value pairs shown, in order.
        public static string[][] Rows(HandRetargetModelAsset asset)
        {
            return new[]
            {
                new[] { "Summary", asset.Summary },
                new[] { "Fingers", asset.Fingers },
                new[] { "Angles", asset.AngleCount.ToString() },
                new[] { "Context (frames)", asset.Context.ToString() },
                new[] { "File format", "version " + asset.FormatVersion + ", " + asset.ByteCount + " bytes" },
            };
        }
    }
}
