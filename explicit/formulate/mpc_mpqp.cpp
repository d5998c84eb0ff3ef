#include "explicit/formulate/mpc_mpqp.hpp"

#include "common/error.hpp"
#include "explicit/formulate/condense.hpp"
#include "explicit/formulate/dare.hpp"
#include "explicit/formulate/move_blocking.hpp"
#include "explicit/formulate/theta_box.hpp"
#include "explicit/tolerances.hpp"

namespace empc::expl {

namespace {

[[noreturn]] void bad(const PointModel& m, const std::string& key, const std::string& what) {
  throw InputError("point " + m.name + ": key '" + key + "': expected " + what);
}

std::string vec_text(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v(i));
  return s + "]";
}

void check_design(const PointModel& model, const MpcDesign& design) {
  PointModel copy = model;
  copy.design = design;
  validate(copy);
}

void check_box_contains_steady(const PointModel& m, const ThetaBox& box,
                               const Eigen::VectorXd& steady, const char* which) {
  if (!box.contains(steady))
    bad(m, "ranges",
        std::string("a parameter box Theta_") + which + " containing the steady state " +
            vec_text(steady) + " (box " + vec_text(box.lb) + " .. " + vec_text(box.ub) + ")");
}

Eigen::VectorXd slack_scale(const PointModel& m) {
  return m.slack_scale.size() ? m.slack_scale : Eigen::VectorXd::Ones(m.C.rows());
}

CondensedMpc finish(MpcKind kind, const PointModel& m, LinearMpcSpec& spec,
                    const std::vector<int>& lengths, const Eigen::MatrixXd& P) {
  Condensed c = condense(spec);
  CondensedMpc out;
  out.kind = kind;
  out.problem = std::move(c.problem);
  out.problem.name = m.name + " " + to_string(kind);
  out.Y = std::move(c.Y);
  out.P_terminal = P;
  out.blocks = static_cast<int>(lengths.size());
  out.block_lengths = lengths;
  out.state_steps = spec.state_steps;
  out.input_rows = static_cast<int>(spec.Us.rows() * spec.input_steps.size());
  out.state_rows = static_cast<int>(spec.Xs.rows() * spec.state_steps.size());
  // Strict convexity and shapes, reported against the point.
  mpqp::validate(out.problem, "point " + m.name + " (" + to_string(kind) + " mpQP)");
  return out;
}

// A DARE solution is only a valid terminal weight if its gain stabilizes the system: with an
// unweighted integrator the doubling happily returns P = 0, which bounds nothing.
bool stabilizing(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const DareResult& res) {
  return (A - B * res.K).eigenvalues().cwiseAbs().maxCoeff() < 1.0 - tol::kStabilizing;
}

}  // namespace

const char* to_string(MpcKind kind) {
  return kind == MpcKind::Fb ? "FB" : "FF";
}

double CondensedMpc::cost(const Eigen::VectorXd& z, const Eigen::VectorXd& theta) const {
  const mpqp::Problem& P = problem;
  return 0.5 * z.dot(P.H * z) + (P.f + P.F * theta).dot(z) + 0.5 * theta.dot(Y * theta);
}

Eigen::MatrixXd fb_terminal_weight(const PointModel& m) {
  Eigen::MatrixXd Aa = Eigen::MatrixXd::Zero(4, 4), Ba(4, 2), Qa = Eigen::MatrixXd::Zero(4, 4);
  Aa.topLeftCorner(2, 2) = m.A;
  Aa.bottomLeftCorner(2, 2) = m.A;
  Aa.bottomRightCorner(2, 2).setIdentity();
  Ba << m.B, m.B;
  Qa.bottomRightCorner(2, 2) = m.fb.Qe;
  const DareResult res = solve_dare(Aa, Ba, Qa, m.fb.R);
  if (!res.converged || !stabilizing(Aa, Ba, res))
    bad(m, "fb.Qe",
        "weights and a model for which the FB DARE has a stabilizing solution (residual " +
            std::to_string(res.residual) + "); are both errors weighted and B invertible?");
  return res.P;
}

Eigen::MatrixXd ff_terminal_weight(const PointModel& m) {
  const DareResult res = solve_dare(m.A, m.B, m.ff.Q, m.ff.R);
  if (!res.converged || !stabilizing(m.A, m.B, res))
    bad(m, "ff.Q",
        "weights and a model for which the FF DARE has a stabilizing solution (residual " +
            std::to_string(res.residual) + ")");
  return res.P;
}

