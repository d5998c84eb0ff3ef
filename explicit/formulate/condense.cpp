#include "explicit/formulate/condense.hpp"

namespace empc::expl {

Condensed condense(const LinearMpcSpec& s) {
  const int N = static_cast<int>(s.T.size());
  const Eigen::Index ns = s.Phi.rows(), nw = s.T.front().cols(), n = nw + 1;
  const Eigen::Index nur = s.Us.rows() * static_cast<Eigen::Index>(s.input_steps.size());
  const Eigen::Index nxr = s.Xs.rows() * static_cast<Eigen::Index>(s.state_steps.size());
  const Eigen::Index m = nur + 1 + nxr;

  Condensed out;
  mpqp::Problem& P = out.problem;
  P.H = Eigen::MatrixXd::Zero(n, n);
  P.F = Eigen::MatrixXd::Zero(n, ns);
  P.f = Eigen::VectorXd::Zero(n);
  P.A = Eigen::MatrixXd::Zero(m, n);
  P.b = Eigen::VectorXd::Zero(m);
  P.B = Eigen::MatrixXd::Zero(m, ns);
  P.theta_lb = s.theta_lb;
  P.theta_ub = s.theta_ub;
  out.Y = Eigen::MatrixXd::Zero(ns, ns);

  // s_j = Sx theta + Su w, walked forward; Sx = Phi^j.
  Eigen::MatrixXd Sx = Eigen::MatrixXd::Identity(ns, ns), Su = Eigen::MatrixXd::Zero(ns, nw);
  Eigen::Index row = 0;
  size_t next_input = 0, next_state = 0;
  const Eigen::Index slack_row = nur;
  Eigen::Index state_row = nur + 1;
  for (int j = 0; j <= N; ++j) {
    const bool last = (j == N);
    const Eigen::MatrixXd& Q = last ? s.Ps : s.Qs;
    // Cost terms; the factor 2 makes 1/2 z'Hz the quadratic form of the cost itself.
    P.H.topLeftCorner(nw, nw) += 2.0 * Su.transpose() * Q * Su;
    P.F.topRows(nw) += 2.0 * Su.transpose() * Q * Sx;
    out.Y += 2.0 * Sx.transpose() * Q * Sx;
    if (!last) {
      const Eigen::MatrixXd& Tj = s.T[static_cast<size_t>(j)];
      P.H.topLeftCorner(nw, nw) += 2.0 * Tj.transpose() * s.Rv * Tj;
      if (next_input < s.input_steps.size() && s.input_steps[next_input] == j) {
        const Eigen::Index r = s.Us.rows();
        P.A.block(row, 0, r, nw) = s.Us * Su + s.Uv * Tj;
        P.B.middleRows(row, r) = -s.Us * Sx;
        P.b.segment(row, r) = s.Ub;
        row += r;
        ++next_input;
      }
    }
    if (next_state < s.state_steps.size() && s.state_steps[next_state] == j) {
      const Eigen::Index r = s.Xs.rows();
      P.A.block(state_row, 0, r, nw) = s.Xs * Su;
      P.A.block(state_row, nw, r, 1) = -s.Xscale;
      P.B.middleRows(state_row, r) = -s.Xs * Sx;
      P.b.segment(state_row, r) = s.Xb;
      state_row += r;
      ++next_state;
    }
    if (!last) {
      Su = s.Phi * Su + s.Gamma * s.T[static_cast<size_t>(j)];
      Sx = s.Phi * Sx;
    }
  }
  P.H(nw, nw) = 2.0 * s.mu;
  P.A(slack_row, nw) = -1.0;  // eps >= 0
  // Symmetrize away the round-off of the sums.
  P.H = 0.5 * (P.H + P.H.transpose());
  out.Y = 0.5 * (out.Y + out.Y.transpose());
  return out;
}

}  // namespace empc::expl
