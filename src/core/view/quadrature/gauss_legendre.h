// Gauss-Legendre rules on [-1, 1], and how many nodes integrate every exponential up to a
// frequency within a tolerance: the one-dimensional building block of a view's quadrature
// (slice_rule.h). Internal.
#pragma once

#include <vector>

namespace fvr::detail {

struct GaussLegendre {
  std::vector<double> nodes, weights;  // nodes ascending
};

// The n-point rule (n >= 1), computed once per n and shared; thread-safe.
const GaussLegendre& gauss_legendre(int n);

// The node count n for which the n-point rule integrates exp(i w x) over [-1, 1] within `eps`
// of the interval's length for every |w| <= omega. Gauss-Legendre resolves w = 2n exactly in
// the limit; the margin above omega / 2 grows like omega^(1/3) with a coefficient that grows
// with the digits asked for. Checked against the rules themselves for omega up to 4000 and eps
// from 1e-2 to 1e-14 (quadrature_test.cpp). Rounded up to one of a few hundred counts below
// 2^16 (at most 3 % more nodes), so that the rules made once serve every view.
int gauss_count(double omega, double eps);

}  // namespace fvr::detail
