// vloc-eval --sequence: scores a tracked run (vloc-localize --sequence) frame by
// frame in timestamp order: accuracy over all frames, frame-to-frame jitter,
// the worst error per tracker state, recovery after each kidnap, time per state
// and per localisation path, and accuracy per sequence_details.txt kind.
#ifndef VLOC_TOOLS_EVAL_SEQUENCE_H_
#define VLOC_TOOLS_EVAL_SEQUENCE_H_

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "common/pose.h"
#include "mapping/kapture.h"

namespace vloc {

// Linear interpolation between order statistics (numpy's default): with the
// values sorted, p(q) = v[i] + f (v[i+1] - v[i]) where (n-1) q = i + f.
// NaN for an empty list.
double Percentile(std::vector<double> values, double q);

// `split_dir` is the query split (where sequence_details.txt is looked for),
// `gt` its ground truth, `est` the poses by the name in the --est file, and
// `jsonl` vloc-localize's --jsonl file (empty: none). Throws tools::ToolError on
// bad input: a pose or JSONL line for a frame the ground truth lacks, a
// malformed line. Warnings (a "lost" frame with a pose, ...) go to stderr.
nlohmann::ordered_json EvaluateSequence(const std::string& split_dir, const ImageDataset& gt,
                                        const std::map<std::string, Pose>& est,
                                        const std::string& jsonl);

// The report as a text table on stdout.
void PrintSequenceReport(const nlohmann::ordered_json& report);

}  // namespace vloc

#endif  // VLOC_TOOLS_EVAL_SEQUENCE_H_
