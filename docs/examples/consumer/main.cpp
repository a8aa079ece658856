// handretarget-consumer: load a model file and turn glove inputs into joint angles with the
// installed library (docs/prediction.md walks through it).
//
//   handretarget-consumer MODEL.hrm [thumb_closure index_closure middle_closure thumb_abduction]
//
// Prints the model summary and one line per joint with its x, y, z Euler angles in degrees
// (relative to the palm, ready for Quaternion.Euler). Exits 1 with a message on a bad model file.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include <handretarget/serve/predictor.h>
#include <handretarget/serve/protocol.h>

namespace hr = handretarget;

int main(int argc, char** argv) {
  if (argc != 2 && argc != 6) {
    std::fprintf(stderr, "usage: %s MODEL.hrm [thumb_closure index_closure middle_closure thumb_abduction]\n", argv[0]);
    return 2;
  }
  try {
    // Loading checks the whole file (magic, version, checksum, shapes) and throws on any fault.
    const hr::Predictor predictor = hr::Predictor::from_file(argv[1]);
    std::printf("model: %s\n", predictor.summary().c_str());

    hr::RequestInputs in{0.25f, 0.5f, 0.75f, 0.125f};
    if (argc == 6) {
      for (int i = 0; i < 4; ++i) in[static_cast<std::size_t>(i)] = std::strtof(argv[2 + i], nullptr);
    }
    // The server's input policy: clamp to [0, 1], replace NaN/Inf by the last valid value.
    hr::InputSanitizer sanitizer;
    sanitizer.apply(in);

    // One Stream per caller (thread, connection, glove): it owns the scratch memory and, for
    // models with temporal context, the input history. predict() allocates nothing.
    hr::Predictor::Stream stream = predictor.make_stream();
    std::vector<float> angles(static_cast<std::size_t>(predictor.n_angles()));
    stream.predict(in.data(), angles.data());

    const std::vector<std::string> joints = predictor.layout().joint_names();
    for (std::size_t j = 0; j < joints.size(); ++j) {
      std::printf("%-10s x %8.3f  y %8.3f  z %8.3f\n", joints[j].c_str(), angles[3 * j], angles[3 * j + 1],
                  angles[3 * j + 2]);
    }

    // The Predictor is shared between threads; each has its own Stream. Both must agree with
    // the batch call, which runs the same float path.
    std::vector<float> other(angles.size());
    std::thread t([&] {
      hr::Predictor::Stream s = predictor.make_stream();
      s.predict(in.data(), other.data());
    });
    t.join();
    Eigen::MatrixXd batch(1, 4);
    for (int i = 0; i < 4; ++i) batch(0, i) = in[static_cast<std::size_t>(i)];
    const Eigen::MatrixXd b = predictor.predict_batch(batch);
    bool agree = true;
    for (std::size_t a = 0; a < angles.size(); ++a) {
      agree = agree && std::isfinite(angles[a]) && other[a] == angles[a] &&
              static_cast<float>(b(0, static_cast<Eigen::Index>(a))) == angles[a];
    }
    std::printf("%d angles; stream, second thread and batch %s\n", predictor.n_angles(), agree ? "agree" : "DISAGREE");
    return agree ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "handretarget-consumer: %s\n", e.what());
    return 1;
  }
}
