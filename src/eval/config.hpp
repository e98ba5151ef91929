#pragma once
// Private: the options of an evaluation that decide its rows, as JSON, and how two such records differ.
// RunEvaluation's config.json and the data generator's dataset.json are made of them.

#include <nlohmann/json.hpp>
#include <string>

#include "vhgrasp/eval/evaluation.hpp"

namespace vhgrasp::eval::internal {

/// Every option of o that changes a scene's candidates or labels (the pipeline's, the ground truth's).
nlohmann::ordered_json RowOptionsJson(const Evaluator::Options& o);

/// "\"key\" A there, B here" for every top-level key whose values differ (the folder's value first), joined
/// by ", "; empty when none does or `there` is not an object.
std::string DescribeDifferences(const nlohmann::json& there, const nlohmann::ordered_json& here);

}  // namespace vhgrasp::eval::internal
