// Records training data for handretarget-train: every interval seconds (0.05 s = 20 Hz, as the
// published logger) one row of TimeStamp, the joints' Euler angles relative to the palm
// (Quaternion.Inverse(palm.rotation) * joint.rotation, wrapped into (-180, 180]) and the four
// glove inputs, in the schema of GloveCsvFormat (InvariantCulture numbers).
using System.IO;
using System.Text;
using UnityEngine;

namespace HandRetarget
{
    public sealed class HandDataLogger : MonoBehaviour
    {
        [Tooltip("Output file; a relative path is under Application.persistentDataPath")]
        public string path = "hand_dataset.csv";
        public string fingers = "TIMRP";
        public GloveInputSource input;
        public Transform palm;
        [Tooltip("Thumb01, Thumb02, Thumb03, Index01, ..., Pinky03: 3 per finger, in layout order")]
        public Transform[] joints = new Transform[15];
        public float interval = 0.05f;

        StreamWriter writer;
        readonly StringBuilder line = new StringBuilder(1024);
        float[] angles;
        readonly float[] inputs = new float[4];
        float startTime;
        float nextTime;
        int rows;

        void OnEnable()
        {
            int n = GloveCsvFormat.AngleCount(fingers);
            if (joints.Length * 3 != n)
            {
                Debug.LogError("HandDataLogger: " + joints.Length + " joints, but fingers '" + fingers + "' need " + n / 3);
                enabled = false;
                return;
            }
            for (int j = 0; j < joints.Length; ++j)
            {
                if (joints[j] == null)
                {
                    Debug.LogError("HandDataLogger: joint " + j + " is not assigned");
                    enabled = false;
                    return;
                }
            }
            angles = new float[n];
            string full = Path.IsPathRooted(path) ? path : Path.Combine(Application.persistentDataPath, path);
            writer = new StreamWriter(full, false, new UTF8Encoding(false));
            writer.NewLine = "\n";
            writer.WriteLine(GloveCsvFormat.Header(fingers, true));
            startTime = Time.time;
            nextTime = startTime;
            rows = 0;
            Debug.Log("HandDataLogger: writing " + full);
        }

        void OnDisable()
        {
            if (writer == null) return;
            writer.Flush();
            writer.Close();
            writer = null;
            Debug.Log("HandDataLogger: wrote " + rows + " rows");
        }

        void LateUpdate()
        {
            if (writer == null || palm == null || input == null || Time.time < nextTime) return;
            nextTime += interval;
            if (nextTime < Time.time) nextTime = Time.time + interval;  // after a hitch, do not burst
            if (!input.TryRead(inputs)) return;
            Quaternion toPalm = Quaternion.Inverse(palm.rotation);
            for (int j = 0; j < joints.Length; ++j)
            {
                Vector3 e = (toPalm * joints[j].rotation).eulerAngles;  // [0, 360); wrapped when written
                angles[3 * j] = e.x;
                angles[3 * j + 1] = e.y;
                angles[3 * j + 2] = e.z;
            }
            line.Length = 0;
            GloveCsvFormat.AppendRow(line, true, Time.time - startTime, angles, angles.Length, inputs);
            writer.WriteLine(line.ToString());
            ++rows;
        }
    }
}
