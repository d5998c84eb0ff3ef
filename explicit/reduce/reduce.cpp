#include "explicit/reduce/reduce.hpp"

#include <cmath>
#include <map>
#include <string>

#include "common/error.hpp"
#include "explicit/reduce/merge_regions.hpp"

namespace empc::expl {

namespace {

// max over the box of |K_j theta + k_j|, per row.
Eigen::VectorXd max_abs_over_box(const Eigen::MatrixXd& K, const Eigen::VectorXd& k,
                                 const Eigen::VectorXd& c, const Eigen::VectorXd& r) {
  return (K * c + k).cwiseAbs() + K.cwiseAbs() * r;
}

std::string where(const mpqp::Partition& partition) {
  return "partition '" + (partition.name.empty() ? std::string("(unnamed)") : partition.name) + "'";
}

}  // namespace

Eigen::VectorXd max_law_difference(const ExplicitLaw& a, const ExplicitLaw& b,
                                   const Eigen::VectorXd& theta_lb,
                                   const Eigen::VectorXd& theta_ub) {
  const Eigen::VectorXd c = 0.5 * (theta_lb + theta_ub), r = 0.5 * (theta_ub - theta_lb);
  return max_abs_over_box(a.K - b.K, a.k - b.k, c, r);
}

namespace {

void check_box(const mpqp::Partition& partition, int nu) {
  const int p = static_cast<int>(partition.theta_lb.size());
  if (p == 0 || partition.theta_ub.size() != p ||
      !(partition.theta_lb.array() < partition.theta_ub.array()).all() ||
      !partition.theta_lb.allFinite() || !partition.theta_ub.allFinite())
    throw InputError(where(partition) + ": key 'theta_lb'/'theta_ub': expected a bounded box " +
                     "with theta_lb < theta_ub");
  if (nu <= 0) throw InputError(where(partition) + ": expected at least one first-move output");
}

// Each region's first-move law (the first nu rows of its K, k), checked for size; the largest
// |u_j| over the box among them goes into out.output_scale (the law rule is relative to it).
std::vector<ExplicitLaw> first_moves(const mpqp::Partition& partition, int nu,
                                     ReducedPartition& out) {
  const int p = static_cast<int>(partition.theta_lb.size());
  const Eigen::VectorXd c = 0.5 * (out.theta_lb + out.theta_ub);
  const Eigen::VectorXd r = 0.5 * (out.theta_ub - out.theta_lb);
  const int n = static_cast<int>(partition.regions.size());
  std::vector<ExplicitLaw> first(n);
  out.output_scale = Eigen::VectorXd::Zero(nu);
  for (int i = 0; i < n; ++i) {
    const mpqp::Region& reg = partition.regions[i];
    const std::string at = where(partition) + ": region " + std::to_string(i);
    if (reg.K.rows() < nu || reg.K.cols() != p || reg.k.size() != reg.K.rows())
      throw InputError(at + ": key 'K'/'k': expected at least " + std::to_string(nu) +
                       " rows over " + std::to_string(p) + " parameters");
    if (reg.Ath.cols() != p || reg.bth.size() != reg.Ath.rows())
      throw InputError(at + ": key 'Ath'/'bth': expected rows over " + std::to_string(p) +
                       " parameters");
    first[i].K = reg.K.topRows(nu);
    first[i].k = reg.k.head(nu);
    out.output_scale = out.output_scale.cwiseMax(max_abs_over_box(first[i].K, first[i].k, c, r));
  }
  return first;
}

// The laws deduplicated into out.laws, out.law_regions and out.region_law: a law equal (within
// tol per output over the whole box) to an earlier representative takes the lowest such one.
void deduplicate(const std::vector<ExplicitLaw>& first, const Eigen::VectorXd& tol,
                 ReducedPartition& out) {
  const int p = static_cast<int>(out.theta_lb.size());
  const int nu = static_cast<int>(tol.size());
  const Eigen::VectorXd c = 0.5 * (out.theta_lb + out.theta_ub);
  const Eigen::VectorXd r = 0.5 * (out.theta_ub - out.theta_lb);
  // Representatives indexed by their first output at the box centre: equal laws differ there by
  // at most tol_0, so only that window needs the full comparison.
  std::multimap<double, int> by_centre_value;
  auto within = [&](const ExplicitLaw& a, const ExplicitLaw& b) {
    for (int j = 0; j < nu; ++j) {
      double at_centre = a.k(j) - b.k(j), spread = 0;
      for (int q = 0; q < p; ++q) {
        const double d = a.K(j, q) - b.K(j, q);
        at_centre += d * c(q);
        spread += std::abs(d) * r(q);
      }
      if (std::abs(at_centre) + spread > tol(j)) return false;
    }
    return true;
  };
  const int n = static_cast<int>(first.size());
  out.region_law.resize(n);
  for (int i = 0; i < n; ++i) {
    const double key = first[i].K.row(0).dot(c) + first[i].k(0);
    int found = -1;
    for (auto it = by_centre_value.lower_bound(key - tol(0));
         it != by_centre_value.end() && it->first <= key + tol(0); ++it)
      if (within(first[i], out.laws[it->second]) && (found < 0 || it->second < found))
        found = it->second;
    if (found < 0) {
      found = static_cast<int>(out.laws.size());
      out.laws.push_back(first[i]);
      out.law_regions.emplace_back();
      by_centre_value.emplace(key, found);
    }
    out.law_regions[found].push_back(i);
    out.region_law[i] = found;
  }
}

// The regions to locate: each region as it is, or (merge) the convex unions of same-law regions.
void located_regions(const mpqp::Partition& partition, bool merge, ReducedPartition& out) {
  const int n = static_cast<int>(partition.regions.size());
  out.located_of.resize(n);
  if (!merge) {
    out.regions.resize(n);
    for (int i = 0; i < n; ++i) {
      out.regions[i] = {partition.regions[i].Ath, partition.regions[i].bth, out.region_law[i]};
      out.located_of[i] = i;
    }
    return;
  }
  std::vector<Eigen::MatrixXd> As(n);
  std::vector<Eigen::VectorXd> bs(n);
  for (int i = 0; i < n; ++i) {
    As[i] = partition.regions[i].Ath;
    bs[i] = partition.regions[i].bth;
  }
  for (MergePiece& piece : merge_regions(As, bs, out.region_law, out.theta_lb, out.theta_ub)) {
    for (int member : piece.members) out.located_of[member] = static_cast<int>(out.regions.size());
    out.regions.push_back({std::move(piece.A), std::move(piece.b), piece.law});
  }
}

}  // namespace

ReducedPartition reduce_partition(const mpqp::Partition& partition, int nu,
                                  const ReduceOptions& options) {
  check_box(partition, nu);
  ReducedPartition out;
  out.theta_lb = partition.theta_lb;
  out.theta_ub = partition.theta_ub;
  const std::vector<ExplicitLaw> first = first_moves(partition, nu, out);
  const Eigen::VectorXd tol =
      (options.law_rel_tol * out.output_scale).cwiseMin(options.law_abs_tol);
  deduplicate(first, tol, out);
  located_regions(partition, options.merge, out);
  return out;
}

}  // namespace empc::expl
