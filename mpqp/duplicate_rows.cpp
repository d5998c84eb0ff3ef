#include "mpqp/duplicate_rows.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

std::vector<int> first_of_duplicates(const Problem& P, double rel_tol) {
  const int m = P.m(), n = P.n(), p = P.p();
  Eigen::MatrixXd R(m, n + p + 1);  // rows scaled to unit norm
  R << P.A, P.B, P.b;
  std::vector<int> first(static_cast<std::size_t>(m));
  // Candidates meet in buckets of their rounded leading entries; exact comparison decides.
  std::map<std::vector<long long>, std::vector<int>> buckets;
  for (int i = 0; i < m; ++i) {
    first[i] = i;
    const double nrm = R.row(i).norm();
    if (nrm == 0) continue;
    R.row(i) /= nrm;
    std::vector<long long> key(static_cast<std::size_t>(std::min(n + p + 1, 4)));
    for (std::size_t q = 0; q < key.size(); ++q)
      key[q] = std::llround(R(i, static_cast<Eigen::Index>(q)) * tol::kDuplicateBucket);
    auto& bucket = buckets[key];
    for (int j : bucket)
      if ((R.row(i) - R.row(j)).cwiseAbs().maxCoeff() <= rel_tol * 10) {
        first[i] = j;
        break;
      }
    if (first[i] == i) bucket.push_back(i);
  }
  return first;
}

Problem without_duplicate_rows(const Problem& P, std::vector<int>& kept) {
  const std::vector<int> first = first_of_duplicates(P);
  kept.clear();
  for (int i = 0; i < P.m(); ++i)
    if (first[i] == i) kept.push_back(i);
  Problem Q = P;
  const int r = static_cast<int>(kept.size());
  Q.A.resize(r, P.n());
  Q.b.resize(r);
  Q.B.resize(r, P.p());
  for (int a = 0; a < r; ++a) {
    Q.A.row(a) = P.A.row(kept[a]);
    Q.b(a) = P.b(kept[a]);
    Q.B.row(a) = P.B.row(kept[a]);
  }
  return Q;
}

}  // namespace empc::mpqp
