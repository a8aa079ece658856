// GloveProtocol's protocol v2 hello: the bytes docs/wire-protocol.md tabulates, the same ones the
// C++ parser's tests write out by hand (tests/serve/hello_test.cpp).
using NUnit.Framework;

namespace HandRetarget.Tests
{
    [TestFixture]
    public class GloveProtocolTests
    {
        [Test]
        public void AHelloHasTheMagicVersionFlagsSideAndTheSmoothingParameters()
        {
            var hello = new GloveHello { Side = GloveHandSide.Left, Mirror = true, Smooth = true, MinCutoffHz = 4.0, Beta = 0.5 };
            var b = new byte[GloveProtocol.HelloBytes];
            GloveProtocol.EncodeHello(hello, b);
            // "HR" FF FF "glov", version 2, flags 3 (mirror, smooth), side 1, rig 0, reserved 0,
            // min_cutoff 4.0 = 0x4010000000000000, beta 0.5 = 0x3FE0000000000000, little-endian.
            byte[] expected = { 0x48, 0x52, 0xFF, 0xFF, 0x67, 0x6C, 0x6F, 0x76, 0x02, 0x00, 0x03, 0x00, 0x01, 0x00, 0x00, 0x00,
                                0, 0, 0, 0, 0, 0, 0x10, 0x40, 0, 0, 0, 0, 0, 0, 0xE0, 0x3F };
            CollectionAssert.AreEqual(expected, b);
        }

        [Test]
        public void WithoutSmoothingTheParametersAreZero()
        {
            // The server refuses non-zero parameters without the smooth flag.
            var hello = new GloveHello { Side = GloveHandSide.Right, MinCutoffHz = 4.0, Beta = 3.0 };
            var b = new byte[GloveProtocol.HelloBytes];
            GloveProtocol.EncodeHello(hello, b);
            Assert.AreEqual(0, b[10]);
            Assert.AreEqual(2, b[12]);
            for (int i = 16; i < 32; ++i) Assert.AreEqual(0, b[i], "byte " + i);
        }

        [Test]
        public void AServerMessageIsToldFromAV1Reply()
        {
            var msg = new byte[GloveProtocol.ServerHelloFixedBytes];
            System.Array.Copy(GloveProtocol.ServerMagic, msg, 8);
            msg[18] = 4;
            Assert.IsTrue(GloveProtocol.IsServerMessage(msg, 0));
            Assert.AreEqual(4, GloveProtocol.ServerHelloTextBytes(msg));
            var reply = new byte[GloveProtocol.ReplyBytes(27)];
            System.Buffer.BlockCopy(new float[] { -12.5f, 90f }, 0, reply, 0, 8);
            Assert.IsFalse(GloveProtocol.IsServerMessage(reply, 0));
            Assert.AreEqual(184, GloveProtocol.V2ReplyBytes(45));
        }
    }
}
