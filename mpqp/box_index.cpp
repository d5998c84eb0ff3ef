#include "mpqp/box_index.hpp"

#include <algorithm>
#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <boost/iterator/function_output_iterator.hpp>
#include <iterator>
#include <utility>

namespace empc::mpqp {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;

struct BoxIndex::Impl {
  virtual ~Impl() = default;
  virtual void query(const Eigen::VectorXd& qlo, const Eigen::VectorXd& qhi,
                     std::vector<int>& out) const = 0;
  virtual bool indexed() const = 0;
};

namespace {

template <std::size_t D>
class Rtree final : public BoxIndex::Impl {
 public:
  using Point = bg::model::point<double, D, bg::cs::cartesian>;
  using Box = bg::model::box<Point>;
  using Value = std::pair<Box, int>;

  Rtree(const std::vector<Eigen::VectorXd>& lo, const std::vector<Eigen::VectorXd>& hi) {
    std::vector<Value> values;
    values.reserve(lo.size());
    for (std::size_t r = 0; r < lo.size(); ++r)
      values.emplace_back(make_box(lo[r], hi[r]), static_cast<int>(r));
    tree_ = Tree(values.begin(), values.end());  // packing (STR) construction
  }
  void query(const Eigen::VectorXd& qlo, const Eigen::VectorXd& qhi,
             std::vector<int>& out) const override {
    out.clear();
    tree_.query(
        bgi::intersects(make_box(qlo, qhi)),
        boost::make_function_output_iterator([&](const Value& v) { out.push_back(v.second); }));
    std::sort(out.begin(), out.end());
  }
  bool indexed() const override { return true; }

 private:
  using Tree = bgi::rtree<Value, bgi::quadratic<16>>;

  template <std::size_t K = 0>
  static void fill(Point& pt, const Eigen::VectorXd& v) {
    if constexpr (K < D) {
      bg::set<K>(pt,
                 static_cast<Eigen::Index>(K) < v.size() ? v(static_cast<Eigen::Index>(K)) : 0.0);
      fill<K + 1>(pt, v);
    }
  }
  static Box make_box(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
    Point a, b;
    fill(a, lo);
    fill(b, hi);
    return Box(a, b);
  }
  Tree tree_;
};

class Linear final : public BoxIndex::Impl {
 public:
  Linear(const std::vector<Eigen::VectorXd>& lo, const std::vector<Eigen::VectorXd>& hi)
      : lo_(lo), hi_(hi) {}
  void query(const Eigen::VectorXd& qlo, const Eigen::VectorXd& qhi,
             std::vector<int>& out) const override {
    out.clear();
    for (std::size_t r = 0; r < lo_.size(); ++r)
      if ((lo_[r].array() <= qhi.array()).all() && (qlo.array() <= hi_[r].array()).all())
        out.push_back(static_cast<int>(r));
  }
  bool indexed() const override { return false; }

 private:
  std::vector<Eigen::VectorXd> lo_, hi_;
};

}  // namespace

BoxIndex::BoxIndex(const std::vector<Eigen::VectorXd>& lo, const std::vector<Eigen::VectorXd>& hi) {
  const Eigen::Index p = lo.empty() ? 0 : lo.front().size();
  if (p <= 2)
    impl_ = std::make_unique<Rtree<2>>(lo, hi);
  else if (p <= 4)
    impl_ = std::make_unique<Rtree<4>>(lo, hi);
  else if (p <= 8)
    impl_ = std::make_unique<Rtree<8>>(lo, hi);
  else
    impl_ = std::make_unique<Linear>(lo, hi);
}

BoxIndex::~BoxIndex() = default;

void BoxIndex::query(const Eigen::VectorXd& qlo, const Eigen::VectorXd& qhi,
                     std::vector<int>& out) const {
  impl_->query(qlo, qhi, out);
}

bool BoxIndex::indexed() const {
  return impl_->indexed();
}

}  // namespace empc::mpqp
