#include "control/dare.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <mutex>
#include <numeric>
#include <sstream>

namespace {

// SLICOT SB02OD, Fortran 77 ABI (gfortran): every argument by reference, LOGICAL as a 4-byte
// integer, and one hidden string length per CHARACTER argument at the end, as size_t.
extern "C" void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
                        const char* jobl, const char* sort, const int* n, const int* m,
                        const int* p, const double* a, const int* lda, const double* b,
                        const int* ldb, const double* q, const int* ldq, const double* r,
                        const int* ldr, const double* l, const int* ldl, double* rcond, double* x,
                        const int* ldx, double* alfar, double* alfai, double* beta, double* s,
                        const int* lds, double* t, const int* ldt, double* u, const int* ldu,
                        const double* tol, int* iwork, double* dwork, const int* ldwork, int* bwork,
                        int* info, std::size_t dico_len, std::size_t jobb_len, std::size_t fact_len,
                        std::size_t uplo_len, std::size_t jobl_len, std::size_t sort_len);

}  // namespace

namespace hoverlink::control {
namespace {

using Complex = std::complex<double>;
constexpr double kEps = std::numeric_limits<double>::epsilon();

std::string number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

std::string complex_text(Complex z) {
  if (std::abs(z.imag()) <= 1e-12 * std::max(1.0, std::abs(z))) {
    return number(z.real());
  }
  return number(z.real()) + (z.imag() < 0 ? " - " : " + ") + number(std::abs(z.imag())) + "i";
}

std::string state_name(const DareOptions& options, Eigen::Index i) {
  if (static_cast<std::size_t>(i) < options.state_names.size()) {
    return options.state_names[static_cast<std::size_t>(i)];
  }
  return "x" + std::to_string(i + 1);
}

// A row of coefficients as "a*x1 + b*x2 - x3".
std::string combination(const Eigen::RowVectorXcd& row, const DareOptions& options) {
  const double scale = row.cwiseAbs().maxCoeff();
  std::string text;
  for (Eigen::Index i = row.size() - 1; i >= 0; --i) {
    const Complex c = row(i);
    if (std::abs(c) <= 1e-9 * scale) {
      continue;
    }
    const bool is_real = std::abs(c.imag()) <= 1e-12 * scale;
    std::string term;
    if (is_real) {
      const double magnitude = std::abs(c.real());
      const bool negative = c.real() < 0;
      const std::string factor =
          std::abs(magnitude - 1.0) <= 1e-9 ? std::string() : number(magnitude) + "*";
      term = (text.empty() ? (negative ? "-" : "") : (negative ? " - " : " + ")) + factor +
             state_name(options, i);
    } else {
      term = (text.empty() ? "" : " + ") + std::string("(") + complex_text(c) + ")*" +
             state_name(options, i);
    }
    text += term;
  }
  return text.empty() ? "0" : text;
}

// Reduced row echelon form with the pivots searched from the last column backwards, so that a
// basis of modes reads "sigma_2 - e_1", "sigma_3 + 0.102*e_2", ... (integrators come last).
Eigen::MatrixXcd canonical_rows(Eigen::MatrixXcd rows) {
  const Eigen::Index d = rows.rows();
  const Eigen::Index n = rows.cols();
  const double scale = rows.cwiseAbs().maxCoeff();
  Eigen::Index r = 0;
  for (Eigen::Index col = n - 1; col >= 0 && r < d; --col) {
    Eigen::Index best = r;
    for (Eigen::Index i = r + 1; i < d; ++i) {
      if (std::abs(rows(i, col)) > std::abs(rows(best, col))) {
        best = i;
      }
    }
    if (std::abs(rows(best, col)) <= 1e-9 * scale) {
      continue;
    }
    rows.row(r).swap(rows.row(best));
    rows.row(r) /= rows(r, col);
    for (Eigen::Index i = 0; i < d; ++i) {
      if (i != r) {
        rows.row(i) -= rows(i, col) * rows.row(r);
      }
    }
    ++r;
  }
  for (Eigen::Index i = 0; i < rows.size(); ++i) {
    Complex& c = rows.data()[i];
    if (std::abs(c.real()) <= 1e-12) {
      c.real(0.0);
    }
    if (std::abs(c.imag()) <= 1e-12) {
      c.imag(0.0);
    }
  }
  return rows;
}

// The points where the PBH rank is tested: every eigenvalue, plus the mean of every cluster of
// eigenvalues that lie within `radius` of each other (single linkage).
std::vector<Complex> pbh_test_points(const Eigen::VectorXcd& eig, double radius) {
  const auto n = static_cast<std::size_t>(eig.size());
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto root = [&](std::size_t i) {
    while (parent[i] != i) {
      i = parent[i] = parent[parent[i]];
    }
    return i;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (std::abs(eig(static_cast<Eigen::Index>(i)) - eig(static_cast<Eigen::Index>(j))) <=
          radius) {
        parent[root(i)] = root(j);
      }
    }
  }
  std::vector<Complex> points(eig.data(), eig.data() + eig.size());
  for (std::size_t r = 0; r < n; ++r) {
    Complex sum = 0.0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (root(i) == r) {
        sum += eig(static_cast<Eigen::Index>(i));
        ++count;
      }
    }
    if (count >= 2) {
      points.push_back(sum / static_cast<double>(count));
    }
  }
  return points;
}

