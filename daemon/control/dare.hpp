// Discrete algebraic Riccati equation, solved by SLICOT SB02OD (the routine behind MATLAB's,
// Octave's and python-control's dlqr), behind an Eigen-facing wrapper that checks its
// preconditions first and its result afterwards, and throws DareError with a clear message
// instead of returning garbage:
//
//   P = A^T P A - A^T P B (R + B^T P B)^-1 B^T P A + Q,   K = (R + B^T P B)^-1 B^T P A,
//   u = -K x,  closed loop x(k+1) = (A - B K) x(k).
//
// Preconditions (checked in this order):
//   - dimensions agree, all entries finite;
//   - Q symmetric positive semidefinite, R symmetric positive definite;
//   - (A, B) stabilizable: PBH, rank [A - lambda I, B] = n for every eigenvalue |lambda| >= 1;
//   - (A, Q^1/2) detectable: PBH, rank [A - lambda I; Q^1/2] = n for every |lambda| >= 1.
// A failed PBH test reports each offending mode with its eigenvalue and its (left, for
// stabilizability; right, for detectability) eigenvector, written in the state names given.
// Postconditions: SB02OD's INFO = 0, P symmetric PSD, relative residual
//   ||A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q||_F / ||P||_F <= residual_limit,
// spectral radius of A - B K < 1.
//
// Numerical tolerance of the PBH rank test (see README.md "PBH tolerance"): a singular value
// sigma of [A - lambda I, B] counts as zero when sigma <= pbh_tolerance * max(1, ||[A B]||_F).
// The test is made at every computed eigenvalue and at the mean of every cluster of
// eigenvalues that the QR algorithm split out of one defective (Jordan) eigenvalue: the
// members of such a cluster are only accurate to eps^(1/k) for a k x k Jordan block (about
// 1e-3 for the paper's 5 x 5 and 8 x 8 integrator chains), their mean to about eps.
#pragma once

#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace hoverlink::control {

struct DareOptions {
  // Relative singular-value threshold of the PBH rank tests.
  double pbh_tolerance = 1e-8;
  // |lambda| >= 1 - unit_circle_margin counts as "not asymptotically stable" for the PBH tests:
  // a mode within 1e-8 of the unit circle decays with a time constant above T / 1e-8 (about
  // 58 days at T = 50 ms), which is no stabilization at all.
  double unit_circle_margin = 1e-8;
  // Largest accepted relative Riccati residual.
  double residual_limit = 1e-10;
  // Names of the states, for the error messages (empty: x1, x2, ...).
  std::vector<std::string> state_names;
};

struct Mode {
  std::complex<double> eigenvalue;
  // Stabilizability: a left eigenvector w (w^H A = lambda w^H, w^H B = 0): the combination
  // w^H x that no input can move. Detectability: a right eigenvector v (A v = lambda v,
  // Q v = 0): a motion the cost does not see. Scaled so that its largest entry is 1.
  Eigen::VectorXcd vector;
  std::string description;  // e.g. "lambda = 1: sigma_zdot - e_z"
};

class DareError : public std::runtime_error {
 public:
  enum class Kind {
    bad_dimensions,
    not_finite,
    q_not_symmetric,
    q_not_psd,
    r_not_symmetric,
    r_not_pd,
    not_stabilizable,
    not_detectable,
    solver_failed,
    inaccurate,
    not_stabilizing,
  };
  DareError(Kind kind, const std::string& message, std::vector<Mode> modes = {})
      : std::runtime_error(message), kind_(kind), modes_(std::move(modes)) {}
  [[nodiscard]] Kind kind() const { return kind_; }
  [[nodiscard]] const std::vector<Mode>& modes() const { return modes_; }

 private:
  Kind kind_;
  std::vector<Mode> modes_;
};

struct DareSolution {
  Eigen::MatrixXd P;                         // stabilizing solution, symmetric PSD
  Eigen::MatrixXd K;                         // (R + B^T P B)^-1 B^T P A
  Eigen::VectorXcd closed_loop_eigenvalues;  // of A - B K, by decreasing modulus
  double spectral_radius = 0.0;
  double relative_residual = 0.0;
  double rcond = 0.0;  // SB02OD's reciprocal condition estimate of the solution's linear system
};

// Solves the DARE or throws DareError.
[[nodiscard]] DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                      const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                      const DareOptions& options = {});

// PBH tests on their own. Return the modes with |lambda| >= 1 - margin that fail (empty: the
// pair is stabilizable / detectable).
[[nodiscard]] std::vector<Mode> uncontrollable_modes(const Eigen::MatrixXd& A,
                                                     const Eigen::MatrixXd& B,
                                                     const DareOptions& options = {});
[[nodiscard]] std::vector<Mode> undetectable_modes(const Eigen::MatrixXd& A,
                                                   const Eigen::MatrixXd& Q,
                                                   const DareOptions& options = {});

// ||A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q||_F / max(||P||_F, ||Q||_F, tiny).
[[nodiscard]] double dare_relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                            const Eigen::MatrixXd& P);

// Eigenvalues sorted by decreasing modulus (ties: by decreasing imaginary part).
[[nodiscard]] Eigen::VectorXcd sorted_eigenvalues(const Eigen::MatrixXd& M);

}  // namespace hoverlink::control
