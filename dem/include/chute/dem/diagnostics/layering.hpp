#pragma once
// Layering index (paper, sec. 5, Fig. layer_index):
//   I_L = (1/n) sum_i Y(<phi>_i - phi_i^min - 0.05),  Y the Heaviside function.
// Our reading of the definition, applied to the exact-slab profile phi_z (profiles.hpp):
//  - layer i is the slab [i D, (i+1) D) above the base; <phi>_i is the mean of phi_z over the
//    cells whose centres lie in it and phi_i^min their minimum;
//  - the layer touching the base (i = 0) is left out: a flat base forces phi(z) -> 0 at z -> 0
//    for ANY packing, so that layer would always count as layered;
//  - "within the flow" means layers whose top lies below z_95, the height under which 95 % of
//    the grain volume lies: the free-surface drop and the dilute saltation tail are not layers.
//  n is the number of layers kept; with n = 0 the index is NaN.
#include <vector>

namespace chute::dem::diag {

struct Layering {
  double index = 0;
  int layers = 0;
  double z95 = 0;
};

/// `z`: cell centres (uniform spacing dz from 0); `phi_z`: the profile; `threshold`: 0.05.
Layering layering_index(const std::vector<double>& z, const std::vector<double>& phi_z,
                        double dz, double threshold = 0.05);

} // namespace chute::dem::diag
