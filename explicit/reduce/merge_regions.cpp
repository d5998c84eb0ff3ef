#include "explicit/reduce/merge_regions.hpp"

#include <cmath>
#include <deque>
#include <map>
#include <utility>

#include "explicit/tolerances.hpp"
#include "mpqp/dense_lp.hpp"

namespace empc::expl {

namespace {

using mpqp::DenseLp;
using mpqp::DenseLpStatus;

// A piece in box-normalized coordinates s = (theta - c) / r, rows of unit norm.
struct Piece {
  std::vector<Eigen::VectorXd> a;
  std::vector<double> b;
  int law = -1;
  bool alive = true;
  std::vector<int> members;
};

class Merger {
 public:
  Merger(const Eigen::VectorXd& lb, const Eigen::VectorXd& ub)
      : p_(static_cast<int>(lb.size())),
        c_(0.5 * (lb + ub)),
        r_(0.5 * (ub - lb)),
        lo_(Eigen::VectorXd::Constant(p_, -1.0)),
        hi_(Eigen::VectorXd::Constant(p_, 1.0)) {}

  void add(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int law, int member) {
    Piece piece;
    piece.law = law;
    piece.members = {member};
    for (int i = 0; i < A.rows(); ++i) {
      Eigen::VectorXd a = A.row(i).transpose().cwiseProduct(r_);
      double rhs = b(i) - A.row(i).dot(c_);
      const double norm = a.norm();
      if (!(norm > tol::kZeroRow)) continue;
      piece.a.push_back(a / norm);
      piece.b.push_back(rhs / norm);
    }
    pieces_.push_back(std::move(piece));
    index(static_cast<int>(pieces_.size()) - 1);
  }

  void run() {
    while (!queue_.empty()) {
      const auto [i, j] = queue_.front();
      queue_.pop_front();
      if (!pieces_[i].alive || !pieces_[j].alive) continue;
      Piece merged;
      if (!try_merge(pieces_[i], pieces_[j], &merged)) continue;
      pieces_[i].alive = pieces_[j].alive = false;
      merged.members = pieces_[i].members;
      merged.members.insert(merged.members.end(), pieces_[j].members.begin(),
                            pieces_[j].members.end());
      pieces_.push_back(std::move(merged));
      index(static_cast<int>(pieces_.size()) - 1);
    }
  }

  std::vector<MergePiece> result() const {
    std::vector<MergePiece> out;
    for (const Piece& piece : pieces_) {
      if (!piece.alive) continue;
      MergePiece mp;
      mp.law = piece.law;
      mp.members = piece.members;
      const int m = static_cast<int>(piece.b.size());
      mp.A.resize(m, p_);
      mp.b.resize(m);
      for (int i = 0; i < m; ++i) {
        // Back to theta: (a_s ./ r)' theta <= b_s + (a_s ./ r)' c.
        const Eigen::VectorXd a = piece.a[i].cwiseQuotient(r_);
        mp.A.row(i) = a.transpose();
        mp.b(i) = piece.b[i] + a.dot(c_);
      }
      out.push_back(std::move(mp));
    }
    return out;
  }

 private:
  // Registers a piece's facets and queues the same-law pieces across each of them.
  void index(int id) {
    const Piece& piece = pieces_[id];
    for (std::size_t i = 0; i < piece.b.size(); ++i) {
      std::vector<long long> key(p_ + 1), opposite(p_ + 1);
      for (int j = 0; j < p_; ++j) {
        key[j] = std::llround(piece.a[i](j) * tol::kFacetKeyScale);
        opposite[j] = -key[j];
      }
      key[p_] = std::llround(piece.b[i] * tol::kFacetKeyScale);
      opposite[p_] = -key[p_];
      auto it = facets_.find(opposite);
      if (it != facets_.end())
        for (int other : it->second)
          if (pieces_[other].alive && pieces_[other].law == piece.law)
            queue_.emplace_back(other, id);
      facets_[key].push_back(id);
    }
  }