struct Deficiency {
  Complex point;
  double smallest = 0.0;
  Eigen::MatrixXcd rows;  // d x n: the null vectors as rows (conjugated for left vectors)
};

// Shared PBH machinery. left = true: [A - mu I, B] and its left null space (stabilizability);
// left = false: [A - mu I; C] and its right null space (detectability).
std::vector<Mode> pbh(const Eigen::MatrixXd& A, const Eigen::MatrixXd& other, bool left,
                      const DareOptions& options) {
  const Eigen::Index n = A.rows();
  const Eigen::VectorXcd eig = A.eigenvalues();
  const double a_norm = std::max(1.0, A.norm());
  // A k x k Jordan block perturbed by eps*||A|| splits into eigenvalues about
  // (eps*||A||)^(1/k) apart; k <= n. Ten times that is the cluster radius.
  const double radius =
      10.0 * std::pow(static_cast<double>(n) * kEps, 1.0 / static_cast<double>(n)) * a_norm;
  const double scale = std::max(1.0, std::sqrt(A.squaredNorm() + other.squaredNorm()));
  const double threshold = options.pbh_tolerance * scale;

  std::vector<Deficiency> found;
  for (const Complex mu : pbh_test_points(eig, radius)) {
    if (std::abs(mu) < 1.0 - options.unit_circle_margin) {
      continue;  // asymptotically stable: irrelevant for stabilizability / detectability
    }
    if (mu.imag() < -1e-12 * std::max(1.0, std::abs(mu))) {
      continue;  // its conjugate is tested and reported
    }
    const Eigen::MatrixXcd shifted = A.cast<Complex>() - mu * Eigen::MatrixXcd::Identity(n, n);
    Eigen::MatrixXcd m;
    if (left) {
      m.resize(n, n + other.cols());
      m << shifted, other.cast<Complex>();
    } else {
      m.resize(n + other.rows(), n);
      m << shifted, other.cast<Complex>();
    }
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd& sigma = svd.singularValues();  // n values, decreasing
    Eigen::Index d = 0;
    while (d < n && sigma(n - 1 - d) <= threshold) {
      ++d;
    }
    if (d == 0) {
      continue;
    }
    Eigen::MatrixXcd rows(d, n);
    for (Eigen::Index k = 0; k < d; ++k) {
      if (left) {
        rows.row(k) = svd.matrixU().col(n - 1 - k).adjoint();
      } else {
        rows.row(k) = svd.matrixV().col(n - 1 - k).transpose();
      }
    }
    found.push_back({mu, sigma(n - 1), canonical_rows(rows)});
  }
  // The same deficient eigenvalue can be found from several test points (a cluster member and
  // the cluster mean): keep the most deficient within each neighbourhood.
  std::sort(found.begin(), found.end(), [](const Deficiency& a, const Deficiency& b) {
    return a.rows.rows() != b.rows.rows() ? a.rows.rows() > b.rows.rows() : a.smallest < b.smallest;
  });
  std::vector<Mode> modes;
  std::vector<Complex> reported;
  for (const auto& f : found) {
    const bool duplicate = std::any_of(reported.begin(), reported.end(),
                                       [&](Complex z) { return std::abs(z - f.point) <= radius; });
    if (duplicate) {
      continue;
    }
    reported.push_back(f.point);
    // Round an eigenvalue that is 1 or -1 to rounding error to the exact value for the report.
    Complex lambda = f.point;
    for (const double exact : {1.0, -1.0, 0.0}) {
      if (std::abs(lambda - exact) <= 1e-10) {
        lambda = exact;
      }
    }
    for (Eigen::Index k = 0; k < f.rows.rows(); ++k) {
      Mode mode;
      mode.eigenvalue = lambda;
      const Eigen::RowVectorXcd row = f.rows.row(k);
      mode.vector = left ? Eigen::VectorXcd(row.adjoint()) : Eigen::VectorXcd(row.transpose());
      const bool conjugate_pair = std::abs(lambda.imag()) > 1e-12;
      mode.description =
          "lambda = " + complex_text(lambda) + (conjugate_pair ? " (and its conjugate)" : "") +
          " (|lambda| = " + number(std::abs(lambda)) +
          "): " + (left ? combination(row, options) : "direction " + combination(row, options));
      modes.push_back(std::move(mode));
    }
  }
  return modes;
}

