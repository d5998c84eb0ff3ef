#pragma once
// The critical region of one active set, from the KKT system of the mpQP (in parameter
// coordinates s scaled to the unit box):
//   lambda(s) = L s + l >= 0 (dual feasibility of the active rows),
//   A_i z(s) <= b_i + B_i s for the inactive rows (primal feasibility), z(s) = K s + k,
//   -1 <= s <= 1.
// Every row carries a tag saying where it comes from, so a facet knows its neighbour active set.
#include <Eigen/Dense>
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::mpqp {

// Tags: 0..m-1 primal row i (inactive constraint i becomes active across the facet);
// m..2m-1 multiplier of active constraint i-m (it leaves the active set across the facet);
// 2m+q: s_q <= 1; 2m+p+q: -s_q <= 1 (box facets, nothing across).
struct RegionRows {
  Eigen::MatrixXd A;  // unit-norm rows
  Eigen::VectorXd b;
  std::vector<int> tags;
  Eigen::MatrixXd K;  // z(s) = K s + k
  Eigen::VectorXd k;
};

// The mpQP with theta = center + diag(halfwidth) s, s in [-1, 1]^p: the tolerances of the solver
// are relative to the box this way, whatever the units of the parameters.
struct ScaledProblem {
  Problem P;  // theta_lb = -1, theta_ub = 1
  Eigen::VectorXd center, halfwidth;
};
ScaledProblem scale_to_unit_box(const Problem& P);

class RegionBuilder {
 public:
  explicit RegionBuilder(const Problem& scaled);
  // False when the unit-norm active rows are linearly dependent (LICQ fails; rank decided by a
  // column-pivoted QR with threshold 1e-10), when a multiplier is
  // identically zero (the row is weakly active on the whole region, which belongs to the set
  // without it) or the row set is empty for a trivial reason (a violated constant row). `active`
  // ascending.
  //
  // Degenerate rows are decided by the lexicographic perturbation b_i/|A_i| -> b_i/|A_i| +
  // eps^(i+1) (eps -> 0+), which makes every optimal active set unique: when rows are linearly
  // dependent right-hand side included (several soft limits of one state after the last move),
  // all of them are tight wherever enough of them are, LICQ fails for the tight set and each
  // independent subset of it has a region with the same law; without a rule those regions
  // overlap. Under the perturbation only one subset is optimal at each point: an inactive row
  // whose slack is identically zero must stay lexicographically feasible, an active row whose
  // multiplier is identically zero must be lexicographically positive.
  bool build(const std::vector<int>& active, RegionRows& out) const;
  int m() const { return m_; }
  int p() const { return p_; }
  bool is_box_tag(int tag) const { return tag >= 2 * m_; }
  const Problem& problem() const { return P_; }

 private:
  // True when the lexicographic sum of coef(a) eps^(S[a]+1) (+ extra_coef eps^(extra+1) when
  // extra >= 0, a row not in S) is positive: its first non-zero coefficient in power order is.
  static bool lex_positive(const std::vector<int>& S, const Eigen::RowVectorXd& coef, int extra,
                           double extra_coef);
  // The steps of build(). The law Z and multipliers Lam of a non-empty S as affine maps of
  // [s, 1, perturbation] (false: a zero row, or LICQ fails).
  bool active_kkt(const std::vector<int>& S, const Eigen::MatrixXd& G, Eigen::MatrixXd& Z,
                  Eigen::MatrixXd& Lam) const;
  // Marks the identically zero multipliers (no row of their own); false when one is negative or
  // not lexicographically positive (the region belongs to another set).
  bool zero_multipliers(const std::vector<int>& S, const Eigen::MatrixXd& Lam,
                        std::vector<char>& zero) const;
  // The region's tagged rows (multipliers, inactive rows, box), unit-norm; false when an
  // identically tight row is not lexicographically feasible or a row is violated everywhere.
  bool region_rows(const std::vector<int>& S, const Eigen::MatrixXd& Z, const Eigen::MatrixXd& Lam,
                   const std::vector<char>& zero_multiplier, RegionRows& out) const;
  const Problem& P_;
  int n_, m_, p_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd G_;  // [F, f]: the linear term g(s) = F s + f as an affine map
};

}  // namespace empc::mpqp
