// A glove input that replays a recording instead of reading a glove: the four inputs of a CSV
// that HandDataLogger (or the published logger) wrote, row by row at the pace of its TimeStamp
// column (20 rows/s without one). Set it as a HandRetargetLocal's input to watch a model drive a
// hand from a recording, with no glove and no server.
//
// The file: a .csv under Assets (Unity imports it as a TextAsset) in recording, or a path in
// recordingPath (absolute, or relative to StreamingAssets). A file that does not parse is logged
// once, naming the file, line and column, and the component disables itself.
using System;
using System.IO;
using UnityEngine;

namespace HandRetarget.Samples
{
    public sealed class RecordedGloveInput : GloveInputSource
    {
        [Tooltip("A logger CSV under Assets (imported as a TextAsset)")]
        public TextAsset recording;
        [Tooltip("Used when recording is empty: a CSV path, absolute or relative to StreamingAssets")]
        public string recordingPath = "";
        [Tooltip("Start again from the first row after the last")]
        public bool loop = true;
        [Tooltip("Playback speed: 1 = as recorded")]
        [Range(0.1f, 4f)] public float speed = 1f;

        GloveRecording loaded;
        double startTime;

        // The recording being played (null before OnEnable or after a failed load).
        public GloveRecording Recording { get { return loaded; } }

        void OnEnable()
        {
            try
            {
                loaded = Load();
            }
            catch (Exception e)
            {
                // GloveRecordingException names the file, line and column; IOException the path.
                Debug.LogError("RecordedGloveInput: " + e.Message);
                loaded = null;
                enabled = false;
                return;
            }
            Debug.Log("RecordedGloveInput: " + loaded.RowCount + " rows, " + loaded.Duration.ToString("0.0") + " s");
            startTime = Time.timeAsDouble;
        }

        GloveRecording Load()
        {
            if (recording != null) return GloveRecording.Parse(recording.text, recording.name + ".csv");
            if (string.IsNullOrEmpty(recordingPath)) throw new ArgumentException("no recording: set the recording TextAsset or recordingPath");
            string full = Path.IsPathRooted(recordingPath) ? recordingPath : Path.Combine(Application.streamingAssetsPath, recordingPath);
            return GloveRecording.Load(full);
        }

        public override bool TryRead(float[] inputs)
        {
            if (!enabled || loaded == null) return false;
            double t = (Time.timeAsDouble - startTime) * speed;
            loaded.GetInputs(loaded.PlaybackRow(t, loop), inputs);
            return true;
        }
    }
}
