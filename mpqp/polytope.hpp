#pragma once
// Polytope operations on H-representations {x : A x <= b} with unit-norm rows: redundancy
// removal (floating-point LPs, exact CGAL LPs where the double answer is within tolerance) and the
// Chebyshev ball of a facet.
#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "mpqp/lp.hpp"

namespace empc::mpqp {

struct Irredundant {
  std::vector<int> rows;                 // indices of the irredundant rows, ascending
  std::vector<Eigen::VectorXd> witness;  // per kept row: a point on its facet inside the others
  int lps = 0, exact_lps = 0;
};

// Rows flagged in `is_box` must be the unit box -1 <= x <= 1 (they bound every LP and give a
// cheap first filter). `interior` must lie strictly inside (e.g. the Chebyshev centre).
// Method: ray shooting from the interior point finds sure facets, then Clarkson's scheme tests
// each remaining row with an LP over the facets found so far, ray shooting to the LP optimum
// whenever a row is not redundant.
Irredundant irredundant_rows(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                             const std::vector<char>& is_box, const Eigen::VectorXd& interior,
                             std::uint64_t seed, double tol = 1e-9);

// Chebyshev ball of facet `f` (a row index) of {x : A_r x <= b_r, r in rows} inside the hyperplane
// of row f; `on_facet` is a point of the facet inside the other rows. For p = 1 the facet is a
// point and the radius is reported as 1.
Ball facet_ball(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<int>& rows,
                int f, const Eigen::VectorXd& on_facet);

}  // namespace empc::mpqp
