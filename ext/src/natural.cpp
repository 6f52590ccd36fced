#include "natural.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "errors.hpp"

namespace pinadapt {

namespace {

// As pinadapt.laws.natural: the largest absolute eigenvalue of one period's exponent.
const double kStepLimit = 0.1;
// (row, column) of I's six entries in the parameter order Ixx, Ixy, Iyy, Ixz, Iyz, Izz.
const int kRows[6] = {0, 0, 1, 0, 1, 2};
const int kCols[6] = {0, 1, 1, 2, 2, 2};

// pinadapt.laws.pseudo_inertia.dual of a body's 10 inputs.
Eigen::Matrix4d dual(const double* u) {
  Eigen::Matrix3d W;
  for (int k = 0; k < 6; ++k) {
    const double value = u[4 + k] * (kRows[k] == kCols[k] ? 1.0 : 0.5);
    W(kRows[k], kCols[k]) = W(kCols[k], kRows[k]) = value;
  }
  Eigen::Matrix4d U = Eigen::Matrix4d::Zero();
  U.topLeftCorner<3, 3>() = W.trace() * Eigen::Matrix3d::Identity() - W;
  for (int i = 0; i < 3; ++i) U(i, 3) = U(3, i) = 0.5 * u[1 + i];
  U(3, 3) = u[0];
  return U;
}

// pinadapt.laws.pseudo_inertia.parameters of J (symmetrised) into pi (10).
void parameters(const Eigen::Matrix4d& J_in, double* pi) {
  const Eigen::Matrix4d J = 0.5 * (J_in + J_in.transpose());
  const Eigen::Matrix3d S = J.topLeftCorner<3, 3>();
  const Eigen::Matrix3d inertia = S.trace() * Eigen::Matrix3d::Identity() - S;
  pi[0] = J(3, 3);
  for (int i = 0; i < 3; ++i) pi[1 + i] = J(i, 3);
  for (int k = 0; k < 6; ++k) pi[4 + k] = inertia(kRows[k], kCols[k]);
}

}  // namespace

NaturalPart::NaturalPart(const Vector& gradient, const Vector& lower, const Vector& prior,
                         double rate, Eigen::Index bodies_start, const Vector& rates,
                         const Matrix& factor)
    : gradient_(gradient), lower_(lower), prior_(prior), rates_(rates), rate_(rate),
      start_(bodies_start) {
  const Eigen::Index n = gradient.size(), nb = rates.size();
  if (lower.size() != n || prior.size() != n || bodies_start < 0 || bodies_start + 10 * nb > n ||
      factor.rows() != 4 * nb || factor.cols() != 4)
    throw InputError{"add_natural: gradient, lower, prior, the bodies and the (4 nb, 4) "
                     "factor must fit the estimate"};
  F_.resize(static_cast<size_t>(nb));
  set_factor(factor);
  F_prior_ = F_;
  F_next_ = F_;
}

NaturalPart::Matrix NaturalPart::factor() const {
  Matrix out(4 * bodies(), 4);
  for (Eigen::Index b = 0; b < bodies(); ++b) out.block<4, 4>(4 * b, 0) = F_[static_cast<size_t>(b)];
  return out;
}

void NaturalPart::set_factor(const Eigen::Ref<const Matrix>& factor) {
  if (factor.rows() != 4 * bodies() || factor.cols() != 4)
    throw InputError{"the natural law's factor must be (4 nb, 4)"};
  for (Eigen::Index b = 0; b < bodies(); ++b) F_[static_cast<size_t>(b)] = factor.block<4, 4>(4 * b, 0);
}

void NaturalPart::trial(const Eigen::Ref<const Vector>& theta, const Eigen::Ref<const Vector>& u,
                        double dt, double time, Eigen::Ref<Vector> out) {
  // NaturalLaw.update: the projected gradient step everywhere, then each body's geodesic.
  for (Eigen::Index i = 0; i < theta.size(); ++i)
    out[i] = std::max(theta[i] + dt * (gradient_[i] * u[i] - rate_ * (theta[i] - prior_[i])),
                      lower_[i]);
  Eigen::SelfAdjointEigenSolver<Matrix4> eigen;
  for (Eigen::Index b = 0; b < bodies(); ++b) {
    const Matrix4& F = F_[static_cast<size_t>(b)];
    Matrix4 A = (rates_[b] * dt) * (F.transpose() * dual(u.data() + start_ + 10 * b) * F);
    if (rate_ != 0.0) {
      const Matrix4 G = F.partialPivLu().solve(F_prior_[static_cast<size_t>(b)]);
      A += (rate_ * dt) * (G * G.transpose() - Matrix4::Identity());
    }
    bool finite = A.allFinite();
    double longest = 0.0;
    if (finite) {
      eigen.compute(A);
      longest = eigen.eigenvalues().cwiseAbs().maxCoeff();
      finite = std::isfinite(longest);
    }
    if (!finite) {
      std::ostringstream message;
      message << "natural law: the step of body " << b << " (parameters " << start_ + 10 * b
              << "..) is not finite: the input u = Y' sigma left double precision";
      throw SimulationError{message.str(), time};
    }
    const Eigen::Vector4d w = eigen.eigenvalues() * (kStepLimit / std::max(longest, kStepLimit));
    Matrix4& next = F_next_[static_cast<size_t>(b)];
    next = (F * eigen.eigenvectors()) * (0.5 * w).array().exp().matrix().asDiagonal();
    parameters(next * next.transpose(), out.data() + start_ + 10 * b);
  }
}

}  // namespace pinadapt
