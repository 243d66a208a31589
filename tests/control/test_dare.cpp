// The DARE wrapper around SLICOT SB02OD: accuracy on the paper's subsystems and on random
// stabilizable systems, agreement with a long-horizon Riccati iteration, and refusal (with the
// modes named) of everything that has no stabilizing solution.
#include "control/dare.hpp"

#include <random>

#include <gtest/gtest.h>

#include "control/config.hpp"
#include "control/models.hpp"

namespace hoverlink::control {
namespace {

constexpr double kT = 0.05;
constexpr double kG = 9.80665;

// P(k+1) = A'P A - A'P B (R + B'P B)^-1 B'P A + Q from P(0) = Q, until it stops changing.
Eigen::MatrixXd riccati_iteration(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                  const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                  int max_steps = 2'000'000) {
  Eigen::MatrixXd P = Q;
  for (int k = 0; k < max_steps; ++k) {
    const Eigen::MatrixXd btpa = B.transpose() * P * A;
    Eigen::MatrixXd next = A.transpose() * P * A -
                           btpa.transpose() * (R + B.transpose() * P * B).ldlt().solve(btpa) + Q;
    next = 0.5 * (next + next.transpose()).eval();
    const double change = (next - P).norm() / std::max(1.0, next.norm());
    P = next;
    if (change < 1e-15) {
      break;
    }
  }
  return P;
}

void expect_good_solution(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                          const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, const DareSolution& s,
                          double residual_limit = 1e-10) {
  EXPECT_LE(s.relative_residual, residual_limit);
  EXPECT_LE(dare_relative_residual(A, B, Q, R, s.P), residual_limit);
  EXPECT_EQ(s.P, s.P.transpose());
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s.P).eigenvalues().minCoeff(),
            -1e-9 * s.P.norm());
  const Eigen::MatrixXd K = (R + B.transpose() * s.P * B).ldlt().solve(B.transpose() * s.P * A);
  EXPECT_LE((K - s.K).norm(), 1e-12 * std::max(1.0, K.norm()));
  const double rho = (A - B * s.K).eigenvalues().cwiseAbs().maxCoeff();
  EXPECT_LT(rho, 1.0);
  EXPECT_NEAR(s.spectral_radius, rho, 1e-12);
}

class PaperSubsystems : public testing::TestWithParam<Subsystem> {};

TEST_P(PaperSubsystems, ResidualSymmetryStabilizing) {
  const Subsystem s = GetParam();
  for (const Augmentation form : {Augmentation::position_integral, Augmentation::none}) {
    const LinearModel m = augmented_model(s, form, kT, kG);
    const SubsystemWeights w = default_weights(s, form);
    const Eigen::MatrixXd Q = Eigen::Map<const Eigen::VectorXd>(w.q.data(), m.size()).asDiagonal();
    const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, w.r);
    const DareSolution sol = solve_dare(m.A, m.B, Q, R);
    expect_good_solution(m.A, m.B, Q, R, sol);
    std::printf("%-8s %-17s residual %.2e  rho %.6f  rcond %.2e\n", to_string(s), to_string(form),
                sol.relative_residual, sol.spectral_radius, sol.rcond);
  }
}

TEST_P(PaperSubsystems, AgreesWithLongHorizonIteration) {
  const Subsystem s = GetParam();
  const LinearModel m = augmented_model(s, Augmentation::position_integral, kT, kG);
  const SubsystemWeights w = default_weights(s, Augmentation::position_integral);
  const Eigen::MatrixXd Q = Eigen::Map<const Eigen::VectorXd>(w.q.data(), m.size()).asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, w.r);
  const DareSolution sol = solve_dare(m.A, m.B, Q, R);
  const Eigen::MatrixXd P = riccati_iteration(m.A, m.B, Q, R);
  EXPECT_LT((P - sol.P).norm() / sol.P.norm(), 1e-9);
}