  // `loose`: a box ten times Theta, so that the box faces of a piece are not found redundant
  // (a piece stays a bounded polytope by its own rows, as the input regions are).
  void load(const Piece& piece, int skip = -1, bool loose = false) {
    const Eigen::VectorXd lo = loose ? Eigen::VectorXd(10 * lo_) : lo_;
    const Eigen::VectorXd hi = loose ? Eigen::VectorXd(10 * hi_) : hi_;
    lp_.reset(p_, lo.data(), hi.data());
    for (std::size_t i = 0; i < piece.b.size(); ++i)
      if (static_cast<int>(i) != skip) lp_.add_row(piece.a[i].data(), piece.b[i]);
  }

  // Rows of `from` valid on `on` (max over `on` within the tolerance).
  std::vector<char> valid_rows(const Piece& from, const Piece& on) {
    load(on);
    std::vector<char> valid(from.b.size(), 0);
    for (std::size_t i = 0; i < from.b.size(); ++i) {
      const auto res = lp_.maximize(from.a[i].data());
      valid[i] = res.status == DenseLpStatus::optimal && res.value <= from.b[i] + tol::kMergeHolds;
    }
    return valid;
  }

  bool try_merge(const Piece& P, const Piece& Q, Piece* merged) {
    const std::vector<char> vp = valid_rows(P, Q), vq = valid_rows(Q, P);
    Piece env;
    env.law = P.law;
    for (std::size_t i = 0; i < P.b.size(); ++i)
      if (vp[i]) {
        env.a.push_back(P.a[i]);
        env.b.push_back(P.b[i]);
      }
    for (std::size_t i = 0; i < Q.b.size(); ++i)
      if (vq[i]) {
        env.a.push_back(Q.a[i]);
        env.b.push_back(Q.b[i]);
      }
    // env \ P must lie in Q.
    for (std::size_t i = 0; i < P.b.size(); ++i) {
      if (vp[i]) continue;
      load(env);
      const Eigen::VectorXd flipped = -P.a[i];
      lp_.add_row(flipped.data(), -P.b[i]);
      for (std::size_t j = 0; j < Q.b.size(); ++j) {
        if (vq[j]) continue;
        const auto res = lp_.maximize(Q.a[j].data());
        if (res.status == DenseLpStatus::infeasible) break;  // that part of env \ P is empty
        if (res.status != DenseLpStatus::optimal || res.value > Q.b[j] + tol::kMergeHolds)
          return false;
      }
    }
    // Drop redundant rows of the envelope.
    for (int i = static_cast<int>(env.b.size()) - 1; i >= 0; --i) {
      load(env, i, true);
      const auto res = lp_.maximize(env.a[i].data());
      if (res.status == DenseLpStatus::optimal && res.value <= env.b[i] + tol::kMergeHolds) {
        env.a.erase(env.a.begin() + i);
        env.b.erase(env.b.begin() + i);
      }
    }
    *merged = std::move(env);
    return true;
  }

  int p_;
  Eigen::VectorXd c_, r_, lo_, hi_;
  std::vector<Piece> pieces_;
  std::map<std::vector<long long>, std::vector<int>> facets_;
  std::deque<std::pair<int, int>> queue_;
  DenseLp lp_;
};

}  // namespace

std::vector<MergePiece> merge_regions(const std::vector<Eigen::MatrixXd>& regions_A,
                                      const std::vector<Eigen::VectorXd>& regions_b,
                                      const std::vector<int>& law, const Eigen::VectorXd& theta_lb,
                                      const Eigen::VectorXd& theta_ub) {
  Merger merger(theta_lb, theta_ub);
  for (std::size_t i = 0; i < regions_A.size(); ++i)
    merger.add(regions_A[i], regions_b[i], law[i], static_cast<int>(i));
  merger.run();
  return merger.result();
}

}  // namespace empc::expl
