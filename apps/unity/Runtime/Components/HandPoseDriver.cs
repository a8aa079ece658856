// What HandRetargetClient (angles from the server) and HandRetargetLocal (angles from the model
// in process) share: the inspector fields naming the glove input, the palm and the joints, and
// how a reply of joint angles becomes the hand's pose:
// joint.rotation = palm.rotation * Quaternion.Euler(x, y, z), the inverse of what HandDataLogger
// records.
using UnityEngine;

namespace HandRetarget
{
    public abstract class HandPoseDriver : MonoBehaviour
    {
        public GloveInputSource input;
        public Transform palm;
        [Tooltip("Thumb01, Thumb02, Thumb03, Index01, ..., Pinky03: 3 per finger, in layout order")]
        public Transform[] joints = new Transform[15];

        // angles: 3 per joint (x, y, z degrees relative to the palm), in joint order; extra
        // angles or joints are ignored, unassigned joints skipped.
        protected void ApplyAngles(float[] angles)
        {
            if (palm == null) return;
            Quaternion p = palm.rotation;
            int n = Mathf.Min(joints.Length, angles.Length / 3);
            for (int j = 0; j < n; ++j)
            {
                if (joints[j] == null) continue;
                joints[j].rotation = p * Quaternion.Euler(angles[3 * j], angles[3 * j + 1], angles[3 * j + 2]);
            }
        }
    }
}