TEST_P(PaperSubsystems, PaperLiteralFormIsRefusedNamingTheModes) {
  const Subsystem s = GetParam();
  const LinearModel m = augmented_model(s, Augmentation::paper_literal, kT, kG);
  const SubsystemWeights w = default_weights(s, Augmentation::paper_literal);
  const Eigen::MatrixXd Q = Eigen::Map<const Eigen::VectorXd>(w.q.data(), m.size()).asDiagonal();
  DareOptions options;
  options.state_names = m.states;
  try {
    (void)solve_dare(m.A, m.B, Q, Eigen::MatrixXd::Constant(1, 1, w.r), options);
    FAIL() << "paper_literal must be refused";
  } catch (const DareError& e) {
    EXPECT_EQ(e.kind(), DareError::Kind::not_stabilizable);
    const std::string what = e.what();
    EXPECT_NE(what.find("not stabilizable"), std::string::npos) << what;
    const bool two_state = s == Subsystem::z || s == Subsystem::psi;
    ASSERT_EQ(e.modes().size(), two_state ? 1U : 3U) << what;
    for (const Mode& mode : e.modes()) {
      EXPECT_EQ(mode.eigenvalue, std::complex<double>(1.0, 0.0));
      // A left eigenvector: w^H A = w^H, w^H B = 0.
      const Eigen::VectorXcd v = mode.vector;
      EXPECT_LT((v.adjoint() * (m.A.cast<std::complex<double>>() -
                                Eigen::MatrixXcd::Identity(m.size(), m.size())))
                    .norm(),
                1e-12);
      EXPECT_LT((v.adjoint() * m.B.cast<std::complex<double>>()).norm(), 1e-12);
    }
    // facts/control.md: sigma_2 - e_1, and in the 4-state subsystems also sigma_4 - e_3 and
    // sigma_3 +- e_2 / g.
    const std::string e1 = m.states[0];
    const std::string e2 = m.states[1];
    EXPECT_NE(what.find(m.states[two_state ? 3 : 5] + " - " + e1), std::string::npos) << what;
    if (!two_state) {
      EXPECT_NE(what.find(m.states[7] + " - " + m.states[2]), std::string::npos) << what;
      const std::string sign = s == Subsystem::x_theta ? " + " : " - ";
      EXPECT_NE(what.find(m.states[6] + sign + "0.101972*" + e2), std::string::npos) << what;
    }
    std::printf("%s\n", what.c_str());
  }
}

INSTANTIATE_TEST_SUITE_P(Dare, PaperSubsystems,
                         testing::Values(Subsystem::z, Subsystem::x_theta, Subsystem::y_phi,
                                         Subsystem::psi),
                         [](const testing::TestParamInfo<Subsystem>& info) {
                           return std::string(to_string(info.param));
                         });

TEST(Dare, RandomStabilizableSystems) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> size(1, 8);
  int solved = 0;
  int iterated = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int states = size(rng);
    const int inputs = std::uniform_int_distribution<int>(1, std::min(3, states))(rng);
    // A with spectral radius around 0.5..1.5 (often unstable), random B (generically controllable).
    Eigen::MatrixXd A(states, states);
    for (Eigen::Index i = 0; i < A.size(); ++i) {
      A.data()[i] = n(rng);
    }
    A *= std::uniform_real_distribution<double>(0.5, 1.5)(rng) /
         A.eigenvalues().cwiseAbs().maxCoeff();
    Eigen::MatrixXd B(states, inputs);
    for (Eigen::Index i = 0; i < B.size(); ++i) {
      B.data()[i] = n(rng);
    }
    // Q = C^T C with a random rank (possibly singular), R random SPD.
    const int rank = std::uniform_int_distribution<int>(1, states)(rng);
    Eigen::MatrixXd C(rank, states);
    for (Eigen::Index i = 0; i < C.size(); ++i) {
      C.data()[i] = n(rng);
    }
    const Eigen::MatrixXd Q = C.transpose() * C;
    Eigen::MatrixXd D(inputs, inputs);
    for (Eigen::Index i = 0; i < D.size(); ++i) {
      D.data()[i] = n(rng);
    }
    const Eigen::MatrixXd R = D.transpose() * D + 0.1 * Eigen::MatrixXd::Identity(inputs, inputs);
    ASSERT_TRUE(uncontrollable_modes(A, B).empty());
    if (!undetectable_modes(A, Q).empty()) {
      continue;  // rare with random C
    }
    const DareSolution sol = solve_dare(A, B, Q, R);
    expect_good_solution(A, B, Q, R, sol);
    ++solved;
    if (sol.spectral_radius < 0.95) {
      const Eigen::MatrixXd P = riccati_iteration(A, B, Q, R, 200000);
      EXPECT_LT((P - sol.P).norm() / std::max(1.0, sol.P.norm()), 1e-8) << "trial " << trial;
      ++iterated;
    }
  }
  EXPECT_GT(solved, 250);
  EXPECT_GT(iterated, 100);
}

