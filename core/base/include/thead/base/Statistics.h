#pragma once
// Small statistics shared by the evaluations.

#include <vector>

namespace thead::core {

/// Pearson's correlation of a and b over the indices where both are finite (up to the shorter
/// length); NaN with fewer than two such pairs or without variance.
double pearson(const std::vector<double>& a, const std::vector<double>& b);
/// The mean of the finite values of v; NaN when there is none.
double finiteMean(const std::vector<double>& v);
/// The sample standard deviation of the finite values of v; NaN with fewer than two.
double finiteStandardDeviation(const std::vector<double>& v);

}  // namespace thead::core
