// A hand rig (rigs/*.json, docs/rigs.md) applied to our angles: the C++ rig layer's formulas
// (lib/include/handretarget/rig/rig.h) in double precision, so the C# runtime gives the poses
// `handretarget-predict retarget` writes (tests/unity/rig_parity_test.sh checks every shipped rig).
//
// Load(json) reads and checks a rig file; Apply(angles, poses) maps one row of the layout's Unity
// Euler angles (degrees) to every joint's position and rotation relative to the root and its
// rotation relative to its parent, without allocating. Quaternions are (x, y, z, w) with w >= 0.
using System;
using System.Collections.Generic;

namespace HandRetarget
{
    public sealed class HandRetargetRigException : Exception
    {
        public HandRetargetRigException(string message) : base(message) { }
    }

    // One pose of a rig: arrays sized for it by HandRetargetRig.MakePoses.
    public sealed class HandRetargetRigPoses
    {
        public readonly double[] Position;  // [3 * joints] relative to the root, rig units
        public readonly double[] Rotation;  // [4 * joints] (x, y, z, w) relative to the root
        public readonly double[] Local;     // [4 * joints] (x, y, z, w) relative to the parent
        internal HandRetargetRigPoses(int joints)
        {
            Position = new double[3 * joints];
            Rotation = new double[4 * joints];
            Local = new double[4 * joints];
        }
    }

    public sealed class HandRetargetRig
    {
        const double UnitTolerance = 1e-5, AxisTolerance = 1e-5;
        const int DriveJoint = 0, DrivePalm = 1, DriveParent = 2;
        static readonly string[] FingerTitles = { "Thumb", "Index", "Middle", "Ring", "Pinky" };

        public string Name { get; private set; }
        public bool Right { get; private set; }
        // The rig's coordinates are left-handed (Unity's), not right-handed (glTF's, OpenXR's).
        public bool LeftHanded { get; private set; }
        public int Joints { get { return names.Length; } }
        public string JointName(int i) { return names[i]; }
        public int Parent(int i) { return parent[i]; }

        string[] names;
        int[] parent, drive, source, order;
        double[] localRot, trans, rest;  // [4n] (w, x, y, z), [3n], [4n] (w, x, y, z)
        readonly double[] palmMap = new double[4];
        readonly double[] reference = new double[45];
        readonly double[] q = new double[60];  // per-frame: our 15 joints in the rig, (w, x, y, z)
        int[] fingerSource = new int[5];
        int nAngles;

        // json: a rig file's text; name: for messages. letters: the layout of the angle rows
        // ("TIM", "TIMRP"). HandRetargetRigException naming the file and the joint otherwise.
        public static HandRetargetRig Load(string json, string name, string letters)
        {
            JsonValue root;
            try { root = StrictJson.Parse(json); }
            catch (FormatException e) { throw new HandRetargetRigException(name + ": " + e.Message); }
            var rig = new HandRetargetRig();
            rig.Read(root, name);
            rig.SetLayout(letters, name);
            return rig;
        }

        public HandRetargetRigPoses MakePoses() { return new HandRetargetRigPoses(Joints); }

        static Exception Fail(string where, string what) { return new HandRetargetRigException(where + ": " + what); }

        static double[] Numbers(JsonValue v, int n, string where, string key)
        {
            if (v == null || !v.IsArray || v.Count != n)
                throw Fail(where, key + ": expected an array of " + n + " numbers");
            var o = new double[n];
            for (int i = 0; i < n; ++i)
            {
                if (!v[i].IsNumber || double.IsNaN(v[i].Number) || double.IsInfinity(v[i].Number))
                    throw Fail(where, key + "[" + i + "]: expected a finite number");
                o[i] = v[i].Number;
            }
            return o;
        }

        static string Str(JsonValue o, string key, string where)
        {
            var v = o.Get(key);
            if (v == null || !v.IsString) throw Fail(where, key + ": expected a string");
            return v.String;
        }

        static int DrivingIndex(string s)
        {
            for (int k = 0; k < 15; ++k)
                if (s == FingerTitles[k / 3] + "0" + (char)('1' + k % 3)) return k;
            return -1;
        }