CondensedMpc build_fb_mpqp(const PointModel& m, const MpcDesign& design) {
  check_design(m, design);
  const ThetaBox box = fb_theta_box(m);
  check_box_contains_steady(m, box, fb_steady_theta(m), "fb");
  const Eigen::MatrixXd P4 = fb_terminal_weight(m);
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();

  // s = [dx_j, e_j, x_(j-1), u_(j-1)]: the paper's extended state; s_0 = theta_fb.
  LinearMpcSpec s;
  s.Phi = Eigen::MatrixXd::Zero(8, 8);
  s.Phi.block(0, 0, 2, 2) = m.A;
  s.Phi.block(2, 0, 2, 2) = m.A;
  s.Phi.block(2, 2, 2, 2) = I;
  s.Phi.block(4, 0, 2, 2) = I;
  s.Phi.block(4, 4, 2, 2) = I;
  s.Phi.block(6, 6, 2, 2) = I;
  s.Gamma = Eigen::MatrixXd::Zero(8, 2);
  s.Gamma << m.B, m.B, Eigen::Matrix2d::Zero(), I;
  s.Qs = Eigen::MatrixXd::Zero(8, 8);
  s.Qs.block(2, 2, 2, 2) = m.fb.Qe;
  s.Ps = Eigen::MatrixXd::Zero(8, 8);
  s.Ps.topLeftCorner(4, 4) = P4;
  s.Rv = m.fb.R;
  s.mu = m.fb.mu;
  const std::vector<int> lengths = block_lengths(design);
  s.T = blocking_maps(MoveKind::Rate, lengths, design.N, 2);
  // u_j = u_(j-1) + du_j: rows [0 0 0 I] s_j + du_j <= u_max and the negation.
  s.Us = Eigen::MatrixXd::Zero(4, 8);
  s.Us.block(0, 6, 2, 2) = I;
  s.Us.block(2, 6, 2, 2) = -I;
  s.Uv = Eigen::MatrixXd::Zero(4, 2);
  s.Uv << I, -I;
  s.Ub.resize(4);
  s.Ub << m.u_max, -m.u_min;
  s.input_steps = block_starts(lengths);
  // x_j = x_(j-1) + dx_j = [I 0 I 0] s_j.
  Eigen::MatrixXd Sel = Eigen::MatrixXd::Zero(2, 8);
  Sel.block(0, 0, 2, 2) = I;
  Sel.block(0, 4, 2, 2) = I;
  s.Xs = m.C * Sel;
  s.Xb = m.d;
  s.Xscale = slack_scale(m);
  s.state_steps = m.C.rows() ? constrained_steps(design) : std::vector<int>{};
  s.theta_lb = box.lb;
  s.theta_ub = box.ub;
  return finish(MpcKind::Fb, m, s, lengths, P4);
}

CondensedMpc build_ff_mpqp(const PointModel& m, const MpcDesign& design) {
  check_design(m, design);
  const ThetaBox box = ff_theta_box(m);
  check_box_contains_steady(m, box, ff_steady_theta(), "ff");
  const Eigen::MatrixXd P2 = ff_terminal_weight(m);
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();

  // s = [xt_j, rt]; s_0 = theta_ff; e_j = E s_j.
  Eigen::MatrixXd E(2, 4);
  E << I, -I;
  LinearMpcSpec s;
  s.Phi = Eigen::MatrixXd::Identity(4, 4);
  s.Phi.topLeftCorner(2, 2) = m.A;
  s.Gamma = Eigen::MatrixXd::Zero(4, 2);
  s.Gamma.topRows(2) = m.B;
  s.Qs = E.transpose() * m.ff.Q * E;
  s.Ps = E.transpose() * P2 * E;
  s.Rv = m.ff.R;
  s.mu = m.ff.mu;
  const std::vector<int> lengths = block_lengths(design);
  s.T = blocking_maps(MoveKind::Absolute, lengths, design.N, 2);
  s.Us = Eigen::MatrixXd::Zero(4, 4);
  s.Uv.resize(4, 2);
  s.Uv << I, -I;
  s.Ub.resize(4);
  s.Ub << m.u_max - m.u_ss, m.u_ss - m.u_min;
  s.input_steps = block_starts(lengths);
  // x_j = xt_j + x_ss: C xt_j <= d - C x_ss + s eps.
  s.Xs = Eigen::MatrixXd::Zero(m.C.rows(), 4);
  s.Xs.leftCols(2) = m.C;
  s.Xb = m.d - m.C * m.x_ss;
  s.Xscale = slack_scale(m);
  s.state_steps = m.C.rows() ? constrained_steps(design) : std::vector<int>{};
  s.theta_lb = box.lb;
  s.theta_ub = box.ub;
  return finish(MpcKind::Ff, m, s, lengths, P2);
}

CondensedMpc build_fb_mpqp(const PointModel& m) {
  return build_fb_mpqp(m, m.design);
}
CondensedMpc build_ff_mpqp(const PointModel& m) {
  return build_ff_mpqp(m, m.design);
}
CondensedMpc build_mpqp(MpcKind kind, const PointModel& m, const MpcDesign& design) {
  return kind == MpcKind::Fb ? build_fb_mpqp(m, design) : build_ff_mpqp(m, design);
}

Eigen::VectorXd fb_theta(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev,
                         const Eigen::Vector2d& r, const Eigen::Vector2d& ubar_prev) {
  Eigen::VectorXd t(8);
  t << x - x_prev, x - r, x_prev, ubar_prev;
  return t;
}

Eigen::VectorXd ff_theta(const PointModel& m, const Eigen::Vector2d& x_ff,
                         const Eigen::Vector2d& r) {
  Eigen::VectorXd t(4);
  t << x_ff - m.x_ss, r - m.x_ss;
  return t;
}

}  // namespace empc::expl
