// Model outputs -> joint angles, the float path of the C++ Predictor (lib/src/serve/predictor.cpp):
//   [pca-output only] inverse PCA in float (mean + sum_c z_c * component_c)
//   -> StandardScaler inverse in double per value, rounded to float
//   -> the target encoding's decode_row: canonical Unity Euler degrees in (-180, 180].
// Encodings (docs/rotations.md): euler-sincos (atan2 of each (sin, cos) pair, the rest wrapped),
// euler-raw (wrapped), rot6d (Gram-Schmidt) and quat (normalised); the rotation-valued ones go
// through the matrix R = Ry(y) Rx(x) Rz(z) and its canonical triple with the gimbal-lock rule
// (|cos x| < 1e-7: z = 0, y carries the rest). Everything is preallocated: no heap allocation.
using System;

namespace HandRetarget
{
    internal sealed class Scaler
    {
        readonly double[] mean, scale;
        public Scaler(double[] mean, double[] scale) { this.mean = mean; this.scale = scale; }
        public int Count { get { return mean.Length; } }

        public void InverseInPlace(float[] z)
        {
            for (int i = 0; i < mean.Length; ++i) z[i] = (float)(z[i] * scale[i] + mean[i]);
        }
    }

    internal sealed class InversePca
    {
        readonly float[] mean;        // [d]
        readonly float[] components;  // [k, d] row-major
        readonly int k, d;

        public InversePca(double[] mean, double[] components, int k)
        {
            d = mean.Length;
            this.k = k;
            this.mean = new float[d];
            this.components = new float[components.Length];
            for (int j = 0; j < d; ++j) this.mean[j] = (float)mean[j];
            for (int j = 0; j < components.Length; ++j) this.components[j] = (float)components[j];
        }

        public int Components { get { return k; } }
        public int Features { get { return d; } }

        // z: k components -> output: d features, in the C++ order of operations.
        public void Inverse(float[] z, float[] output)
        {
            for (int j = 0; j < d; ++j) output[j] = mean[j];
            for (int c = 0; c < k; ++c)
            {
                float zc = z[c];
                int row = c * d;
                for (int j = 0; j < d; ++j) output[j] += zc * components[row + j];
            }
        }
    }

    internal abstract class AngleDecoder
    {
        public abstract string Name { get; }
        public abstract int EncodedCount { get; }
        // enc: EncodedCount values (unscaled) -> angles: the layout's angles in degrees. matrix:
        // 9 doubles of the caller's scratch (a decoder is shared by all of a model's streams).
        public abstract void Decode(float[] enc, float[] angles, double[] matrix);

        // How well joint j's rotation is defined by enc, for tests: the length of the vector its
        // angles are read from (sin/cos pair, rot6d column, quaternion); +infinity when nothing
        // is divided by. Rounding in enc moves the decoded rotation by about rounding / this.
        public virtual double Conditioning(float[] enc, int joint) { return double.PositiveInfinity; }

        // Any angle -> (-180, 180], exact (% on doubles is fmod).
        public static double WrapDegrees(double deg)
        {
            if (deg > -180.0 && deg <= 180.0) return deg;
            double r = deg % 360.0;
            if (r <= -180.0) r += 360.0;
            if (r > 180.0) r -= 360.0;
            return r;
        }

        // As the C++ float overload: a value just above -180 can round to -180f, outside the range.
        public static float WrapDegrees(float deg)
        {
            float r = (float)WrapDegrees((double)deg);
            return r == -180.0f ? 180.0f : r;
        }
    }

    internal sealed class SinCosDecoder : AngleDecoder
    {
        readonly bool[] isSinCos;  // per angle
        readonly int[] column;     // per angle: its first encoded column
        readonly int encoded;

        public SinCosDecoder(int angles, int[] sincosIndices)
        {
            isSinCos = new bool[angles];
            foreach (int i in sincosIndices) isSinCos[i] = true;
            column = new int[angles];
            int col = 0;
            for (int i = 0; i < angles; ++i)
            {
                column[i] = col;
                col += isSinCos[i] ? 2 : 1;
            }
            encoded = col;
        }

        public override string Name { get { return "euler-sincos"; } }
        public override int EncodedCount { get { return encoded; } }

        public static double Atan2Degrees(double s, double c)
        {
            double d = Math.Atan2(s, c) * (180.0 / Math.PI);
            if (d <= -180.0) d += 360.0;
            return Math.Min(d, 180.0);
        }

