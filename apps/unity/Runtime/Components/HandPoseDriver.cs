// What HandRetargetClient (angles from the server) and HandRetargetLocal (angles from the model
// in process) share: the inspector fields naming the glove input, the palm and the joints, and
// how a reply of joint angles becomes the hand's pose:
// joint.rotation = palm.rotation * Quaternion.Euler(x, y, z), the inverse of what HandDataLogger
// records. With a rig file (docs/rigs.md) the angles drive that rig's bones instead: each of
// rigBones (in the rig's joint order) gets the joint's rotation relative to its parent
// (HandRetargetRig's Local), so any hand whose rig file is in Unity's left-handed coordinates
// (rigs/xr-hands-*.json, or a user's) follows the glove.
using UnityEngine;

namespace HandRetarget
{
    public abstract class HandPoseDriver : MonoBehaviour
    {
        public GloveInputSource input;
        public Transform palm;
        [Tooltip("Thumb01, Thumb02, Thumb03, Index01, ..., Pinky03: 3 per finger, in layout order")]
        public Transform[] joints = new Transform[15];
        [Tooltip("optional: a rig file (rigs/*.json, docs/rigs.md) in Unity's left-handed coordinates; with it the angles drive rigBones, not joints")]
        public TextAsset rig;
        [Tooltip("the rig's bones in the rig file's joint order")]
        public Transform[] rigBones = new Transform[0];

        HandRetargetRig loadedRig;
        HandRetargetRigPoses rigPoses;
        double[] rigRow;
        bool rigFailed;

        // angles: 3 per joint (x, y, z degrees relative to the palm), in joint order; extra
        // angles or joints are ignored, unassigned joints skipped.
        protected void ApplyAngles(float[] angles)
        {
            if (rig != null)
            {
                ApplyRig(angles);
                return;
            }
            if (palm == null) return;
            Quaternion p = palm.rotation;
            int n = Mathf.Min(joints.Length, angles.Length / 3);
            for (int j = 0; j < n; ++j)
            {
                if (joints[j] == null) continue;
                joints[j].rotation = p * Quaternion.Euler(angles[3 * j], angles[3 * j + 1], angles[3 * j + 2]);
            }
        }

        // The rig is loaded at the first reply (its layout from the reply's size: 27 angles TIM, 45
        // TIMRP); a bad file is reported once and the hand left alone. No allocation afterwards.
        void ApplyRig(float[] angles)
        {
            if (rigFailed) return;
            if (loadedRig == null)
            {
                string letters = angles.Length == 45 ? "TIMRP" : angles.Length == 27 ? "TIM" : null;
                try
                {
                    if (letters == null) throw new HandRetargetRigException(angles.Length + " angles: expected 27 (TIM) or 45 (TIMRP)");
                    loadedRig = HandRetargetRig.Load(rig.text, rig.name, letters);
                    if (!loadedRig.LeftHanded) throw new HandRetargetRigException(rig.name + ": its coordinates are right-handed; Unity's are left-handed (use a rig file in Unity's coordinates, e.g. rigs/xr-hands-left.json)");
                }
                catch (HandRetargetRigException e)
                {
                    Debug.LogError("HandRetarget: rig " + e.Message);
                    rigFailed = true;
                    loadedRig = null;
                    return;
                }
                rigPoses = loadedRig.MakePoses();
                rigRow = new double[angles.Length];
            }
            for (int i = 0; i < rigRow.Length && i < angles.Length; ++i) rigRow[i] = angles[i];
            loadedRig.Apply(rigRow, rigPoses);
            double[] l = rigPoses.Local;
            int n = Mathf.Min(rigBones.Length, loadedRig.Joints);
            for (int j = 0; j < n; ++j)
            {
                if (rigBones[j] == null) continue;
                rigBones[j].localRotation = new Quaternion((float)l[4 * j], (float)l[4 * j + 1], (float)l[4 * j + 2], (float)l[4 * j + 3]);
            }
        }
    }
}
