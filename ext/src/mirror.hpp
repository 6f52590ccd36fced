// One part of a law of the barrier family (pinadapt.laws.barrier.BarrierLaw and the two
// parts of pinadapt.laws.barrier_natural.BarrierNaturalLaw), compiled: the mirror step of
// its bodies for psi(x) = x' G x / 2 - sum_b w_b log det J_b(x) (pinadapt.laws.barrier.
// DualMirror: the dual point z, a chord step with the Hessian kept from an earlier estimate,
// the exact damped-Newton step of mirror_step when the step is long) and the projected
// gradient step of its other entries. The Python code is the reference; see its docstrings
// for the equations.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/StdVector>

namespace pinadapt {

class MirrorPart {
 public:
  using Vector = Eigen::VectorXd;
  using Matrix = Eigen::MatrixXd;

  // initial (n,): the part's estimate after its reset; gain (n,): its diagonal Gamma (SI);
  // lower (n,): -inf, or 0 where the gradient step is projected; bodies_start: where its
  // 10 nb body parameters start in it (nb = weights.size()); weights (nb,) > 0; G: the
  // quadratic's matrix (10 nb, 10 nb), or (10 nb, 1) for a diagonal one; basis (10, 16):
  // dJ/dpi_k, each 4 x 4 row-major; label: "barrier law" (errors name it). Throws InputError.
  MirrorPart(const Vector& initial, const Vector& gain, const Vector& lower,
             Eigen::Index bodies_start, const Vector& weights, const Matrix& G,
             const Matrix& basis, std::string label);

  // The state: the estimate (n,), then DualMirror.state(): z (10 nb,), the reference
  // (10 nb,) and the squared distance (1).
  Eigen::Index state_size() const { return x_.size() + 2 * m_ + 1; }
  Vector state() const;
  void set(const Eigen::Ref<const Vector>& state);  // the Hessian computed at the reference
  void reset();
  const Vector& next() const { return next_; }
  // The estimate after a period of input u (n,) into next(); throws SimulationError (at
  // ``time``) when the step is not finite.
  void trial(const Eigen::Ref<const Vector>& u, double dt, double time);
  void accept();

 private:
  using Matrix4 = Eigen::Matrix4d;
  using Block = Eigen::Matrix<double, 10, 10>;
  using Matrix4s = std::vector<Matrix4, Eigen::aligned_allocator<Matrix4>>;
  using Blocks = std::vector<Block, Eigen::aligned_allocator<Block>>;

  // J_ and J_inverse_ at point_.
  void inverses_at_point();
  // J_b of the body parameters p (10 nb,) into J.
  void pseudo_inertia(const Vector& p, Matrix4s& J) const;
  // Whether every J_b is positive definite beyond rounding (smallest eigenvalue above
  // 1e-12 times the largest, as pinadapt.laws.barrier._positive_definite); their inverses
  // into inverse.
  bool positive_definite(const Matrix4s& J, Matrix4s& inverse) const;
  // grad psi = G p - w_b tr(J_b^-1 dJ/dpi_k) at the bodies p from their J^-1, into gradient.
  void gradient(const Vector& p, const Matrix4s& inverse, Vector& gradient) const;
  // The barrier's Hessian blocks w_b tr(J_b^-1 dJ/dpi_k J_b^-1 dJ/dpi_l) into blocks_, from
  // inverse.
  void barrier_blocks(const Matrix4s& inverse);
  // Factor H = G + the barrier's blocks_ (kept until the next factor()).
  void factor();
  // A G that is not diagonal: the entries that G does not couple (its row is diagonal) are
  // eliminated body by body, then a Cholesky of the Schur complement on the coupled ones
  // (H is SPD, so this is H's Cholesky in that order); false if one fails.
  bool coupled_factor();
  // step_ = H^-1 residual_ with the kept factor; returns its length sqrt(step' residual /
  // floor); throws SimulationError (at ``time``) when it is not finite.
  double solve(double time);
  void coupled_solve();
  // The chord step: solve(), then pushed_ = B_0 step_ (B_0: the barrier's blocks kept with
  // the factor); returns the step's length sqrt(step' B_0 step / floor) in B_0's norm.
  double chord(double time);
  // Keep the Hessian at point_ (whose J^-1 is J_inverse_), and the barrier's blocks:
  // reference_ = point_, distance 0.
  void keep();
  // The exact step to target_ from point_ by damped Newton (pinadapt.laws.barrier.
  // mirror_step), into point_, J_inverse_ and gradient_.
  void exact(double time);

  Vector initial_, x_, next_, gain_, lower_, weights_;
  // DualMirror's state (z_, reference_, squared_distance_: ||x - reference||^2 in the kept
  // barrier Hessian's norm, inf when none is kept), the gradient at x_, and their trial
  // values; B_0 step.
  Vector z_, reference_, gradient_x_, z_next_, gradient_next_, pushed_;
  double squared_distance_ = 0.0, squared_distance_next_ = 0.0;
  Eigen::Index start_, bodies_, m_;
  bool diagonal_;
  Vector G_diagonal_;
  Matrix G_;
  Matrix4s basis_;  // (10): dJ / dpi_k
  // tr(J^-1 dJ/dpi_k) = sum of value J^-1(a) over trace_terms_[k]; the Hessian's (k, l)
  // (l <= k) = sum of value J^-1(a) J^-1(b) over the terms from pair_start_[p] to the next
  // one (p = k (k + 1) / 2 + l); a, b: entries of J^-1 in column-major order.
  struct Term {
    int a, b;
    double value;
  };
  std::vector<std::vector<Term>> trace_terms_;
  std::vector<Term> pair_terms_;
  std::vector<size_t> pair_start_;  // (56)
  std::string label_;
  double floor_;
  // Work buffers.
  Vector point_, drive_, gradient_, target_, residual_, step_, following_;
  Matrix4s J_, J_inverse_, J_following_, J_following_inverse_;
  Blocks blocks_, barrier_reference_;
  // The kept factor: a diagonal G's per-body Cholesky (or LU where rounding failed it), a
  // coupled G's body_ and llt_ below, or the LU of the whole H_ (use_lu_).
  std::vector<Eigen::LLT<Block>, Eigen::aligned_allocator<Eigen::LLT<Block>>> block_llt_;
  std::vector<Eigen::PartialPivLU<Block>, Eigen::aligned_allocator<Eigen::PartialPivLU<Block>>>
      block_lu_;
  std::vector<char> block_uses_lu_;
  Matrix H_;  // the whole H, for the fallback
  Eigen::PartialPivLU<Matrix> lu_;
  bool use_lu_ = false;
  // coupled_step: per body its uncoupled and coupled entries (0..9) and where its coupled
  // ones start in the Schur complement S (the coupled entries in theta's order).
  struct Body {
    std::vector<Eigen::Index> uncoupled, coupled;
    Eigen::Index offset = 0;
    Matrix H_uu, W;  // H_uu = L L'; W = L^-1 H_uc
    Vector y;        // L^-1 r_u
    Eigen::LLT<Matrix> llt;
  };
  std::vector<Body> body_;
  Matrix G_coupled_, S_;
  Vector r_coupled_;
  Eigen::LLT<Matrix> llt_;  // of S
};

}  // namespace pinadapt