        public override double Conditioning(float[] enc, int joint)
        {
            double r = double.PositiveInfinity;
            for (int i = 3 * joint; i < 3 * joint + 3; ++i)
            {
                if (isSinCos[i]) r = Math.Min(r, Math.Sqrt((double)enc[column[i]] * enc[column[i]] + (double)enc[column[i] + 1] * enc[column[i] + 1]));
            }
            return r;
        }

        public override void Decode(float[] enc, float[] angles, double[] matrix)
        {
            for (int i = 0; i < isSinCos.Length; ++i)
            {
                int c = column[i];
                double d = isSinCos[i] ? Atan2Degrees(enc[c], enc[c + 1]) : WrapDegrees((double)enc[c]);
                angles[i] = WrapDegrees((float)d);
            }
        }
    }

    internal sealed class RawEulerDecoder : AngleDecoder
    {
        readonly int angles;
        public RawEulerDecoder(int angles) { this.angles = angles; }
        public override string Name { get { return "euler-raw"; } }
        public override int EncodedCount { get { return angles; } }

        public override void Decode(float[] enc, float[] output, double[] matrix)
        {
            for (int i = 0; i < angles; ++i) output[i] = WrapDegrees(enc[i]);
        }
    }

    // Shared by rot6d and quat: a fixed number of values per joint, joint-major.
    internal abstract class RotationDecoder : AngleDecoder
    {
        // Below this |cos x| = hypot(R10, R11) a matrix is gimbal-locked (data/rotation.h).
        const double GimbalCosEps = 1e-7;

        readonly int joints;
        protected RotationDecoder(int joints) { this.joints = joints; }
        protected abstract int PerJoint { get; }
        public override int EncodedCount { get { return PerJoint * joints; } }

        // PerJoint values at enc[at ..] -> r, a row-major rotation matrix.
        protected abstract void ToMatrix(float[] enc, int at, double[] r);

        public override void Decode(float[] enc, float[] angles, double[] r) { DecodeAt(enc, 0, angles, 0, r); }

        // EncodedCount values at enc[eo ..] -> 3 angles per joint at angles[ao ..].
        public void DecodeAt(float[] enc, int eo, float[] angles, int ao, double[] r)
        {
            int k = PerJoint;
            for (int j = 0; j < joints; ++j)
            {
                ToMatrix(enc, eo + k * j, r);
                double x, y, z;
                MatrixToUnityEuler(r, out x, out y, out z);
                angles[ao + 3 * j] = Canonical((float)x);
                angles[ao + 3 * j + 1] = Canonical((float)y);
                angles[ao + 3 * j + 2] = Canonical((float)z);
            }
        }

        static float Canonical(float v) { return v <= -180.0f ? 180.0f : v; }

        // R (row-major) -> the canonical triple in degrees: x = atan2(-R12, hypot(R10, R11)) in
        // [-90, 90], y = atan2(R02, R22), z = atan2(R10, R11); at gimbal lock z = 0 and
        // y = atan2(-R20, R00).
        public static void MatrixToUnityEuler(double[] r, out double x, out double y, out double z)
        {
            double cx = Math.Sqrt(r[3] * r[3] + r[4] * r[4]);
            x = Math.Atan2(-r[5], cx);
            if (cx < GimbalCosEps)
            {
                y = Math.Atan2(-r[6], r[0]);
                z = 0.0;
            }
            else
            {
                y = Math.Atan2(r[2], r[8]);
                z = Math.Atan2(r[3], r[4]);
            }
            const double deg = 180.0 / Math.PI;
            x *= deg;
            y = WrapDeg(y * deg);
            z = WrapDeg(z * deg);
        }

        // rotation.h's wrap_deg: atan2 can return -pi, reported as 180.
        static double WrapDeg(double a)
        {
            double r = a % 360.0;
            if (r > 180.0) r -= 360.0;
            if (r <= -180.0) r += 360.0;
            return r;
        }
    }

    internal sealed class Rot6dDecoder : RotationDecoder
    {
        public Rot6dDecoder(int joints) : base(joints) { }
        public override string Name { get { return "rot6d"; } }
        protected override int PerJoint { get { return 6; } }