std::string modes_text(const std::vector<Mode>& modes) {
  std::string text;
  for (const auto& m : modes) {
    text += "\n  " + m.description;
  }
  return text;
}

double symmetric_error(const Eigen::MatrixXd& M) {
  return (M - M.transpose()).norm() / std::max(1.0, M.norm());
}

const char* sb02od_message(int info) {
  switch (info) {
    case 1:
      return "the extended matrix pencil is singular (possibly due to rounding errors)";
    case 2:
      return "the QZ algorithm failed";
    case 3:
      return "reordering of the generalized eigenvalues failed";
    case 4:
      return "after reordering, roundoff changed complex eigenvalues so that the leading ones "
             "no longer satisfy the stability condition";
    case 5:
      return "the computed dimension of the stable deflating subspace is not n (no "
             "stabilizing solution: eigenvalues on the unit circle)";
    case 6:
      return "a singular matrix was met while forming the solution (U11 singular)";
    default:
      return "illegal argument";
  }
}

std::mutex& slicot_mutex() {
  // SLICOT/LAPACK compiled without -frecursive may keep locals in static storage.
  static std::mutex mutex;
  return mutex;
}

}  // namespace

Eigen::VectorXcd sorted_eigenvalues(const Eigen::MatrixXd& M) {
  Eigen::VectorXcd eig = M.eigenvalues();
  std::vector<Complex> v(eig.data(), eig.data() + eig.size());
  std::sort(v.begin(), v.end(), [](Complex a, Complex b) {
    if (std::abs(std::abs(a) - std::abs(b)) > 1e-14) {
      return std::abs(a) > std::abs(b);
    }
    return a.imag() > b.imag();
  });
  for (std::size_t i = 0; i < v.size(); ++i) {
    eig(static_cast<Eigen::Index>(i)) = v[i];
  }
  return eig;
}

std::vector<Mode> uncontrollable_modes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                       const DareOptions& options) {
  return pbh(A, B, true, options);
}

std::vector<Mode> undetectable_modes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q,
                                     const DareOptions& options) {
  // Q = C^T C with C = Q^1/2 (symmetric square root; tiny negative eigenvalues clipped).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Q + Q.transpose()));
  const Eigen::MatrixXd C = es.eigenvectors() *
                            es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                            es.eigenvectors().transpose();
  return pbh(A, C, false, options);
}

