// Stand-in for the UnityEditor members apps/unity's Editor assembly uses: the ScriptedImporter
// API of UnityEditor.AssetImporters (public since Unity 2020.2; before that it was
// UnityEditor.Experimental.AssetImporters), custom inspectors and EditorGUILayout, as in Unity
// 2020.2-6000.x's scripting reference. Compile-only: nothing here imports anything (the package's
// importers take an IImportTarget, which the tests record). Compiled against UnityEngineStub.cs.
using System;
using System.Collections.Generic;
using UnityEngine;

namespace UnityEditor
{
    [AttributeUsage(AttributeTargets.Class, AllowMultiple = true)]
    public sealed class CustomEditor : Attribute
    {
        public CustomEditor(Type inspectedType) { }
        public CustomEditor(Type inspectedType, bool editorForChildClasses) { }
    }
    public class Editor : ScriptableObject
    {
        public UnityEngine.Object target { get; set; }
        public UnityEngine.Object[] targets { get { return new[] { target }; } }
        public virtual void OnInspectorGUI() { }
        public bool DrawDefaultInspector() { return false; }
    }
    public enum MessageType { None, Info, Warning, Error }
    public static class EditorGUILayout
    {
        public static void LabelField(string label, string label2, params GUILayoutOption[] options) { }
        public static void HelpBox(string message, MessageType type) { }
    }
    public static class EditorUtility { public static void SetDirty(UnityEngine.Object target) { } }
}

namespace UnityEditor.AssetImporters
{
    [AttributeUsage(AttributeTargets.Class)]
    public class ScriptedImporterAttribute : Attribute
    {
        public ScriptedImporterAttribute(int version, string ext) { }
        public ScriptedImporterAttribute(int version, string[] exts) { }
        public ScriptedImporterAttribute(int version, string ext, int importQueueOffset) { }
    }
    public class AssetImporter : UnityEngine.Object { public string assetPath { get { return ""; } } }
    public abstract class ScriptedImporter : AssetImporter
    {
        public abstract void OnImportAsset(AssetImportContext ctx);
    }
    public class AssetImporterEditor : Editor
    {
        public UnityEngine.Object assetTarget { get; set; }
        protected virtual bool needsApplyRevert { get { return true; } }
        protected void ApplyRevertGUI() { }
    }
    public abstract class ScriptedImporterEditor : AssetImporterEditor { }

    // No public constructor, as in Unity: only an import makes one.
    public class AssetImportContext
    {
        internal AssetImportContext() { }
        public string assetPath { get { return ""; } }
        public UnityEngine.Object mainObject { get { return null; } }
        public void AddObjectToAsset(string identifier, UnityEngine.Object obj) { }
        public void AddObjectToAsset(string identifier, UnityEngine.Object obj, Texture2D thumbnail) { }
        public void SetMainObject(UnityEngine.Object obj) { }
        public void LogImportError(string msg, UnityEngine.Object obj = null) { }
        public void LogImportWarning(string msg, UnityEngine.Object obj = null) { }
        public void DependsOnSourceAsset(string path) { }
    }
}