        void Read(JsonValue j, string file)
        {
            if (j == null || !j.IsObject) throw Fail(file, "expected a JSON object");
            if (Str(j, "format", file) != "handretarget-rig") throw Fail(file, "format: expected \"handretarget-rig\"");
            Name = Str(j, "name", file);
            string side = Str(j, "side", file);
            if (side != "left" && side != "right") throw Fail(file, "side: expected \"left\" or \"right\"");
            Right = side == "right";
            var coords = j.Get("coordinates");
            if (coords == null || !coords.IsObject) throw Fail(file, "coordinates: expected an object");
            string handed = Str(coords, "handedness", file + ": coordinates");
            if (handed != "left" && handed != "right") throw Fail(file, "coordinates.handedness: expected \"left\" or \"right\"");
            LeftHanded = handed == "left";
            var axes = j.Get("palm_axes");
            if (axes == null || !axes.IsObject) throw Fail(file, "palm_axes: expected an object");
            double[] back = Numbers(axes.Get("back"), 3, file, "palm_axes.back");
            double[] fingers = Numbers(axes.Get("fingers"), 3, file, "palm_axes.fingers");
            double[] thumb = Numbers(axes.Get("thumb"), 3, file, "palm_axes.thumb");
            double[][] ax = { back, fingers, thumb };
            for (int a = 0; a < 3; ++a)
            {
                if (Math.Abs(Math.Sqrt(Dot(ax[a], ax[a])) - 1.0) > AxisTolerance) throw Fail(file, "palm_axes: not unit vectors");
                for (int b = a + 1; b < 3; ++b)
                    if (Math.Abs(Dot(ax[a], ax[b])) > AxisTolerance) throw Fail(file, "palm_axes: not orthogonal");
            }
            double det = Dot(back, Cross(fingers, thumb));
            if ((det > 0.0) != (side == handed))
                throw Fail(file, "palm_axes describe the other hand in " + handed + "-handed coordinates");
            var refPose = j.Get("reference_pose");
            if (refPose != null)
            {
                if (!refPose.IsObject) throw Fail(file, "reference_pose: expected an object");
                foreach (string key in refPose.Keys)
                {
                    int k = DrivingIndex(key);
                    if (k < 0) throw Fail(file, "reference_pose." + key + ": not one of our joints");
                    double[] e = Numbers(refPose.Get(key), 3, file, "reference_pose." + key);
                    for (int a = 0; a < 3; ++a) reference[3 * k + a] = e[a];
                }
            }
            var joints = j.Get("joints");
            if (joints == null || !joints.IsArray || joints.Count == 0 || joints.Count > 256)
                throw Fail(file, "joints: expected an array of 1..256 joints");
            int n = joints.Count;
            names = new string[n]; parent = new int[n]; drive = new int[n]; source = new int[n];
            localRot = new double[4 * n]; trans = new double[3 * n]; rest = new double[4 * n];
            var parentNames = new string[n];
            var index = new Dictionary<string, int>();
            for (int i = 0; i < n; ++i)
            {
                var e = joints[i];
                if (e == null || !e.IsObject) throw Fail(file + ": joints[" + i + "]", "expected an object");
                names[i] = Str(e, "name", file + ": joints[" + i + "]");
                string where = file + ": joint '" + names[i] + "' (joints[" + i + "])";
                if (index.ContainsKey(names[i])) throw Fail(where, "the name is also joints[" + index[names[i]] + "]'s");
                index[names[i]] = i;
                var p = e.Get("parent");
                if (p == null) throw Fail(where, "parent: missing");
                parentNames[i] = p.Kind == JsonKind.Null ? null : (p.IsString ? p.String : null);
                if (p.Kind != JsonKind.Null && !p.IsString) throw Fail(where, "parent: expected a name or null");
                double[] r = Numbers(e.Get("rotation"), 4, where, "rotation");
                double norm = Math.Sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
                if (Math.Abs(norm - 1.0) > UnitTolerance) throw Fail(where, "rotation: not a unit quaternion");
                localRot[4 * i] = r[3] / norm; localRot[4 * i + 1] = r[0] / norm;
                localRot[4 * i + 2] = r[1] / norm; localRot[4 * i + 3] = r[2] / norm;
                double[] t = Numbers(e.Get("translation"), 3, where, "translation");
                Array.Copy(t, 0, trans, 3 * i, 3);
                string d = Str(e, "drive", where);
                source[i] = -1;
                if (d == "palm") drive[i] = DrivePalm;
                else if (d == "parent") drive[i] = DriveParent;
                else
                {
                    drive[i] = DriveJoint;
                    source[i] = DrivingIndex(d);
                    if (source[i] < 0) throw Fail(where, "drive: \"" + d + "\" is none of our joints");
                }
            }
            int rootIndex = -1;
            for (int i = 0; i < n; ++i)
            {
                string where = file + ": joint '" + names[i] + "' (joints[" + i + "])";
                if (parentNames[i] == null)
                {
                    if (rootIndex >= 0) throw Fail(where, "a second root (no parent)");
                    rootIndex = i;
                    parent[i] = -1;
                    if (drive[i] != DrivePalm) throw Fail(where, "drive: the root's must be \"palm\"");
                    continue;
                }
                int pi;
                if (!index.TryGetValue(parentNames[i], out pi)) throw Fail(where, "parent '" + parentNames[i] + "' is not a joint of the rig");
                parent[i] = pi;
            }
            if (rootIndex < 0) throw Fail(file, "joints: no root");
            // Parents before children; a cycle never reaches the root.
            var state = new int[n];
            var ord = new List<int>();
            var path = new List<int>();
            for (int s = 0; s < n; ++s)
            {
                path.Clear();
                int i = s;
                while (i >= 0 && state[i] == 0) { state[i] = 1; path.Add(i); i = parent[i]; }
                if (i >= 0 && state[i] == 1) throw Fail(file + ": joint '" + names[i] + "' (joints[" + i + "])", "its parents form a cycle back to it");
                for (int k = path.Count - 1; k >= 0; --k) { state[path[k]] = 2; ord.Add(path[k]); }
            }
            order = ord.ToArray();
            // M: our palm frame (mirrored for a right hand) onto the rig's axes; its proper part.
            var m = new double[9];
            for (int r = 0; r < 3; ++r)
            {
                m[3 * r] = Right ? -back[r] : back[r];
                m[3 * r + 1] = fingers[r];
                m[3 * r + 2] = thumb[r];
            }
            double dm = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
            if (dm < 0.0) for (int k = 0; k < 9; ++k) m[k] = -m[k];
            MatrixToQuat(m, palmMap);
            // Bind rotations relative to the root, and the rest offsets.
            var bind = new double[4 * n];
            var tmp = new double[4];
            var refQ = new double[4];
            foreach (int i in order)
            {
                if (parent[i] < 0) { bind[4 * i] = 1.0; }
                else Mul(bind, 4 * parent[i], localRot, 4 * i, bind, 4 * i);
                Normalize(bind, 4 * i);
                switch (drive[i])
                {
                    case DriveJoint:
                        EulerToQuat(reference[3 * source[i]], reference[3 * source[i] + 1], reference[3 * source[i] + 2], tmp, 0);
                        ToRig(tmp, 0, refQ, 0);
                        refQ[1] = -refQ[1]; refQ[2] = -refQ[2]; refQ[3] = -refQ[3];
                        Mul(refQ, 0, bind, 4 * i, rest, 4 * i);
                        Normalize(rest, 4 * i);
                        break;
                    case DrivePalm:
                        Array.Copy(bind, 4 * i, rest, 4 * i, 4);
                        break;
                    default:
                        if (parent[i] < 0) throw Fail(file + ": joint '" + names[i] + "'", "drive \"parent\" on the root");
                        Array.Copy(localRot, 4 * i, rest, 4 * i, 4);
                        break;
                }
            }
        }