double dare_relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                              const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd btpa = B.transpose() * P * A;
  const Eigen::MatrixXd gain = (R + B.transpose() * P * B).ldlt().solve(btpa);
  const Eigen::MatrixXd residual = A.transpose() * P * A - P - btpa.transpose() * gain + Q;
  const double denominator = std::max({P.norm(), Q.norm(), std::numeric_limits<double>::min()});
  return residual.norm() / denominator;
}

DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const DareOptions& options) {
  using Kind = DareError::Kind;
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  auto dims = [](const Eigen::MatrixXd& M) {
    return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
  };
  if (n < 1 || A.cols() != n || B.rows() != n || m < 1 || Q.rows() != n || Q.cols() != n ||
      R.rows() != m || R.cols() != m) {
    throw DareError(Kind::bad_dimensions,
                    "DARE: dimensions do not agree: A " + dims(A) + ", B " + dims(B) + ", Q " +
                        dims(Q) + ", R " + dims(R) +
                        " (need A n x n, B n x m, Q n x n, R m x m, n, m >= 1)");
  }
  if (!A.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite()) {
    throw DareError(Kind::not_finite, "DARE: A, B, Q and R must be finite (NaN or infinity found)");
  }
  constexpr double kSymmetryTolerance = 1e-12;
  constexpr double kDefinitenessTolerance = 1e-12;
  if (symmetric_error(Q) > kSymmetryTolerance) {
    throw DareError(Kind::q_not_symmetric, "DARE: Q is not symmetric (||Q - Q^T||/||Q|| = " +
                                               number(symmetric_error(Q)) + ")");
  }
  if (symmetric_error(R) > kSymmetryTolerance) {
    throw DareError(Kind::r_not_symmetric, "DARE: R is not symmetric (||R - R^T||/||R|| = " +
                                               number(symmetric_error(R)) + ")");
  }
  {
    const Eigen::VectorXd q_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Q, Eigen::EigenvaluesOnly).eigenvalues();
    if (q_eig.minCoeff() < -kDefinitenessTolerance * std::max(1.0, q_eig.cwiseAbs().maxCoeff())) {
      throw DareError(Kind::q_not_psd,
                      "DARE: Q is not positive semidefinite (smallest eigenvalue " +
                          number(q_eig.minCoeff()) + ")");
    }
    const Eigen::VectorXd r_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(R, Eigen::EigenvaluesOnly).eigenvalues();
    if (!(r_eig.minCoeff() > kDefinitenessTolerance * r_eig.cwiseAbs().maxCoeff())) {
      throw DareError(Kind::r_not_pd, "DARE: R is not positive definite (smallest eigenvalue " +
                                          number(r_eig.minCoeff()) + ", largest " +
                                          number(r_eig.maxCoeff()) + ")");
    }
  }
  if (auto modes = uncontrollable_modes(A, B, options); !modes.empty()) {
    const std::string message =
        "DARE: (A, B) is not stabilizable, so no stabilizing solution exists: " +
        std::to_string(modes.size()) +
        " mode(s) on or outside the unit circle that no input can move (PBH test; each line is "
        "an eigenvalue and the combination of states, a left eigenvector, that stays constant "
        "whatever the input):" +
        modes_text(modes);
    throw DareError(Kind::not_stabilizable, message, std::move(modes));
  }
  if (auto modes = undetectable_modes(A, Q, options); !modes.empty()) {
    const std::string message =
        "DARE: (A, Q^1/2) is not detectable: " + std::to_string(modes.size()) +
        " mode(s) on or outside the unit circle that the cost Q does not see (PBH test; each "
        "line is an eigenvalue and its eigenvector):" +
        modes_text(modes);
    throw DareError(Kind::not_detectable, message, std::move(modes));
  }

  // ---- SB02OD ----
  const int ni = static_cast<int>(n);
  const int mi = static_cast<int>(m);
  const int p = 0;
  const int ld_n = std::max(1, ni);
  const int ld_s = std::max(1, 2 * ni + mi);
  const int ld_u = std::max(1, 2 * ni);
  const int ld_r = std::max(1, mi);
  const int ld_l = 1;
  Eigen::MatrixXd a = A;
  Eigen::MatrixXd b = B;
  Eigen::MatrixXd q = Q;
  Eigen::MatrixXd r = R;
  double l_dummy = 0.0;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(n, n);
  std::vector<double> alfar(static_cast<std::size_t>(2 * n));
  std::vector<double> alfai(static_cast<std::size_t>(2 * n));
  std::vector<double> beta(static_cast<std::size_t>(2 * n));
  std::vector<double> s(static_cast<std::size_t>(ld_s) * static_cast<std::size_t>(ld_s));
  std::vector<double> t(static_cast<std::size_t>(ld_s) * static_cast<std::size_t>(2 * n));
  std::vector<double> u(static_cast<std::size_t>(ld_u) * static_cast<std::size_t>(2 * n));
  std::vector<int> iwork(static_cast<std::size_t>(std::max({1, mi, 2 * ni})));
  // The documented minimum, and (the routine's own note says it can be too small for large N)
  // a generous multiple of the pencil size.
  const int ldwork = std::max(
      {7 * (2 * ni + 1) + 16, 16 * ni, 2 * ni + mi, 3 * mi, 64 * (2 * ni + mi) + 8 * ld_s * ld_s});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> bwork(static_cast<std::size_t>(2 * n));
  const double tol = 0.0;  // SB02OD default: machine epsilon
  double rcond = 0.0;
  int info = 0;
  {
    const std::lock_guard<std::mutex> lock(slicot_mutex());
    sb02od_("D", "B", "N", "U", "Z", "S", &ni, &mi, &p, a.data(), &ld_n, b.data(), &ld_n, q.data(),
            &ld_n, r.data(), &ld_r, &l_dummy, &ld_l, &rcond, x.data(), &ld_n, alfar.data(),
            alfai.data(), beta.data(), s.data(), &ld_s, t.data(), &ld_s, u.data(), &ld_u, &tol,
            iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1, 1, 1, 1);
  }
  if (info != 0) {
    throw DareError(Kind::solver_failed, "DARE: SLICOT SB02OD failed, INFO = " +
                                             std::to_string(info) + ": " + sb02od_message(info));
  }
  DareSolution solution;
  solution.rcond = rcond;
  if (!x.allFinite()) {
    throw DareError(Kind::solver_failed, "DARE: SLICOT SB02OD returned a non-finite solution");
  }
  solution.P = 0.5 * (x + x.transpose());
  const Eigen::MatrixXd gram = R + B.transpose() * solution.P * B;
  const Eigen::LDLT<Eigen::MatrixXd> gram_ldlt(gram);
  solution.K = gram_ldlt.solve(B.transpose() * solution.P * A);
  solution.relative_residual = dare_relative_residual(A, B, Q, R, solution.P);
  const Eigen::VectorXd p_eig =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(solution.P, Eigen::EigenvaluesOnly)
          .eigenvalues();
  if (p_eig.minCoeff() < -1e-9 * std::max(1.0, p_eig.cwiseAbs().maxCoeff())) {
    throw DareError(Kind::inaccurate,
                    "DARE: the computed P is not positive semidefinite "
                    "(smallest eigenvalue " +
                        number(p_eig.minCoeff()) + ")");
  }
  if (!(solution.relative_residual <= options.residual_limit)) {
    throw DareError(Kind::inaccurate,
                    "DARE: relative residual " + number(solution.relative_residual) + " exceeds " +
                        number(options.residual_limit) + " (rcond " + number(rcond) + ")");
  }
  solution.closed_loop_eigenvalues = sorted_eigenvalues(A - B * solution.K);
  solution.spectral_radius = std::abs(solution.closed_loop_eigenvalues(0));
  if (!(solution.spectral_radius < 1.0)) {
    throw DareError(Kind::not_stabilizing,
                    "DARE: the solution is not stabilizing (spectral radius of A - B K = " +
                        number(solution.spectral_radius) + ")");
  }
  return solution;
}

}  // namespace hoverlink::control
