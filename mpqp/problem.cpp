#include "mpqp/problem.hpp"

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

namespace {

[[noreturn]] void bad(const std::string& source, const std::string& key, const std::string& what) {
  throw InputError(source + ": key '" + key + "': expected " + what);
}

void check_shape(const std::string& source, const std::string& key, const Eigen::MatrixXd& M,
                 Eigen::Index rows, Eigen::Index cols) {
  if (M.rows() != rows || M.cols() != cols)
    bad(source, key,
        "a " + std::to_string(rows) + " x " + std::to_string(cols) + " matrix, got " +
            std::to_string(M.rows()) + " x " + std::to_string(M.cols()));
  if (!M.allFinite()) bad(source, key, "finite numbers only");
}

}  // namespace

void validate(const Problem& P, const std::string& source) {
  const Eigen::Index n = P.H.rows(), m = P.A.rows(), p = P.theta_lb.size();
  if (n == 0) bad(source, "H", "a non-empty square matrix");
  check_shape(source, "H", P.H, n, n);
  check_shape(source, "f", P.f, n, 1);
  check_shape(source, "F", P.F, n, p);
  check_shape(source, "A", P.A, m, n);
  check_shape(source, "b", P.b, m, 1);
  check_shape(source, "B", P.B, m, p);
  check_shape(source, "theta_lb", P.theta_lb, p, 1);
  check_shape(source, "theta_ub", P.theta_ub, p, 1);
  const double scale = std::max(1.0, P.H.cwiseAbs().maxCoeff());
  if ((P.H - P.H.transpose()).cwiseAbs().maxCoeff() > tol::kSymmetry * scale)
    bad(source, "H", "a symmetric matrix (H - H' is larger than 1e-10 relative)");
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (P.H + P.H.transpose()));
  if (llt.info() != Eigen::Success)
    bad(source, "H", "a positive definite matrix (its Cholesky factorization failed)");
  for (Eigen::Index i = 0; i < p; ++i)
    if (P.theta_lb(i) > P.theta_ub(i))
      bad(source, "theta_lb",
          "theta_lb <= theta_ub, but entry " + std::to_string(i) + " has lb " +
              std::to_string(P.theta_lb(i)) + " > ub " + std::to_string(P.theta_ub(i)));
}

Problem problem_from_json(const nlohmann::json& j, const std::string& source) {
  const JsonReader r(j, source);
  Problem P;
  P.H = r.matrix("H");
  const int n = static_cast<int>(P.H.rows());
  P.theta_lb = r.vector("theta_lb");
  const int p = static_cast<int>(P.theta_lb.size());
  P.theta_ub = r.vector("theta_ub", p);
  P.f = r.vector("f", n);
  P.F = r.matrix("F", n, p);
  P.A = r.matrix("A", -1, n);
  const int m = static_cast<int>(P.A.rows());
  P.b = r.vector("b", m);
  // An empty B (no constraints, or p = 0) is written as [] and reads as 0 x 0.
  P.B = (m == 0 || p == 0) ? Eigen::MatrixXd::Zero(m, p) : r.matrix("B", m, p);
  if (m == 0 && n > 0) P.A.resize(0, n);
  P.name = r.string_or("name", "");
  validate(P, source);
  return P;
}

nlohmann::json problem_to_json(const Problem& P) {
  nlohmann::json j;
  if (!P.name.empty()) j["name"] = P.name;
  j["H"] = to_json(P.H);
  j["f"] = to_json_vector(P.f);
  j["F"] = to_json(P.F);
  j["A"] = to_json(P.A);
  j["b"] = to_json_vector(P.b);
  j["B"] = to_json(P.B);
  j["theta_lb"] = to_json_vector(P.theta_lb);
  j["theta_ub"] = to_json_vector(P.theta_ub);
  return j;
}

Problem load_problem(const std::filesystem::path& path) {
  return problem_from_json(JsonReader::from_file(path).doc(), path.string());
}

void save_problem(const Problem& P, const std::filesystem::path& path) {
  validate(P, path.string());
  write_file_atomic(path, problem_to_json(P).dump(1) + "\n");
}

}  // namespace empc::mpqp
