// A .hrm model file imported by the Editor (HandRetargetModelImporter): the file's bytes, which
// ship inside a build on every platform (Android/Quest included), and what the Inspector shows
// about them. A file the reader refuses is never made into one: the import fails with the
// reader's message instead. HandRetargetLocal takes one in its model field.
using UnityEngine;

namespace HandRetarget
{
    [PreferBinarySerialization]
    public sealed class HandRetargetModelAsset : ScriptableObject
    {
        [SerializeField, HideInInspector] byte[] bytes = new byte[0];
        [SerializeField] string summary = "";
        [SerializeField] string fingers = "";
        [SerializeField] int angleCount;
        [SerializeField] int context;
        [SerializeField] int formatVersion;
        [SerializeField] string warning = "";

        // The architecture, sizes and parameter count, as `handretarget-predict info` prints them.
        public string Summary { get { return summary; } }
        public string Fingers { get { return fingers; } }
        public int AngleCount { get { return angleCount; } }
        public int Context { get { return context; } }
        public int FormatVersion { get { return formatVersion; } }
        // The reader's remark about an old file (format version 1), or "".
        public string Warning { get { return warning; } }
        public int ByteCount { get { return bytes.Length; } }

        // Reads the bytes into a model (the same checks as at import). Each call builds a new,
        // immutable model; share one between streams rather than loading per hand.
        public HandRetargetModel Load()
        {
            return HandRetargetModel.Load(bytes, name, HandRetargetModel.DefaultKernel);
        }

        // Loads fileBytes and, when the reader accepts them, makes the asset hold them; otherwise
        // throws the reader's HandRetargetModelException (naming name) and creates nothing. The
        // importer's one entry point, public so that tests and editor scripts can use it too.
        public static HandRetargetModelAsset FromBytes(byte[] fileBytes, string name)
        {
            HandRetargetModel model = HandRetargetModel.Load(fileBytes, name, HandRetargetModel.DefaultKernel);
            var asset = CreateInstance<HandRetargetModelAsset>();
            asset.name = name;
            asset.bytes = (byte[])fileBytes.Clone();
            asset.summary = model.Summary;
            asset.fingers = model.Fingers;
            asset.angleCount = model.AngleCount;
            asset.context = model.Context;
            asset.formatVersion = model.FormatVersion;
            asset.warning = model.Warning ?? "";
            return asset;
        }
    }
}