        void SetLayout(string letters, string file)
        {
            const string all = "TIMRP";
            for (int f = 0; f < 5; ++f) fingerSource[f] = -1;
            int prev = -1;
            for (int i = 0; i < letters.Length; ++i)
            {
                int f = all.IndexOf(letters[i]);
                if (f <= prev) throw Fail(file, "layout '" + letters + "': expected a subsequence of TIMRP");
                prev = f;
                fingerSource[f] = 9 * i;
            }
            nAngles = 9 * letters.Length;
            // A missing middle, ring or pinky: the nearest present one of the three, middle first.
            var copy = (int[])fingerSource.Clone();
            for (int f = 2; f <= 4; ++f)
            {
                if (copy[f] >= 0) continue;
                foreach (int g in new[] { f - 1, f + 1, f - 2, f + 2 })
                    if (g >= 2 && g <= 4 && fingerSource[g] >= 0) { copy[f] = fingerSource[g]; break; }
            }
            fingerSource = copy;
        }

        // angles: the layout's Unity Euler degrees (one row). Allocates nothing.
        public void Apply(double[] angles, HandRetargetRigPoses poses)
        {
            if (angles == null || angles.Length < nAngles) throw new ArgumentException("angles: expected " + nAngles + " values");
            for (int f = 0; f < 5; ++f)
            {
                int s = fingerSource[f];
                for (int k = 0; k < 3; ++k)
                {
                    int o = 4 * (3 * f + k);
                    if (s >= 0) EulerToQuat(angles[s + 3 * k], angles[s + 3 * k + 1], angles[s + 3 * k + 2], q, o);
                    else { q[o] = 1.0; q[o + 1] = q[o + 2] = q[o + 3] = 0.0; }
                    ToRig(q, o, q, o);
                }
            }
            double[] pos = poses.Position, rot = poses.Rotation, loc = poses.Local;
            foreach (int i in order)
            {
                int p = parent[i];
                if (p < 0)
                {
                    pos[3 * i] = pos[3 * i + 1] = pos[3 * i + 2] = 0.0;
                    rot[4 * i] = rot[4 * i + 1] = rot[4 * i + 2] = 0.0; rot[4 * i + 3] = 1.0;
                    loc[4 * i] = localRot[4 * i + 1]; loc[4 * i + 1] = localRot[4 * i + 2];
                    loc[4 * i + 2] = localRot[4 * i + 3]; loc[4 * i + 3] = localRot[4 * i];
                    Canonical(loc, 4 * i);
                    continue;
                }
                // pos_i = pos_p + rot_p * t_i (rot stored x, y, z, w)
                double w = rot[4 * p + 3], x = rot[4 * p], y = rot[4 * p + 1], z = rot[4 * p + 2];
                double tx = trans[3 * i], ty = trans[3 * i + 1], tz = trans[3 * i + 2];
                double cx = 2.0 * (y * tz - z * ty), cy = 2.0 * (z * tx - x * tz), cz = 2.0 * (x * ty - y * tx);
                pos[3 * i] = pos[3 * p] + tx + w * cx + (y * cz - z * cy);
                pos[3 * i + 1] = pos[3 * p + 1] + ty + w * cy + (z * cx - x * cz);
                pos[3 * i + 2] = pos[3 * p + 2] + tz + w * cz + (x * cy - y * cx);
                double gw, gx, gy, gz;
                if (drive[i] == DriveJoint) MulRaw(q, 4 * source[i], rest, 4 * i, out gw, out gx, out gy, out gz);
                else if (drive[i] == DrivePalm) { gw = rest[4 * i]; gx = rest[4 * i + 1]; gy = rest[4 * i + 2]; gz = rest[4 * i + 3]; }
                else
                {
                    double rw = rest[4 * i], rx = rest[4 * i + 1], ry = rest[4 * i + 2], rz = rest[4 * i + 3];
                    gw = w * rw - x * rx - y * ry - z * rz;
                    gx = w * rx + x * rw + y * rz - z * ry;
                    gy = w * ry - x * rz + y * rw + z * rx;
                    gz = w * rz + x * ry - y * rx + z * rw;
                }
                double n = Math.Sqrt(gw * gw + gx * gx + gy * gy + gz * gz);
                gw /= n; gx /= n; gy /= n; gz /= n;
                if (gw < 0.0) { gw = -gw; gx = -gx; gy = -gy; gz = -gz; }
                rot[4 * i] = gx; rot[4 * i + 1] = gy; rot[4 * i + 2] = gz; rot[4 * i + 3] = gw;
                // local = conj(rot_p) * rot_i
                double lw = w * gw + x * gx + y * gy + z * gz;
                double lx = w * gx - x * gw - y * gz + z * gy;
                double ly = w * gy + x * gz - y * gw - z * gx;
                double lz = w * gz - x * gy + y * gx - z * gw;
                double ln = Math.Sqrt(lw * lw + lx * lx + ly * ly + lz * lz);
                if (lw < 0.0) ln = -ln;
                loc[4 * i] = lx / ln; loc[4 * i + 1] = ly / ln; loc[4 * i + 2] = lz / ln; loc[4 * i + 3] = lw / ln;
            }
        }

