#include "explicit/formulate/move_blocking.hpp"

#include <numeric>
#include <stdexcept>
#include <string>

namespace empc::expl {

std::vector<int> block_starts(const std::vector<int>& lengths) {
  std::vector<int> starts(lengths.size());
  int s = 0;
  for (size_t i = 0; i < lengths.size(); ++i) {
    starts[i] = s;
    s += lengths[i];
  }
  return starts;
}

std::vector<Eigen::MatrixXd> blocking_maps(MoveKind kind, const std::vector<int>& lengths, int N,
                                           int nu) {
  const int nc = static_cast<int>(lengths.size());
  if (nc == 0 || std::accumulate(lengths.begin(), lengths.end(), 0) > N)
    throw std::invalid_argument("blocking_maps: need 1 or more blocks of total length <= N");
  std::vector<Eigen::MatrixXd> T(static_cast<size_t>(N), Eigen::MatrixXd::Zero(nu, nu * nc));
  int j = 0;
  for (int i = 0; i < nc; ++i)
    for (int l = 0; l < lengths[static_cast<size_t>(i)]; ++l, ++j)
      if (kind == MoveKind::Absolute || l == 0)
        T[static_cast<size_t>(j)].middleCols(nu * i, nu).setIdentity();
  // After the last block the input is held: du = 0 (Rate, already zero) or ut = last block.
  if (kind == MoveKind::Absolute)
    for (; j < N; ++j) T[static_cast<size_t>(j)].middleCols(nu * (nc - 1), nu).setIdentity();
  return T;
}

MoveBlocking doubling_blocking(int nc, int N) {
  if (nc < 1 || (1L << nc) - 1 > N)
    throw std::invalid_argument("doubling_blocking: " + std::to_string(nc) +
                                " doubling blocks do not fit a horizon of " + std::to_string(N));
  MoveBlocking b;
  for (int i = 0; i < nc; ++i) b.lengths.push_back(1 << i);
  return b;
}

}  // namespace empc::expl
