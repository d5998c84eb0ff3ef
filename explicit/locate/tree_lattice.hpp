#pragma once
// Lattice leaves (issue 17): a cell of the point-location tree that holds a few first-move laws
// becomes a leaf that evaluates their max-min form (controller_table.hpp, LatticeLeaf) instead
// of being split until one law holds. The deep part of the tree, where regions cut by many
// planes are duplicated, and the hyperplanes only it used are gone; the leaf costs a few laws'
// rows per step.
//
// Construction (Tarela and Martinez 1999; Wen, Ma and Ydstie 2009; Xu et al. 2016): the
// first-move law f of a strictly convex mpQP is continuous, and D = cell ∩ feasible set is
// convex, so on D, for each output j,
//   f_j = max over regions i meeting the cell of min over k in S_ij of l_k,j,
//   S_ij = { laws k of the cell : l_k,j(theta) >= l_i,j(theta) for all theta in region_i ∩ cell },
// one LP per (region, law, output): minimize the difference of the two rows over region_i ∩
// cell. A mask that is a superset of another is never the max and is dropped. Parameters outside
// the feasible set (the partition does not cover the box) get a value between the cell's laws'
// there, as a law leaf gives one of them: neither is checked (verify skips infeasible samples).
//
// Safeguard: the lattice is accepted only if it gives each region's own law, within
// LatticeOptions::check_tol (verify's error measure), at the Chebyshev centre of region ∩ cell,
// at the vertices the order LPs found, at the midpoints between those and the centre, and at
// the region's known points that lie in the cell; otherwise the tree splits the cell further.
#include <vector>

#include "explicit/controller_table.hpp"

namespace empc::expl {

// A polytope {s : rows s <= rhs} in the tree's box-normalized coordinates s = (theta - c) ./ h,
// s in [-1, 1]^p, rows of unit norm (row-major, p columns).
struct UnitPolytope {
  const double* rows = nullptr;
  const double* rhs = nullptr;
  int m = 0;
};

struct LatticeRegion {
  UnitPolytope poly;
  int law = -1;       // index into the controller's laws
  bool check = true;  // checked by the safeguard (false: a sliver, patched after the tree)
  // Points of the region known before (row-major, in s; may be empty): those in the cell are
  // checked too.
  const std::vector<double>* points = nullptr;
};

// A cell of the tree: the half-spaces of its path (in s) and the regions that meet it.
struct LatticeCell {
  std::vector<double> rows, rhs;
  std::vector<LatticeRegion> regions;
};

struct LatticeOptions {
  // Each region's own rows are pulled in by this (TreeOptions::side_tol) for the order LPs:
  // neighbours compute their shared facet with differences up to it, and within that band the
  // order of two laws is rounding, not the function's (a concave kink min(l1, l2) seen 1e-7 past
  // the facet would drop l2 from S_1 and make the max wrong on the other side).
  double band = 1e-7;
  double check_tol = 1e-9;  // the safeguard's bound (TreeOptions::sliver_tol)
};

struct LatticeResult {
  bool made = false;  // false: the safeguard found a wrong point, or no region was left
  LatticeLeaf leaf;   // laws index into the controller's laws
  int points_checked = 0;
  double worst_error = 0;  // the safeguard's largest error
  long lp_calls = 0, exact_lp_calls = 0;
};

// The lattice of `cell`; controller gives the box and the laws (its nodes are not read).
LatticeResult build_lattice(const ExplicitController& controller, const LatticeCell& cell,
                            const LatticeOptions& options = {});

// Chebyshev radius of the polytope ∩ the extra half-spaces (both in s) inside the unit box; -1
// when it is empty or the LP fails. Also returns the centre.
double unit_chebyshev(const UnitPolytope& poly, const std::vector<double>& extra_rows,
                      const std::vector<double>& extra_rhs, int p,
                      std::vector<double>* centre = nullptr);

}  // namespace empc::expl
