// pinadapt.laws.natural.NaturalLaw, compiled: the exact geodesic step of each body's
// pseudo-inertia J = F F' (J+ = F exp(gamma_b dt F' U F) F', with the leakage toward the
// prior and the step limit) and the projected gradient step of its other entries. The
// Python law is the reference; see its docstring for the equations.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

namespace pinadapt {

class NaturalPart {
 public:
  using Vector = Eigen::VectorXd;
  using Matrix = Eigen::MatrixXd;

  NaturalPart() = default;
  // The law after its reset: gradient (n,) its per-entry gain (SI), lower (n,) -inf or 0
  // where the gradient step is projected, prior (n,) the estimate it leaks toward, rate
  // rho [1/s], bodies_start where its 10 nb body parameters start, rates (nb,) gamma_b,
  // factor (4 nb, 4) each body's F (rows 4b..4b+3), its value at reset too. Throws
  // InputError.
  NaturalPart(const Vector& gradient, const Vector& lower, const Vector& prior, double rate,
              Eigen::Index bodies_start, const Vector& rates, const Matrix& factor);

  // The estimate after a period of input u (n,) from theta (n,) into out (F after it kept
  // for accept); throws SimulationError (at ``time``) when a body's step is not finite.
  void trial(const Eigen::Ref<const Vector>& theta, const Eigen::Ref<const Vector>& u,
             double dt, double time, Eigen::Ref<Vector> out);
  void accept() { F_.swap(F_next_); }
  void reset() { F_ = F_prior_; }
  Matrix factor() const;  // (4 nb, 4)
  void set_factor(const Eigen::Ref<const Matrix>& factor);
  Eigen::Index bodies() const { return static_cast<Eigen::Index>(F_.size()); }

 private:
  using Matrix4 = Eigen::Matrix4d;
  using Matrix4s = std::vector<Matrix4, Eigen::aligned_allocator<Matrix4>>;

  Vector gradient_, lower_, prior_, rates_;
  double rate_ = 0.0;
  Eigen::Index start_ = 0;
  Matrix4s F_, F_next_, F_prior_;
};

}  // namespace pinadapt
