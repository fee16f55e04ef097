#pragma once
// Small statistics shared by the evaluations.

#include <vector>

namespace thead::core {

/// Pearson's correlation of a and b over the indices where both are finite (up to the shorter
/// length); NaN with fewer than two such pairs or without variance.
double pearson(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace thead::core
