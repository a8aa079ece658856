// Ensembles of independently trained models, averaged in rotation space.
//
// The members' predictions are averaged per joint as rotations, not as Euler triples: the
// chordal L2 mean of rotations R_1..R_K is the rotation nearest (Frobenius norm) to their
// arithmetic mean M = (R_1 + ... + R_K) / K, i.e. the orthogonal polar factor of M, from the SVD
// M = U S V^T as U diag(1, 1, det(U V^T)) V^T (the det term keeps it a rotation, not a
// reflection). Averaging Euler triples instead fails where the logged triples jump (near
// x = 90 degrees, docs/rotations.md): the mean of (89, 0, 0) and (89, 180, 180) is no pose of
// either.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/csv.h"
#include "handretarget/data/hand_layout.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/trainer.h"

namespace handretarget {

// The chordal L2 mean. ShapeError when rotations is empty. When M has rank < 2 (the rotations
// cancel, e.g. two rotations 180 degrees apart about one axis) the mean is not unique and this
// returns one of the nearest rotations.
Eigen::Matrix3d chordal_mean(const std::vector<Eigen::Matrix3d>& rotations);

// member_angles: K predictions [N, layout.n_angles()] in degrees (Unity Euler triples, joint-major)
// -> [N, n_angles]: per row and joint the chordal mean as the canonical Unity triple
// (matrix_to_unity_euler). ShapeError when K = 0 or a shape differs.
Eigen::MatrixXd chordal_mean_angles(const HandLayout& layout, const std::vector<Eigen::MatrixXd>& member_angles);

// Evaluates the chordal-mean ensemble of the models on every row of the recordings (filtered
// only when zscore_threshold > 0), as evaluate_model does one model (trainer.h), plus
// "ensemble_members". test_mse / test_wmse are the ensemble's angles re-encoded with the first
// member's encoding and scaler (members trained on the same rows share them). ConfigError naming
// the file when a member's fingers or context differ from the first's; names[i] names models[i].
EvalReport ensemble_evaluation_report(const std::vector<const TrainedModel*>& models,
                                      const std::vector<std::string>& names, const std::vector<Recording>& recordings,
                                      double zscore_threshold = 0.0);
// ensemble_evaluation_report(...).to_json(the first member's layout).
nlohmann::json evaluate_ensemble(const std::vector<const TrainedModel*>& models, const std::vector<std::string>& names,
                                 const std::vector<Recording>& recordings, double zscore_threshold = 0.0);

}  // namespace handretarget
