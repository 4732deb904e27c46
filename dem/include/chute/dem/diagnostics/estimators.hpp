#pragma once
// Standard errors of the run's scalars.
//  - Means of per-sample series: block averaging (statistics.hpp, Flyvbjerg & Petersen 1989).
//  - Functions of several means (ratios, Fr, the balance residual, |mean slip|): the delta
//    method, block-averaging the linearised series sum_q dg/dm_q (s_q,k - m_q).
//  - Scalars read off the averaged fields (max phi, max vorticity, I_L, T_b): a delete-one
//    jackknife over the 8-16 contiguous blocks the window's samples are kept in.
#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "chute/dem/diagnostics/coarse_graining.hpp"
#include "chute/runfile/summary.hpp"

namespace chute::dem::diag {

using Series = std::map<std::string, std::vector<double>>;

/// Sums of one contiguous block of samples (only the block-tracked quantities).
struct Block {
  std::size_t samples = 0;
  Sums sums;
};

runfile::Scalar mean_of(const std::vector<double>& x);
runfile::Scalar ratio_of(const std::vector<double>& a, const std::vector<double>& b);
/// g(means of the series) with a delta-method error.
runfile::Scalar function_of_means(const std::vector<const std::vector<double>*>& series,
                                  const std::function<double(const std::vector<double>&)>& g);
/// Standard deviation of a series, with the error of the std from block-averaging (x - mean)^2.
runfile::Scalar std_of(const std::vector<double>& x);
/// est(total) with a delete-one jackknife error over the blocks (NaN error with < 2 blocks).
runfile::Scalar jackknife(const Sums& total, std::size_t samples, const std::vector<Block>& blocks,
                          const std::function<double(const Sums&, std::size_t)>& est);

/// a += s * b over the keys of b (keys of b missing in a are created).
void add_sums(Sums& a, const Sums& b, double s = 1.0);
/// Rounds every value to the nearest float32 (kept as double); values beyond float32's range
/// stay as they are. A completed block's sums, so the checkpoint can store them as float32.
void round_to_float(Sums& s);

} // namespace chute::dem::diag
