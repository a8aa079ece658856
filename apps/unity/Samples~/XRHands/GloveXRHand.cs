// Reports a hand rig that HandRetargetLocal (or HandRetargetClient) drives to XR Hands through
// GloveHandSubsystem: assign the rig's bones to the XR Hands joints they stand for (Wrist, Palm,
// then per finger Metacarpal, Proximal, Intermediate, Distal, Tip; the thumb has no
// Intermediate), the XR Origin, and which hand it is. Unassigned joints are left out of the hand's
// layout. The first GloveXRHand to start creates and starts the subsystem; it runs after the
// hand's LateUpdate so that it reports the pose of this frame.
using System.Collections.Generic;
using UnityEngine;
using UnityEngine.XR.Hands;
using UnityEngine.XR.Hands.ProviderImplementation;

namespace HandRetarget.Samples
{
    [DefaultExecutionOrder(1000)]
    public sealed class GloveXRHand : MonoBehaviour
    {
        [Tooltip("Report this hand as the right hand (else the left)")]
        public bool rightHand;
        [Tooltip("The XR Origin: poses are reported relative to it (none: world space)")]
        public Transform origin;
        [Tooltip("One bone per XR Hands joint, in XRHandJointID order: Wrist, Palm, ThumbMetacarpal, ..., LittleTip (26)")]
        public Transform[] joints = new Transform[GloveHandPoses.JointCount];

        static XRHandSubsystem subsystem;
        static XRHandProviderUtility.SubsystemUpdater updater;
        static int users;

        GloveHandPoses.Hand Hand { get { return rightHand ? GloveHandPoses.Right : GloveHandPoses.Left; } }

        void OnEnable()
        {
            GloveHandPoses.Hand hand = Hand;
            for (int i = 0; i < GloveHandPoses.JointCount; ++i) hand.valid[i] = i < joints.Length && joints[i] != null;
            if (users++ == 0) StartSubsystem();
        }

        void OnDisable()
        {
            Hand.tracked = false;
            if (--users == 0) StopSubsystem();
        }

        static void StartSubsystem()
        {
            var descriptors = new List<XRHandSubsystemDescriptor>();
            SubsystemManager.GetSubsystemDescriptors(descriptors);
            foreach (XRHandSubsystemDescriptor d in descriptors)
            {
                if (d.id != GloveHandSubsystem.Id) continue;
                subsystem = d.Create();
                subsystem.Start();
                updater = new XRHandProviderUtility.SubsystemUpdater(subsystem);
                updater.Start();
                return;
            }
            Debug.LogError("GloveXRHand: the subsystem '" + GloveHandSubsystem.Id + "' is not registered");
        }

        static void StopSubsystem()
        {
            if (updater != null) { updater.Stop(); updater.Destroy(); updater = null; }
            if (subsystem != null) { subsystem.Stop(); subsystem.Destroy(); subsystem = null; }
        }

        void LateUpdate()
        {
            GloveHandPoses.Hand hand = Hand;
            for (int i = 0; i < GloveHandPoses.JointCount && i < joints.Length; ++i)
                if (joints[i] != null) hand.joints[i] = ToOrigin(joints[i]);
            Transform wrist = joints.Length > 0 ? joints[0] : null;
            if (wrist != null) hand.root = ToOrigin(wrist);
            hand.tracked = wrist != null;
        }

        Pose ToOrigin(Transform t)
        {
            if (origin == null) return new Pose(t.position, t.rotation);
            return new Pose(origin.InverseTransformPoint(t.position), Quaternion.Inverse(origin.rotation) * t.rotation);
        }
    }
}
