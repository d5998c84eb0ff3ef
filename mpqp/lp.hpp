#pragma once
// Small dense linear programs in inequality form, the workhorse of the polytope operations:
//   min c'x  s.t.  A x <= b,  started from a feasible point.
// The method is a primal active-set (vertex-following) simplex on the inequality form: it keeps a
// linearly independent working set of tight rows, moves along the projected steepest descent
// direction inside their null space and drops the row of the most negative multiplier. Sizes in
// empc are a few variables (the parameters) by a few hundred rows, where this costs microseconds.
#include <Eigen/Dense>
#include <vector>

namespace empc::mpqp {

enum class LpStatus { Optimal, Unbounded, IterationLimit, Stopped };

struct LpResult {
  LpStatus status = LpStatus::IterationLimit;
  Eigen::VectorXd x;
  double value = 0.0;
  std::vector<int> active;  // working set at the end
};

struct LpOptions {
  double tol = 1e-11;
  // Rows tight at x0 and linearly independent (e.g. the working set of an earlier LP over the same
  // rows, with x0 its solution): the method starts from there instead of an empty working set.
  std::vector<int> warm;
  // Stop as soon as c'x <= stop_value (status Stopped): enough to know the optimum is below it.
  double stop_value = -1e300;
};

// x0 must satisfy A x0 <= b (up to `tol`). Rows should be scaled to comparable norms.
LpResult solve_lp(const Eigen::VectorXd& c, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                  const Eigen::VectorXd& x0, const LpOptions& opt = {});

struct Ball {
  Eigen::VectorXd center;
  double radius = 0.0;  // negative: the polytope is empty
  // false: the LP's steps lost feasibility even from a second start, and `radius` is only what
  // the centre is known to hold (a lower bound); callers that decide on it ask an exact LP.
  bool held = true;
};

// Chebyshev ball of {x : A x <= b}: the largest ball inside it. Rows must have unit norm (zero
// rows are not allowed). `hint` is any point (the LP starts from it with a negative radius);
// the polytope must be bounded. `radius_cap` bounds the radius so the LP is always bounded.
// The answer is checked: the centre must hold the radius (every row's slack at least it); when
// it does not, the LP is run again from the centre with the radius it holds, and the better
// checked answer is returned.
Ball chebyshev_ball(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& hint,
                    double radius_cap = 1e3);

// Rows scaled to unit Euclidean norm. Rows with norm below `zero_tol` are removed: returns false if
// one of them is violated (0 <= b_i fails by more than zero_tol), i.e. the set is empty.
bool normalize_rows(Eigen::MatrixXd& A, Eigen::VectorXd& b, std::vector<int>& tags,
                    double zero_tol = 1e-10);

}  // namespace empc::mpqp
