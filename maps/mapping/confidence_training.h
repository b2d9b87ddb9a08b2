// Fitting the confidence models (offline, vloc-map calibrate): libvloc only
// evaluates them (sdk/src/confidence).
#ifndef VLOC_MAPPING_CONFIDENCE_TRAINING_H_
#define VLOC_MAPPING_CONFIDENCE_TRAINING_H_

#include <vector>

#include "confidence/confidence.h"

namespace vloc {

// L2-regularised logistic regression by Newton's method (IRLS) on standardised
// features; the returned weights apply to the raw features.
LinearModel FitLogistic(const std::vector<std::vector<double>>& x, const std::vector<int>& y,
                        double l2 = 1.0);
// Ridge regression, same conventions.
LinearModel FitLinear(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
                      double l2 = 1.0);

}  // namespace vloc

#endif  // VLOC_MAPPING_CONFIDENCE_TRAINING_H_