        // Our rotation (w, x, y, z) at a[o] -> the rig's, at b[ob]: mirrored for a right hand, then m q m^-1.
        void ToRig(double[] a, int o, double[] b, int ob)
        {
            double w = a[o], x = a[o + 1], y = a[o + 2], z = a[o + 3];
            if (Right) { y = -y; z = -z; }
            double mw = palmMap[0], mx = palmMap[1], my = palmMap[2], mz = palmMap[3];
            // t = m * q
            double tw = mw * w - mx * x - my * y - mz * z;
            double tx = mw * x + mx * w + my * z - mz * y;
            double ty = mw * y - mx * z + my * w + mz * x;
            double tz = mw * z + mx * y - my * x + mz * w;
            // t * conj(m)
            b[ob] = tw * mw + tx * mx + ty * my + tz * mz;
            b[ob + 1] = -tw * mx + tx * mw - ty * mz + tz * my;
            b[ob + 2] = -tw * my + tx * mz + ty * mw - tz * mx;
            b[ob + 3] = -tw * mz - tx * my + ty * mx + tz * mw;
        }

        // Unity's Quaternion.Euler: q = qy * qx * qz, (w, x, y, z) at o.
        static void EulerToQuat(double xd, double yd, double zd, double[] o, int at)
        {
            double hx = 0.5 * xd * Math.PI / 180.0, hy = 0.5 * yd * Math.PI / 180.0, hz = 0.5 * zd * Math.PI / 180.0;
            double cx = Math.Cos(hx), sx = Math.Sin(hx), cy = Math.Cos(hy), sy = Math.Sin(hy), cz = Math.Cos(hz), sz = Math.Sin(hz);
            o[at] = cy * cx * cz + sy * sx * sz;
            o[at + 1] = cy * sx * cz + sy * cx * sz;
            o[at + 2] = sy * cx * cz - cy * sx * sz;
            o[at + 3] = cy * cx * sz - sy * sx * cz;
        }

