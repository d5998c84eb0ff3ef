#pragma once
// Seeded random QPs for the dense solver's tests, generic and deliberately degenerate. Integer
// data make the degeneracies exact in double arithmetic too (constraints through one point really
// pass through it), so the exact reference and the solver see the same degenerate problem.
#include <Eigen/Dense>
#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace empc::mpqp::testing {

struct RandomQp {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  std::string kind;
};

class QpGenerator {
 public:
  explicit QpGenerator(unsigned long long seed) : rng_(seed) {}

  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(rng_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

  Eigen::MatrixXd normal_matrix(int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = normal();
    return M;
  }
  Eigen::MatrixXd integer_matrix(int r, int c, int lo, int hi) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = integer(lo, hi);
    return M;
  }
  // Row without zeros only by chance; a zero row is redrawn.
  Eigen::RowVectorXd integer_row(int n) {
    for (;;) {
      Eigen::RowVectorXd a = integer_matrix(1, n, -4, 4);
      if (a.cwiseAbs().maxCoeff() > 0) return a;
    }
  }

  // Symmetric positive definite; integer entries when asked.
  Eigen::MatrixXd spd(int n, bool integral) {
    const Eigen::MatrixXd M = integral ? integer_matrix(n, n, -3, 3) : normal_matrix(n, n);
    Eigen::MatrixXd H =
        M * M.transpose() + (integral ? 1.0 : 0.1) * Eigen::MatrixXd::Identity(n, n);
    return 0.5 * (H + H.transpose());
  }

  // Random data, feasible around a random interior point (when `feasible`); the optimum has
  // whatever active set the data give.
  RandomQp generic(int n, int m) {
    RandomQp P;
    P.kind = "generic";
    P.H = spd(n, false);
    P.A = normal_matrix(m, n);
    const Eigen::VectorXd zc = normal_matrix(n, 1);
    P.b = P.A * zc;
    for (int i = 0; i < m; ++i) P.b[i] += uniform(0.05, 1.0);
    P.g = -P.H * (3.0 * normal_matrix(n, 1));
    return P;
  }

  // Optimum z* constructed with KKT: k rows through z* (k may exceed n: a degenerate vertex),
  // some with zero multiplier (weakly active), plus inactive rows, duplicated rows, rows scaled
  // by 2, and equality-like pairs (a, b) and (-a, -b). Integer data, so all of it is exact.
  RandomQp degenerate(int n, int m_extra) {
    RandomQp P;
    P.kind = "degenerate";
    P.H = spd(n, true);
    const Eigen::VectorXd zs = integer_matrix(n, 1, -3, 3);
    const int k = integer(0, n + 2);
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<double> rhs;
    Eigen::VectorXd grad = -P.H * zs;  // g = -H z* - A_act' lambda
    for (int j = 0; j < k; ++j) {
      const Eigen::RowVectorXd a = integer_row(n);
      const double lam = chance(0.3) ? 0.0 : integer(1, 4);
      grad -= lam * a.transpose();
      rows.push_back(a);
      rhs.push_back(a.dot(zs));
    }
    for (int j = 0; j < m_extra; ++j) {
      const Eigen::RowVectorXd a = integer_row(n);
      rows.push_back(a);
      rhs.push_back(a.dot(zs) + integer(1, 5));
    }
    // Redundancy on top: duplicates of any row, scaled duplicates and equality-like partners of
    // rows through z* (so that z* stays feasible and optimal).
    const int base = static_cast<int>(rows.size());
    for (int j = 0; base > 0 && j < 3; ++j) {
      const int kind = k > 0 ? integer(0, 2) : 0;
      const int i = kind == 0 ? integer(0, base - 1) : integer(0, k - 1);
      switch (kind) {
        case 0:  // exact duplicate
          rows.push_back(rows[i]);
          rhs.push_back(rhs[i]);
          break;
        case 1:  // scaled duplicate
          rows.push_back(2.0 * rows[i]);
          rhs.push_back(2.0 * rhs[i]);
          break;
        default:  // equality-like pair: together with row i, a z = b
          rows.push_back(-rows[i]);
          rhs.push_back(-rhs[i]);
          break;
      }
    }
    P.g = grad;
    fill(P, n, rows, rhs);
    return P;
  }