TEST(Dare, UncontrollableButStableModeIsAccepted) {
  // x1 decays on its own (0.5), x2 is unstable but driven: stabilizable.
  Eigen::MatrixXd A(2, 2);
  A << 0.5, 0.0, 0.0, 1.2;
  Eigen::MatrixXd B(2, 1);
  B << 0.0, 1.0;
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  const DareSolution sol = solve_dare(A, B, Q, R);
  expect_good_solution(A, B, Q, R, sol);
  EXPECT_NEAR(std::abs(sol.closed_loop_eigenvalues(0)), 0.5, 1e-12);
}

TEST(Dare, UnstableUncontrollableModeIsRefusedNamingIt) {
  Eigen::MatrixXd A(2, 2);
  A << 1.2, 0.0, 0.0, 0.5;
  Eigen::MatrixXd B(2, 1);
  B << 0.0, 1.0;
  DareOptions options;
  options.state_names = {"drift", "driven"};
  try {
    (void)solve_dare(A, B, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1),
                     options);
    FAIL();
  } catch (const DareError& e) {
    EXPECT_EQ(e.kind(), DareError::Kind::not_stabilizable);
    ASSERT_EQ(e.modes().size(), 1U);
    EXPECT_NEAR(e.modes()[0].eigenvalue.real(), 1.2, 1e-12);
    EXPECT_NE(std::string(e.what()).find("lambda = 1.2 (|lambda| = 1.2): drift"), std::string::npos)
        << e.what();
  }
}

TEST(Dare, UncontrollableOscillationIsRefusedAsAConjugatePair) {
  // An undamped (|lambda| = 1) rotation in (x1, x2) that B does not reach; x3 driven.
  const double c = std::cos(0.3);
  const double s = std::sin(0.3);
  Eigen::MatrixXd A(3, 3);
  A << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.9;
  Eigen::MatrixXd B(3, 1);
  B << 0.0, 0.0, 1.0;
  try {
    (void)solve_dare(A, B, Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Identity(1, 1));
    FAIL();
  } catch (const DareError& e) {
    EXPECT_EQ(e.kind(), DareError::Kind::not_stabilizable);
    ASSERT_EQ(e.modes().size(), 1U) << e.what();
    EXPECT_NEAR(std::abs(e.modes()[0].eigenvalue), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(e.modes()[0].eigenvalue.imag()), s, 1e-12);
    EXPECT_NE(std::string(e.what()).find("conjugate"), std::string::npos) << e.what();
  }
}

TEST(Dare, DoubleIntegratorWithoutInputIntoTheChainIsRefused) {
  // B enters the position equation only through a state that does not reach the velocity.
  Eigen::MatrixXd A(2, 2);
  A << 1.0, kT, 0.0, 1.0;
  Eigen::MatrixXd B(2, 1);
  B << kT, 0.0;  // pushes position, never velocity: the velocity (lambda = 1) is stuck
  try {
    (void)solve_dare(A, B, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1));
    FAIL();
  } catch (const DareError& e) {
    EXPECT_EQ(e.kind(), DareError::Kind::not_stabilizable);
    EXPECT_NE(std::string(e.what()).find("x2"), std::string::npos) << e.what();
  }
}