        static void MulRaw(double[] a, int ia, double[] b, int ib, out double w, out double x, out double y, out double z)
        {
            double aw = a[ia], ax = a[ia + 1], ay = a[ia + 2], az = a[ia + 3];
            double bw = b[ib], bx = b[ib + 1], by = b[ib + 2], bz = b[ib + 3];
            w = aw * bw - ax * bx - ay * by - az * bz;
            x = aw * bx + ax * bw + ay * bz - az * by;
            y = aw * by - ax * bz + ay * bw + az * bx;
            z = aw * bz + ax * by - ay * bx + az * bw;
        }

        static void Mul(double[] a, int ia, double[] b, int ib, double[] o, int io)
        {
            double w, x, y, z;
            MulRaw(a, ia, b, ib, out w, out x, out y, out z);
            o[io] = w; o[io + 1] = x; o[io + 2] = y; o[io + 3] = z;
        }

        static void Normalize(double[] a, int i)
        {
            double n = Math.Sqrt(a[i] * a[i] + a[i + 1] * a[i + 1] + a[i + 2] * a[i + 2] + a[i + 3] * a[i + 3]);
            for (int k = 0; k < 4; ++k) a[i + k] /= n;
        }

        // (x, y, z, w) at i: w >= 0.
        static void Canonical(double[] a, int i)
        {
            if (a[i + 3] < 0.0) for (int k = 0; k < 4; ++k) a[i + k] = -a[i + k];
        }

        static double Dot(double[] a, double[] b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
        static double[] Cross(double[] a, double[] b)
        {
            return new[] { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
        }

        // Row-major rotation matrix -> unit (w, x, y, z) with w >= 0 (Shepperd, as data/rotation.h).
        static void MatrixToQuat(double[] r, double[] o)
        {
            double t = r[0] + r[4] + r[8];
            double w, x, y, z;
            if (t >= r[0] && t >= r[4] && t >= r[8])
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1.0 + t, 0.0));
                w = 0.25 * s; x = (r[7] - r[5]) / s; y = (r[2] - r[6]) / s; z = (r[3] - r[1]) / s;
            }
            else if (r[0] >= r[4] && r[0] >= r[8])
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1.0 + r[0] - r[4] - r[8], 0.0));
                w = (r[7] - r[5]) / s; x = 0.25 * s; y = (r[1] + r[3]) / s; z = (r[2] + r[6]) / s;
            }
            else if (r[4] >= r[8])
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1.0 - r[0] + r[4] - r[8], 0.0));
                w = (r[2] - r[6]) / s; x = (r[1] + r[3]) / s; y = 0.25 * s; z = (r[5] + r[7]) / s;
            }
            else
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1.0 - r[0] - r[4] + r[8], 0.0));
                w = (r[3] - r[1]) / s; x = (r[2] + r[6]) / s; y = (r[5] + r[7]) / s; z = 0.25 * s;
            }
            double n = Math.Sqrt(w * w + x * x + y * y + z * z);
            if (w < 0.0) n = -n;
            o[0] = w / n; o[1] = x / n; o[2] = y / n; o[3] = z / n;
        }
    }
}
