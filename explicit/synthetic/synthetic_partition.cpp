#include "explicit/synthetic/synthetic_partition.hpp"

#include <cmath>
#include <queue>
#include <random>
#include <vector>

#include "common/parallel.hpp"
#include "explicit/tolerances.hpp"
#include "mpqp/dense_lp.hpp"

namespace empc::expl {

namespace {

using mpqp::DenseLp;
using mpqp::DenseLpStatus;

struct RawCell {
  std::vector<Eigen::VectorXd> a;
  std::vector<double> b;
};

// Cell i becomes its part with a'x <= b; the part with a'x >= b is appended.
void split(std::vector<RawCell>& cells, std::size_t i, const Eigen::VectorXd& a, double b) {
  RawCell other = cells[i];
  cells[i].a.push_back(a);
  cells[i].b.push_back(b);
  other.a.push_back(-a);
  other.b.push_back(-b);
  cells.push_back(std::move(other));
}

void load(DenseLp& lp, const RawCell& cell, const Eigen::VectorXd& lb, const Eigen::VectorXd& ub,
          int skip = -1) {
  lp.reset(static_cast<int>(lb.size()), lb.data(), ub.data());
  for (std::size_t r = 0; r < cell.b.size(); ++r)
    if (static_cast<int>(r) != skip) lp.add_row(cell.a[r].data(), cell.b[r]);
}

// Splits every cell an arrangement plane crosses.
void arrange(std::vector<RawCell>& cells, int planes, const Eigen::VectorXd& lb,
             const Eigen::VectorXd& ub, std::mt19937_64& rng, unsigned threads) {
  const int p = static_cast<int>(lb.size());
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int h = 0; h < planes; ++h) {
    Eigen::VectorXd a(p), point(p);
    for (int j = 0; j < p; ++j) {
      a(j) = normal(rng);
      point(j) = 0.5 * (lb(j) + ub(j)) + 0.4 * (ub(j) - lb(j)) * unit(rng);
    }
    a.normalize();
    const double b = a.dot(point);
    std::vector<char> cut(cells.size(), 0);
    parallel_for(
        cells.size(),
        [&](std::size_t i) {
          thread_local DenseLp lp;
          load(lp, cells[i], lb, ub);
          const Eigen::VectorXd neg = -a;
          const auto hi = lp.maximize(a.data());
          const auto lo = lp.maximize(neg.data());
          cut[i] = hi.status == DenseLpStatus::optimal && lo.status == DenseLpStatus::optimal &&
                   hi.value > b + tol::kSyntheticCut && -lo.value < b - tol::kSyntheticCut;
        },
        threads);
    const std::size_t n = cells.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (!cut[i]) continue;
      split(cells, i, a, b);
    }
  }
}

// Chebyshev ball of a cell: max rad s.t. a'c + |a| rad <= b over (c, rad) in the box.
double chebyshev(DenseLp& lp, const RawCell& cell, const Eigen::VectorXd& lb,
                 const Eigen::VectorXd& ub, Eigen::VectorXd* centre) {
  const int p = static_cast<int>(lb.size());
  Eigen::VectorXd lo(p + 1), hi(p + 1), row(p + 1), obj = Eigen::VectorXd::Zero(p + 1);
  lo << lb, 0.0;
  hi << ub, (ub - lb).maxCoeff();
  lp.reset(p + 1, lo.data(), hi.data());
  for (std::size_t r = 0; r < cell.b.size(); ++r) {
    row << cell.a[r], cell.a[r].norm();
    lp.add_row(row.data(), cell.b[r]);
  }
  obj(p) = 1;
  const auto res = lp.maximize(obj.data());
  if (res.status != DenseLpStatus::optimal) return 0;
  *centre = Eigen::Map<const Eigen::VectorXd>(lp.x().data(), p);
  return res.value;
}