  // Infeasible by Farkas: y >= 0 with y'A = 0 and y'b < 0, hidden among feasible rows. The data
  // are integers or dyadic numbers with 8 fractional bits, so that y'A = 0 holds exactly in double
  // too (with rounded data it would not, and the problem would be feasible far away).
  RandomQp infeasible(int n, int m_extra, bool integral) {
    RandomQp P;
    P.kind = integral ? "infeasible-int" : "infeasible-dyadic";
    P.H = spd(n, integral);
    auto row = [&] {
      if (integral) return integer_row(n);
      Eigen::RowVectorXd a = normal_matrix(1, n);
      return Eigen::RowVectorXd((a * 256.0).array().round() / 256.0);
    };
    const int k = integer(1, n + 1);
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<double> rhs;
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(n);
    double bsum = 0.0;
    const Eigen::VectorXd zc = integer_matrix(n, 1, -2, 2);
    for (int j = 0; j < k; ++j) {
      const Eigen::RowVectorXd a = row();
      const double y = integer(1, 3);
      const double bj = a.dot(zc) + integer(0, 3);
      rows.push_back(a);
      rhs.push_back(bj);
      sum += y * a;
      bsum += y * bj;
    }
    // Last row with multiplier 1: a = -sum, b = -bsum - margin.
    rows.push_back(-sum);
    rhs.push_back(-bsum - (integral ? integer(1, 3) : integer(1, 64) / 64.0));
    for (int j = 0; j < m_extra; ++j) {
      const Eigen::RowVectorXd a = row();
      rows.push_back(a);
      rhs.push_back(a.dot(zc) + 1.0);
    }
    P.g = integral ? Eigen::VectorXd(integer_matrix(n, 1, -5, 5))
                   : Eigen::VectorXd(normal_matrix(n, 1));
    fill(P, n, rows, rhs);
    return P;
  }

  // A feasible set that is a single point: n independent equality pairs (integer, exact).
  RandomQp single_point(int n, int m_extra) {
    RandomQp P;
    P.kind = "single-point";
    P.H = spd(n, true);
    const Eigen::VectorXd zs = integer_matrix(n, 1, -3, 3);
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<double> rhs;
    Eigen::MatrixXd E =
        Eigen::MatrixXd::Identity(n, n) +
        integer_matrix(n, n, -1, 1).triangularView<Eigen::StrictlyUpper>().toDenseMatrix();
    for (int i = 0; i < n; ++i) {
      rows.push_back(E.row(i));
      rhs.push_back(E.row(i).dot(zs));
      rows.push_back(-E.row(i));
      rhs.push_back(-E.row(i).dot(zs));
    }
    for (int j = 0; j < m_extra; ++j) {
      const Eigen::RowVectorXd a = integer_row(n);
      rows.push_back(a);
      rhs.push_back(a.dot(zs) + integer(0, 2));
    }
    P.g = integer_matrix(n, 1, -9, 9);
    fill(P, n, rows, rhs);
    return P;
  }

 private:
  // Shuffled so that the special rows are not always first.
  void fill(RandomQp& P, int n, const std::vector<Eigen::RowVectorXd>& rows,
            const std::vector<double>& rhs) {
    std::vector<int> order(rows.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng_);
    const int m = static_cast<int>(rows.size());
    P.A.resize(m, n);
    P.b.resize(m);
    for (int i = 0; i < m; ++i) {
      P.A.row(i) = rows[order[i]];
      P.b[i] = rhs[order[i]];
    }
  }

  std::mt19937_64 rng_;
};

}  // namespace empc::mpqp::testing
