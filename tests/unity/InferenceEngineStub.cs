// Stand-in for the public API of com.unity.ai.inference 2.2-2.4 (assembly Unity.InferenceEngine,
// namespace Unity.InferenceEngine; the package was called Sentis, namespace Unity.Sentis, up to
// 2.1) that the package's "Sentis" sample uses: ModelAsset, ModelLoader, Worker, Tensor<float>,
// TensorShape, BackendType. Signatures as in the package's Runtime/Core sources. Compile-only:
// nothing here runs a model. Compiled against UnityEngineStub.cs.
using System;
using UnityEngine;

namespace Unity.InferenceEngine
{
    public class ModelAsset : ScriptableObject { }
    public class Model { }

    public static class ModelLoader
    {
        public static Model Load(ModelAsset modelAsset) { return new Model(); }
        public static Model Load(string path) { return new Model(); }
    }

    [Flags] public enum DeviceType { GPU = 1 << 8, CPU = 1 << 9 }
    public enum BackendType { GPUCompute = 0 | DeviceType.GPU, GPUPixel = 1 | DeviceType.GPU, CPU = 0 | DeviceType.CPU }

    public struct TensorShape
    {
        public TensorShape(int d0) { }
        public TensorShape(int d0, int d1) { }
        public TensorShape(int d0, int d1, int d2) { }
        public TensorShape(int d0, int d1, int d2, int d3) { }
        public int rank { get { return 0; } }
        public int length { get { return 0; } }
    }

    public abstract class Tensor : IDisposable
    {
        public TensorShape shape { get { return new TensorShape(); } }
        public int count { get { return 0; } }
        public void CompleteAllPendingOperations() { }
        public void Dispose() { }
    }

    public class Tensor<T> : Tensor where T : struct
    {
        public Tensor(TensorShape shape, T[] srcData, int dataStartIndex = 0) { }
        public Tensor(TensorShape shape, bool clearOnInit = true) { }
        public void Upload(T[] srcData) { }
        public T[] DownloadToArray() { return new T[0]; }
        public Tensor<T> ReadbackAndClone() { return this; }
        public T this[int d0] { get { return default(T); } set { } }
    }

    public class Worker : IDisposable
    {
        public Worker(Model model, BackendType backendType) { }
        public Worker(Model model, DeviceType deviceType) { }
        public void SetInput(string name, Tensor input) { }
        public void Schedule() { }
        public void Schedule(Tensor input) { }
        public void Schedule(params Tensor[] inputs) { }
        public Tensor PeekOutput() { return null; }
        public Tensor PeekOutput(int index) { return null; }
        public Tensor PeekOutput(string name) { return null; }
        public void Dispose() { }
    }
}
