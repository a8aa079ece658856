// The glove as an XR Hands hand: an XRHandSubsystem whose provider reports the joints of a hand
// that HandRetargetLocal drives (GloveXRHand), so that code reading hands from an XRHandSubsystem
// (leftHand / rightHand, the updatedHands event) takes the glove as a tracked hand. Poses are reported relative to the XR Origin,
// as XR Hands defines them. Written against com.unity.xr.hands 1.1-1.5; this assembly compiles
// only when the package is installed (its asmdef's versionDefines and defineConstraints).
using Unity.Collections;
using UnityEngine;
using UnityEngine.Scripting;
using UnityEngine.XR.Hands;
using UnityEngine.XR.Hands.ProviderImplementation;

namespace HandRetarget.Samples
{
    // Preserve: both types are made by reflection from the descriptor, which IL2CPP's code
    // stripping cannot see.
    [Preserve]
    public sealed class GloveHandSubsystem : XRHandSubsystem
    {
        public const string Id = "handretarget-glove-hands";

        [RuntimeInitializeOnLoadMethod(RuntimeInitializeLoadType.SubsystemRegistration)]
        static void Register()
        {
            XRHandSubsystemDescriptor.Register(new XRHandSubsystemDescriptor.Cinfo
            {
                id = Id,
                providerType = typeof(GloveHandProvider),
                subsystemTypeOverride = typeof(GloveHandSubsystem),
            });
        }
    }

    // The newest joint poses of each glove hand, written by GloveXRHand on the main thread and
    // read by the provider when the subsystem updates (also on the main thread).
    public static class GloveHandPoses
    {
        public const int JointCount = (int)XRHandJointID.EndMarker - 1;  // 26: Wrist .. LittleTip

        public sealed class Hand
        {
            public bool tracked;
            public Pose root = Pose.identity;
            public readonly Pose[] joints = new Pose[JointCount];
            public readonly bool[] valid = new bool[JointCount];
        }

        public static readonly Hand Left = new Hand(), Right = new Hand();
    }

    [Preserve]
    public sealed class GloveHandProvider : XRHandSubsystemProvider
    {
        public override void Start() { }
        public override void Stop() { }
        public override void Destroy() { }

        public override void GetHandLayout(NativeArray<bool> handJointsInLayout)
        {
            for (int i = 0; i < handJointsInLayout.Length && i < GloveHandPoses.JointCount; ++i)
                handJointsInLayout[i] = GloveHandPoses.Left.valid[i] || GloveHandPoses.Right.valid[i];
        }

        public override XRHandSubsystem.UpdateSuccessFlags TryUpdateHands(XRHandSubsystem.UpdateType updateType,
                                                                          ref Pose leftHandRootPose, NativeArray<XRHandJoint> leftHandJoints,
                                                                          ref Pose rightHandRootPose, NativeArray<XRHandJoint> rightHandJoints)
        {
            var flags = XRHandSubsystem.UpdateSuccessFlags.None;
            if (Fill(GloveHandPoses.Left, Handedness.Left, ref leftHandRootPose, leftHandJoints))
                flags |= XRHandSubsystem.UpdateSuccessFlags.LeftHandRootPose | XRHandSubsystem.UpdateSuccessFlags.LeftHandJoints;
            if (Fill(GloveHandPoses.Right, Handedness.Right, ref rightHandRootPose, rightHandJoints))
                flags |= XRHandSubsystem.UpdateSuccessFlags.RightHandRootPose | XRHandSubsystem.UpdateSuccessFlags.RightHandJoints;
            return flags;
        }

        static bool Fill(GloveHandPoses.Hand hand, Handedness handedness, ref Pose root, NativeArray<XRHandJoint> joints)
        {
            if (!hand.tracked) return false;
            root = hand.root;
            for (int i = 0; i < joints.Length && i < GloveHandPoses.JointCount; ++i)
            {
                XRHandJointTrackingState state = hand.valid[i] ? XRHandJointTrackingState.Pose : XRHandJointTrackingState.None;
                joints[i] = XRHandProviderUtility.CreateJoint(handedness, state, XRHandJointIDUtility.FromIndex(i), hand.joints[i]);
            }
            return true;
        }
    }
}
