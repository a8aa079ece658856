// Fills a HandRetargetLocal's palm and 15 joints from a Humanoid rig's Animator (any avatar that
// Unity has mapped as Humanoid: the hand and the proximal, intermediate and distal bone of each
// finger), so that a hand is wired by adding two components rather than by dragging 16 bones.
// It runs when the component is added in the Editor (Reset), from the component's menu ("Wire from
// the Animator", e.g. after ticking rightHand) and at Awake when the joints are not set yet.
using UnityEngine;

namespace HandRetarget.Samples
{
    [RequireComponent(typeof(HandRetargetLocal))]
    public sealed class HumanoidHandSetup : MonoBehaviour
    {
        [Tooltip("The Humanoid rig's Animator")]
        public Animator animator;
        [Tooltip("Drive the right hand (else the left)")]
        public bool rightHand;

        static readonly HumanBodyBones[] LeftBones =
        {
            HumanBodyBones.LeftThumbProximal, HumanBodyBones.LeftThumbIntermediate, HumanBodyBones.LeftThumbDistal,
            HumanBodyBones.LeftIndexProximal, HumanBodyBones.LeftIndexIntermediate, HumanBodyBones.LeftIndexDistal,
            HumanBodyBones.LeftMiddleProximal, HumanBodyBones.LeftMiddleIntermediate, HumanBodyBones.LeftMiddleDistal,
            HumanBodyBones.LeftRingProximal, HumanBodyBones.LeftRingIntermediate, HumanBodyBones.LeftRingDistal,
            HumanBodyBones.LeftLittleProximal, HumanBodyBones.LeftLittleIntermediate, HumanBodyBones.LeftLittleDistal,
        };
        static readonly HumanBodyBones[] RightBones =
        {
            HumanBodyBones.RightThumbProximal, HumanBodyBones.RightThumbIntermediate, HumanBodyBones.RightThumbDistal,
            HumanBodyBones.RightIndexProximal, HumanBodyBones.RightIndexIntermediate, HumanBodyBones.RightIndexDistal,
            HumanBodyBones.RightMiddleProximal, HumanBodyBones.RightMiddleIntermediate, HumanBodyBones.RightMiddleDistal,
            HumanBodyBones.RightRingProximal, HumanBodyBones.RightRingIntermediate, HumanBodyBones.RightRingDistal,
            HumanBodyBones.RightLittleProximal, HumanBodyBones.RightLittleIntermediate, HumanBodyBones.RightLittleDistal,
        };

        void Reset()
        {
            if (animator == null) animator = GetComponentInParent<Animator>();
            Wire();
        }

        void Awake()
        {
            HandRetargetLocal hand = GetComponent<HandRetargetLocal>();
            if (hand.palm == null || hand.joints.Length == 0 || hand.joints[0] == null) Wire();
        }

        // Sets the palm and joints from the Animator; logs what is missing and leaves the
        // component as it was when the rig is not Humanoid.
        [ContextMenu("Wire from the Animator")]
        public void Wire()
        {
            if (animator == null || !animator.isHuman)
            {
                Debug.LogWarning("HumanoidHandSetup: set animator to a Humanoid rig's Animator (Rig tab: Animation Type Humanoid)");
                return;
            }
            HandRetargetLocal hand = GetComponent<HandRetargetLocal>();
            HumanBodyBones[] bones = rightHand ? RightBones : LeftBones;
            var joints = new Transform[bones.Length];
            for (int j = 0; j < bones.Length; ++j)
            {
                joints[j] = animator.GetBoneTransform(bones[j]);
                if (joints[j] == null) Debug.LogWarning("HumanoidHandSetup: the avatar maps no " + bones[j] + "; that joint stays still");
            }
            hand.palm = animator.GetBoneTransform(rightHand ? HumanBodyBones.RightHand : HumanBodyBones.LeftHand);
            hand.joints = joints;
        }
    }
}