        // |a1| and the part of a2 orthogonal to it, the two lengths Gram-Schmidt divides by.
        public override double Conditioning(float[] enc, int joint)
        {
            int at = 6 * joint;
            double a1x = enc[at], a1y = enc[at + 1], a1z = enc[at + 2], a2x = enc[at + 3], a2y = enc[at + 4], a2z = enc[at + 5];
            double n1 = Math.Sqrt(a1x * a1x + a1y * a1y + a1z * a1z);
            if (n1 == 0) return 0;
            double d = (a1x * a2x + a1y * a2y + a1z * a2z) / n1;
            double n2 = a2x * a2x + a2y * a2y + a2z * a2z;
            return Math.Min(n1, Math.Sqrt(Math.Max(0, n2 - d * d)));
        }

        // Gram-Schmidt of columns a1 = (R00, R10, R20), a2 = (R01, R11, R21), with the fixed-axis
        // fallbacks of rotation_encoding.h for degenerate input.
        protected override void ToMatrix(float[] enc, int at, double[] r)
        {
            double a1x = enc[at], a1y = enc[at + 1], a1z = enc[at + 2];
            double a2x = enc[at + 3], a2y = enc[at + 4], a2z = enc[at + 5];
            double n1 = Math.Sqrt(a1x * a1x + a1y * a1y + a1z * a1z);
            double b1x, b1y, b1z;
            if (n1 < 1e-12) { b1x = 1; b1y = 0; b1z = 0; }
            else { b1x = a1x / n1; b1y = a1y / n1; b1z = a1z / n1; }
            double d = b1x * a2x + b1y * a2y + b1z * a2z;
            double ux = a2x - d * b1x, uy = a2y - d * b1y, uz = a2z - d * b1z;
            double nu = Math.Sqrt(ux * ux + uy * uy + uz * uz);
            double na2 = Math.Sqrt(a2x * a2x + a2y * a2y + a2z * a2z);
            if (nu <= 1e-12 * na2)
            {
                // The axis least aligned with b1 (lowest index on a tie, as Eigen's minCoeff).
                double ax = Math.Abs(b1x), ay = Math.Abs(b1y), az = Math.Abs(b1z);
                int axis = 0;
                double best = ax;
                if (ay < best) { axis = 1; best = ay; }
                if (az < best) axis = 2;
                double ba = axis == 0 ? b1x : axis == 1 ? b1y : b1z;
                ux = (axis == 0 ? 1 : 0) - ba * b1x;
                uy = (axis == 1 ? 1 : 0) - ba * b1y;
                uz = (axis == 2 ? 1 : 0) - ba * b1z;
                nu = Math.Sqrt(ux * ux + uy * uy + uz * uz);
            }
            double b2x = ux / nu, b2y = uy / nu, b2z = uz / nu;
            double b3x = b1y * b2z - b1z * b2y, b3y = b1z * b2x - b1x * b2z, b3z = b1x * b2y - b1y * b2x;
            r[0] = b1x; r[1] = b2x; r[2] = b3x;
            r[3] = b1y; r[4] = b2y; r[5] = b3y;
            r[6] = b1z; r[7] = b2z; r[8] = b3z;
        }
    }

    internal sealed class QuatDecoder : RotationDecoder
    {
        public QuatDecoder(int joints) : base(joints) { }
        public override string Name { get { return "quat"; } }
        protected override int PerJoint { get { return 4; } }

        public override double Conditioning(float[] enc, int joint)
        {
            int at = 4 * joint;
            double n2 = 0;
            for (int c = 0; c < 4; ++c) n2 += (double)enc[at + c] * enc[at + c];
            return Math.Sqrt(n2);
        }

        // (w, x, y, z), normalised implicitly; |q| < 1e-15 is the identity (rotation.h).
        protected override void ToMatrix(float[] enc, int at, double[] r)
        {
            double w = enc[at], x = enc[at + 1], y = enc[at + 2], z = enc[at + 3];
            double n2 = w * w + x * x + y * y + z * z;
            if (n2 < 1e-15 * 1e-15)
            {
                r[0] = 1; r[1] = 0; r[2] = 0; r[3] = 0; r[4] = 1; r[5] = 0; r[6] = 0; r[7] = 0; r[8] = 1;
                return;
            }
            double s = 2.0 / n2;
            double xx = s * x * x, yy = s * y * y, zz = s * z * z;
            double xy = s * x * y, xz = s * x * z, yz = s * y * z;
            double wx = s * w * x, wy = s * w * y, wz = s * w * z;
            r[0] = 1.0 - (yy + zz); r[1] = xy - wz; r[2] = xz + wy;
            r[3] = xy + wz; r[4] = 1.0 - (xx + zz); r[5] = yz - wx;
            r[6] = xz - wy; r[7] = yz + wx; r[8] = 1.0 - (xx + yy);
        }
    }
}
