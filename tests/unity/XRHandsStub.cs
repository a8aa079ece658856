// Stand-in for the public API of com.unity.xr.hands 1.5.0 (assembly Unity.XR.Hands) that the
// package's "XR Hands" sample uses: the hand subsystem, its descriptor and provider base classes,
// joints and their IDs, and XRHandProviderUtility. Enum values are the package's. Compile-only:
// nothing here tracks a hand. Compiled against UnityEngineStub.cs (Pose, NativeArray and the
// UnityEngine.SubsystemsImplementation base classes are the engine's).
using System;
using Unity.Collections;
using UnityEngine.SubsystemsImplementation;

namespace UnityEngine.XR.Hands
{
    [Flags]
    public enum XRHandJointTrackingState
    {
        None = 0, Radius = 1 << 0, Pose = 1 << 1, LinearVelocity = 1 << 2, AngularVelocity = 1 << 3,
        WillNeverBeValid = 1 << 4, HighFidelityPose = 1 << 5,
    }

    public enum XRHandJointID
    {
        Invalid, BeginMarker, Wrist = BeginMarker, Palm,
        ThumbMetacarpal, ThumbProximal, ThumbDistal, ThumbTip,
        IndexMetacarpal, IndexProximal, IndexIntermediate, IndexDistal, IndexTip,
        MiddleMetacarpal, MiddleProximal, MiddleIntermediate, MiddleDistal, MiddleTip,
        RingMetacarpal, RingProximal, RingIntermediate, RingDistal, RingTip,
        LittleMetacarpal, LittleProximal, LittleIntermediate, LittleDistal, LittleTip,
        EndMarker
    }

    public enum Handedness { Invalid, Left, Right }

    public static class XRHandJointIDUtility
    {
        public static int ToIndex(this XRHandJointID jointId) { return (int)jointId - 1; }
        public static XRHandJointID FromIndex(int index) { return (XRHandJointID)(index + 1); }
    }

    public struct XRHandJoint
    {
        public XRHandJointID id { get { return XRHandJointID.Invalid; } }
        public Handedness handedness { get { return Handedness.Invalid; } }
        public XRHandJointTrackingState trackingState { get { return XRHandJointTrackingState.None; } }
        public bool TryGetPose(out Pose pose) { pose = Pose.identity; return false; }
    }

    public partial class XRHandSubsystem
        : SubsystemWithProvider<XRHandSubsystem, XRHandSubsystemDescriptor, ProviderImplementation.XRHandSubsystemProvider>
    {
        public XRHandSubsystem() { }

        [Flags]
        public enum UpdateSuccessFlags
        {
            None = 0, LeftHandRootPose = 1 << 0, LeftHandJoints = 1 << 1, RightHandRootPose = 1 << 2,
            RightHandJoints = 1 << 3, All = LeftHandRootPose | LeftHandJoints | RightHandRootPose | RightHandJoints
        }

        public enum UpdateType { Dynamic, BeforeRender }

        public virtual UpdateSuccessFlags TryUpdateHands(UpdateType updateType) { return UpdateSuccessFlags.None; }
        public Action<XRHandSubsystem, UpdateSuccessFlags, UpdateType> updatedHands;
    }

    public class XRHandSubsystemDescriptor
        : SubsystemDescriptorWithProvider<XRHandSubsystem, ProviderImplementation.XRHandSubsystemProvider>
    {
        public struct Cinfo
        {
            public string id { get; set; }
            public Type providerType { get; set; }
            public Type subsystemTypeOverride { get; set; }
            public bool supportsAimPose { get; set; }
            public bool supportsAimActivateValue { get; set; }
            public bool supportsGraspValue { get; set; }
            public bool supportsGripPose { get; set; }
            public bool supportsPinchPose { get; set; }
            public bool supportsPinchValue { get; set; }
            public bool supportsPokePose { get; set; }
        }

        public static void Register(Cinfo cinfo) { }
    }
}

namespace UnityEngine.XR.Hands.ProviderImplementation
{
    public abstract class XRHandSubsystemProvider : SubsystemProvider<XRHandSubsystem>
    {
        public abstract void GetHandLayout(NativeArray<bool> handJointsInLayout);

        public abstract XRHandSubsystem.UpdateSuccessFlags TryUpdateHands(
            XRHandSubsystem.UpdateType updateType,
            ref Pose leftHandRootPose,
            NativeArray<XRHandJoint> leftHandJoints,
            ref Pose rightHandRootPose,
            NativeArray<XRHandJoint> rightHandJoints);
    }

    public static partial class XRHandProviderUtility
    {
        public static XRHandJoint CreateJoint(Handedness handedness, XRHandJointTrackingState trackingState, XRHandJointID id, Pose pose,
                                              float radius = 0f, Vector3 linearVelocity = new Vector3(), Vector3 angularVelocity = new Vector3())
        {
            return new XRHandJoint();
        }

        public class SubsystemUpdater
        {
            public SubsystemUpdater(XRHandSubsystem subsystem) { }
            public void Start() { }
            public void Stop() { }
            public void Destroy() { }
        }
    }
}
