#pragma once
// Skewness of the instantaneous depth-integrated profile phi(y) (paper, sec. 5, eq. for S):
//   mu = int phi y dy / int phi dy,  S = [int phi (y-mu)^3 dy / int phi dy]
//                                        / [int phi (y-mu)^2 dy / int phi dy]^(3/2),
// the integrals taken as midpoint sums over the phi_y slabs (cell centres y_j). Only defined
// between side walls (NaN when periodic in y: no origin for the asymmetry).
#include <vector>

namespace chute::dem::diag {

double skewness(const std::vector<double>& y, const std::vector<double>& phi);

} // namespace chute::dem::diag