// Cuts the currently roundest cell, `cuts` times.
void cut_locally(std::vector<RawCell>& cells, int cuts, const Eigen::VectorXd& lb,
                 const Eigen::VectorXd& ub, std::mt19937_64& rng) {
  const int p = static_cast<int>(lb.size());
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  DenseLp lp;
  std::priority_queue<std::pair<double, std::size_t>> queue;  // (radius, cell)
  std::vector<Eigen::VectorXd> centre(1);
  queue.push({chebyshev(lp, cells[0], lb, ub, &centre[0]), 0});
  for (int h = 0; h < cuts && !queue.empty(); ++h) {
    const auto [radius, i] = queue.top();
    queue.pop();
    Eigen::VectorXd a(p);
    for (int j = 0; j < p; ++j) a(j) = normal(rng);
    a.normalize();
    const double b = a.dot(centre[i]) + 0.5 * radius * unit(rng);
    split(cells, i, a, b);
    centre.emplace_back();
    for (std::size_t c : {i, cells.size() - 1}) {
      const double r = chebyshev(lp, cells[c], lb, ub, &centre[c]);
      if (r > tol::kSyntheticCut) queue.push({r, c});
    }
  }
}

}  // namespace

mpqp::Partition arrangement_partition(const SyntheticSpec& spec) {
  const int p = spec.p;
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);

  mpqp::Partition part;
  part.name = "arrangement";
  part.theta_lb = -Eigen::VectorXd::Ones(p);
  part.theta_ub = Eigen::VectorXd::Ones(p);
  if (p > 1) {
    part.theta_lb(1) = 0;
    part.theta_ub(1) = 2;
  }
  const Eigen::VectorXd& lb = part.theta_lb;
  const Eigen::VectorXd& ub = part.theta_ub;

  // The box itself, as rows (they become facets of the cells on the boundary).
  RawCell box;
  for (int j = 0; j < p; ++j) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(p);
    e(j) = 1;
    box.a.push_back(e);
    box.b.push_back(ub(j));
    box.a.push_back(-e);
    box.b.push_back(-lb(j));
  }
  std::vector<RawCell> cells{box};
  if (spec.local_cuts)
    cut_locally(cells, spec.planes, lb, ub, rng);
  else
    arrange(cells, spec.planes, lb, ub, rng, spec.threads);

  // Laws of the pool: first-move rows shared, later rows per cell.
  std::vector<Eigen::MatrixXd> pool_K;
  std::vector<Eigen::VectorXd> pool_k;
  for (int l = 0; l < spec.law_pool; ++l) {
    pool_K.push_back(Eigen::MatrixXd::NullaryExpr(spec.nu, p, [&] { return normal(rng); }));
    pool_k.push_back(Eigen::VectorXd::NullaryExpr(spec.nu, [&] { return normal(rng); }));
  }
  part.regions.resize(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    mpqp::Region& reg = part.regions[i];
    const int l = static_cast<int>(rng() % static_cast<std::uint64_t>(spec.law_pool));
    reg.K = Eigen::MatrixXd::NullaryExpr(spec.nz, p, [&] { return normal(rng); });
    reg.k = Eigen::VectorXd::NullaryExpr(spec.nz, [&] { return normal(rng); });
    reg.K.topRows(spec.nu) = pool_K[l];
    reg.k.head(spec.nu) = pool_k[l];
    reg.active = {l};
  }

  // Irredundant H-representations and Chebyshev balls.
  parallel_for(
      cells.size(),
      [&](std::size_t i) {
        thread_local DenseLp lp;
        RawCell cell = cells[i];
        for (int r = static_cast<int>(cell.b.size()) - 1; r >= 0; --r) {
          // Row r is redundant if the others already keep a'theta <= b.
          load(lp, cell, lb, ub, r);
          const auto res = lp.maximize(cell.a[r].data());
          if (res.status == DenseLpStatus::optimal &&
              res.value <= cell.b[r] + tol::kSyntheticRedundant) {
            cell.a.erase(cell.a.begin() + r);
            cell.b.erase(cell.b.begin() + r);
          }
        }
        mpqp::Region& reg = part.regions[i];
        const int m = static_cast<int>(cell.b.size());
        reg.Ath.resize(m, p);
        reg.bth.resize(m);
        for (int r = 0; r < m; ++r) {
          reg.Ath.row(r) = cell.a[r].transpose();
          reg.bth(r) = cell.b[r];
        }
        reg.radius = chebyshev(lp, cell, lb, ub, &reg.center);
      },
      spec.threads);
  return part;
}

int find_region(const mpqp::Partition& partition, const Eigen::VectorXd& theta, double tol) {
  for (std::size_t i = 0; i < partition.regions.size(); ++i) {
    const mpqp::Region& reg = partition.regions[i];
    if (((reg.Ath * theta - reg.bth).array() <= tol).all()) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace empc::expl
