#pragma once
// A small dense linear program over a box, for explicit/'s point-location tree, its lattice
// leaves, same-law merging and the synthetic partitions:
//   maximize c'x  subject to  G x <= h,  lb <= x <= ub   (lb, ub finite).
// Sizes are those of one critical region: a few to ~10 variables, tens of rows. It is a
// two-phase dictionary simplex (Chvatal's form, Dantzig pricing with Bland's rule after a run of
// degenerate pivots, the largest pivot among tied ratios), allocation-free once warmed up, so one
// object per thread can be reused for millions of calls. An optimum is confirmed by the reduced
// costs of its basis factored afresh from the rows (an n x n LU), since the dictionary, updated
// in place, can lose them on a degenerate sliver cell; its point is checked against the rows.
// Tolerances are absolute (mpqp/tolerances.hpp, kDenseLp*) and assume the rows are scaled to unit
// norm over a box of unit size (the tree works in such coordinates). When to use it: many cold LPs
// over small boxed cells, each starting from no feasible point. \sa solve_lp (mpqp/lp.hpp): the
// solver's LP, an active-set simplex on the inequality form
//      without bounds, started from a feasible point and warm-started from a working set;
//      exact_max_compare (mpqp/exact_lp.hpp): CGAL's exact LP, the referee when double
//      rounding is in doubt.
#include <vector>

namespace empc::mpqp {

enum class DenseLpStatus { optimal, infeasible, failed };

struct DenseLpResult {
  DenseLpStatus status = DenseLpStatus::failed;
  double value = 0;  // c'x at the optimum
};

class DenseLp {
 public:
  // Starts a new problem with n variables and box bounds lb, ub (arrays of n).
  void reset(int n, const double* lb, const double* ub);
  // Adds the row a'x <= b (a has n entries).
  void add_row(const double* a, double b);
  int rows() const { return m_; }
  // Maximizes c'x; the optimal point is available from x() afterwards.
  DenseLpResult maximize(const double* c);
  const std::vector<double>& x() const { return x_; }

 private:
  enum class Phase1 { feasible, infeasible, failed };
  // The steps of maximize: the starting dictionary, phase 1 (a feasible basis), the artificial
  // column dropped, phase 2's objective, and the optimum read off and checked against the rows.
  void load_dictionary();
  Phase1 phase_one();
  void drop_artificial();
  void set_objective(const double* c);
  bool read_point();
  bool feasible(const double* y) const;  // y = x - lb against the rows and y >= 0
  // The basis factored afresh from the rows (false if singular), the optimum confirmed by its
  // reduced costs, and the dictionary rebuilt from it when they disagree.
  bool factor_basis();
  bool confirmed_optimal(const double* c);
  void refresh(const double* c);
  void solve(double* x);  // B x = b in place, with the factors of factor_basis
  void pivot(int r, int q);
  int leaving_row(int q, bool bland) const;
  // Runs the simplex on the current dictionary; false if it did not converge.
  bool iterate();

  int n_ = 0, m_ = 0, cols_ = 0;
  std::vector<double> lb_, ub_;
  std::vector<double> rows_, rhs0_;  // the problem as given (rows over the shifted y = x - lb)
  // Dictionary: basic[i] = rhs[i] - sum_j D[i][j] nonbasic[j];  z = z0 + sum_j obj[j] nonbasic[j].
  std::vector<double> D_, rhs_, obj_;
  std::vector<int> basic_, nonbasic_;
  double z0_ = 0;
  std::vector<double> x_;
  // The basis matrix's LU factors (row k: nonbasic k's row, permuted by perm_), its right-hand
  // side and signs, and scratch of the refresh.
  std::vector<double> B_, beta_, sign_, work_, y0_, M_;
  std::vector<int> perm_;
};

}  // namespace empc::mpqp