TEST(Dare, UndetectableMarginalModeIsRefused) {
  // The integrator's weight is zero: the cost does not see sigma (lambda = 1).
  const LinearModel m = augmented_model(Subsystem::z, Augmentation::position_integral, kT, kG);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(3, 3);
  Q(1, 1) = 1.0;  // only the velocity: position and sigma unseen
  DareOptions options;
  options.state_names = m.states;
  try {
    (void)solve_dare(m.A, m.B, Q, Eigen::MatrixXd::Constant(1, 1, 490.0), options);
    FAIL();
  } catch (const DareError& e) {
    EXPECT_EQ(e.kind(), DareError::Kind::not_detectable);
    EXPECT_NE(std::string(e.what()).find("sigma_z"), std::string::npos) << e.what();
    for (const Mode& mode : e.modes()) {  // right eigenvectors: A v = v, Q v = 0
      const Eigen::VectorXcd v = mode.vector;
      EXPECT_LT(((m.A.cast<std::complex<double>>() - Eigen::MatrixXcd::Identity(3, 3)) * v).norm(),
                1e-12);
      EXPECT_LT((Q.cast<std::complex<double>>() * v).norm(), 1e-12);
    }
  }
}

TEST(Dare, PreconditionsAreCheckedWithClearErrors) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2) * 0.9;
  const Eigen::MatrixXd B = Eigen::MatrixXd::Identity(2, 1);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  auto kind_of = [](const auto& call) {
    try {
      call();
    } catch (const DareError& e) {
      return e.kind();
    }
    return static_cast<DareError::Kind>(-1);
  };
  using Kind = DareError::Kind;
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, B, Eigen::MatrixXd::Identity(3, 3), R); }),
            Kind::bad_dimensions);
  EXPECT_EQ(kind_of([&] { (void)solve_dare(Eigen::MatrixXd(2, 3), B, Q, R); }),
            Kind::bad_dimensions);
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, Eigen::MatrixXd(2, 0), Q, Eigen::MatrixXd(0, 0)); }),
            Kind::bad_dimensions);
  Eigen::MatrixXd nan_a = A;
  nan_a(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(kind_of([&] { (void)solve_dare(nan_a, B, Q, R); }), Kind::not_finite);
  Eigen::MatrixXd q_asym = Q;
  q_asym(0, 1) = 0.5;
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, B, q_asym, R); }), Kind::q_not_symmetric);
  Eigen::MatrixXd q_indef = Q;
  q_indef(1, 1) = -0.01;
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, B, q_indef, R); }), Kind::q_not_psd);
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, B, Q, Eigen::MatrixXd::Zero(1, 1)); }),
            Kind::r_not_pd);
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, B, Q, -R); }), Kind::r_not_pd);
  Eigen::MatrixXd r2(2, 2);
  r2 << 1.0, 0.3, 0.0, 1.0;
  EXPECT_EQ(kind_of([&] { (void)solve_dare(A, Eigen::MatrixXd::Identity(2, 2), Q, r2); }),
            Kind::r_not_symmetric);
  try {
    (void)solve_dare(A, B, q_indef, R);
  } catch (const DareError& e) {
    EXPECT_NE(std::string(e.what()).find("Q is not positive semidefinite"), std::string::npos);
  }
}

TEST(Dare, PbhFindsTheFactsModesOnTheLiteralXTheta) {
  // The same test through the public PBH function, with the exact left eigenvectors.
  const LinearModel m = augmented_model(Subsystem::x_theta, Augmentation::paper_literal, kT, kG);
  const std::vector<Mode> modes = uncontrollable_modes(m.A, m.B);
  ASSERT_EQ(modes.size(), 3U);
  // Every left null vector of [A - I, B] lies in span{sigma_2 - e_1, sigma_4 - e_3,
  // sigma_3 + e_2/g}.
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(8, 3);
  basis(5, 0) = 1.0;
  basis(0, 0) = -1.0;
  basis(7, 1) = 1.0;
  basis(2, 1) = -1.0;
  basis(6, 2) = 1.0;
  basis(1, 2) = 1.0 / kG;
  const Eigen::MatrixXd projector =
      basis * (basis.transpose() * basis).inverse() * basis.transpose();
  for (const Mode& mode : modes) {
    const Eigen::VectorXd v = mode.vector.real();
    EXPECT_LT((v - projector * v).norm(), 1e-10);
  }
}

}  // namespace
}  // namespace hoverlink::control
