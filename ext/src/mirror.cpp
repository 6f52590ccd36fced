#include "mirror.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "errors.hpp"

namespace pinadapt {

namespace {

// As pinadapt.laws.barrier: Newton iterations of one period's exact step at most, the
// bound on the next decrement below which it is solved, and the radius within which the
// kept Hessian serves.
const int kMaxIterations = 100;
const double kTolerance = 1e-8;
const double kRadius = 0.25;
const double kInfinity = std::numeric_limits<double>::infinity();

std::string not_finite(const std::string& label, Eigen::Index body, const char* where) {
  std::ostringstream out;
  out << label << ": the step of body " << body << where
      << " is not finite: the input u = Y' sigma left double precision";
  return out.str();
}

}  // namespace

MirrorPart::MirrorPart(const Vector& initial, const Vector& gain, const Vector& lower,
                       Eigen::Index bodies_start, const Vector& weights, const Matrix& G,
                       const Matrix& basis, std::string label)
    : initial_(initial),
      x_(initial),
      next_(initial),
      gain_(gain),
      lower_(lower),
      weights_(weights),
      start_(bodies_start),
      bodies_(weights.size()),
      m_(10 * weights.size()),
      diagonal_(G.cols() == 1),
      label_(std::move(label)),
      floor_(weights.size() ? weights.minCoeff() : 1.0) {
  const Eigen::Index n = initial.size();
  if (gain.size() != n || lower.size() != n || bodies_start < 0 || bodies_start + m_ > n)
    throw InputError{"add_mirror_part: gain, lower and the bodies must fit the estimate"};
  if (G.rows() != m_ || (G.cols() != 1 && G.cols() != m_) || basis.rows() != 10 ||
      basis.cols() != 16)
    throw InputError{"add_mirror_part: G must be (10 nb, 10 nb) or (10 nb, 1), basis (10, 16)"};
  if (diagonal_)
    G_diagonal_ = G.col(0);
  else
    G_ = G;
  // With dJ/dpi_k = sum of v e_i e_j' over its nonzero entries: tr(J^-1 dJ/dpi_k) = sum v
  // J^-1(j, i), and tr(J^-1 dJ/dpi_k J^-1 dJ/dpi_l) = sum v u J^-1(j, p) J^-1(q, i) over
  // (i, j, v) of k and (p, q, u) of l.
  std::vector<std::vector<Term>> entries(10);  // (i, j, v) of each dJ/dpi_k
  for (Eigen::Index k = 0; k < 10; ++k) {
    Matrix4 E;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        E(i, j) = basis(k, 4 * i + j);
        if (E(i, j) != 0.0) entries[static_cast<size_t>(k)].push_back({i, j, E(i, j)});
      }
    basis_.push_back(E);
  }
  for (size_t k = 0; k < 10; ++k) {
    std::vector<Term> trace;
    for (const Term& e : entries[k]) trace.push_back({e.b + 4 * e.a, 0, e.value});
    trace_terms_.push_back(trace);
    for (size_t l = 0; l <= k; ++l) {
      pair_start_.push_back(pair_terms_.size());
      for (const Term& e : entries[k])
        for (const Term& f : entries[l])
          pair_terms_.push_back({e.b + 4 * f.a, f.b + 4 * e.a, e.value * f.value});
    }
  }
  pair_start_.push_back(pair_terms_.size());
  for (Vector* v : {&point_, &drive_, &gradient_, &target_, &residual_, &step_, &following_,
                    &z_, &reference_, &gradient_x_, &z_next_, &gradient_next_, &pushed_})
    v->setZero(m_);
  for (Matrix4s* list : {&J_, &J_inverse_, &J_following_, &J_following_inverse_})
    list->resize(static_cast<size_t>(bodies_));
  blocks_.resize(static_cast<size_t>(bodies_));
  barrier_reference_.resize(static_cast<size_t>(bodies_));
  block_llt_.resize(static_cast<size_t>(bodies_));
  block_lu_.resize(static_cast<size_t>(bodies_));
  block_uses_lu_.assign(static_cast<size_t>(bodies_), 0);
  reset();
  if (diagonal_) return;
  H_.setZero(m_, m_);
  std::vector<Eigen::Index> coupled;  // the rows of G with an entry off its diagonal
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    Body body;
    body.offset = static_cast<Eigen::Index>(coupled.size());
    for (Eigen::Index k = 0; k < 10; ++k) {
      const Eigen::Index i = 10 * b + k;
      const bool off_diagonal = (G_.row(i).array() != 0.0).count() > (G_(i, i) != 0.0);
      (off_diagonal ? body.coupled : body.uncoupled).push_back(k);
      if (off_diagonal) coupled.push_back(i);
    }
    const auto nu = static_cast<Eigen::Index>(body.uncoupled.size());
    const auto nc = static_cast<Eigen::Index>(body.coupled.size());
    body.H_uu.setZero(nu, nu);
    body.W.setZero(nu, nc);
    body.y.setZero(nu);
    body.llt = Eigen::LLT<Matrix>(nu);
    body_.push_back(std::move(body));
  }
  const auto mc = static_cast<Eigen::Index>(coupled.size());
  G_coupled_.resize(mc, mc);
  for (Eigen::Index i = 0; i < mc; ++i)
    for (Eigen::Index j = 0; j < mc; ++j) G_coupled_(i, j) = G_(coupled[i], coupled[j]);
  S_.setZero(mc, mc);
  r_coupled_.setZero(mc);
  llt_ = Eigen::LLT<Matrix>(mc);
}

MirrorPart::Vector MirrorPart::state() const {
  Vector state(state_size());
  state << x_, z_, reference_, squared_distance_;
  return state;
}

void MirrorPart::set(const Eigen::Ref<const Vector>& state) {
  const Eigen::Index n = x_.size();
  x_ = state.head(n);
  z_ = state.segment(n, m_);
  reference_ = state.segment(n + m_, m_);
  squared_distance_ = state[n + 2 * m_];
  if (bodies_ == 0) return;
  if (std::isfinite(squared_distance_)) {  // the kept Hessian, computed again at its reference
    point_ = reference_;
    inverses_at_point();
    keep();
    squared_distance_ = state[n + 2 * m_];
  }
  point_ = x_.segment(start_, m_);
  inverses_at_point();
  gradient(point_, J_inverse_, gradient_x_);
}

void MirrorPart::reset() {
  // DualMirror at the start: z = grad psi(x_0), no Hessian kept.
  x_ = initial_;
  squared_distance_ = kInfinity;
  if (bodies_ == 0) return;
  point_ = x_.segment(start_, m_);
  reference_ = point_;
  inverses_at_point();
  gradient(point_, J_inverse_, gradient_x_);
  z_ = gradient_x_;
}

void MirrorPart::accept() {
  x_.swap(next_);
  if (bodies_ == 0) return;
  z_.swap(z_next_);
  gradient_x_.swap(gradient_next_);
  squared_distance_ = squared_distance_next_;
}

void MirrorPart::trial(const Eigen::Ref<const Vector>& u, double dt, double time) {
  // BarrierLaw.update: the projected gradient step everywhere, then the bodies' mirror step
  // (DualMirror.step).
  for (Eigen::Index i = 0; i < x_.size(); ++i)
    next_[i] = std::max(x_[i] + (dt * gain_[i]) * u[i], lower_[i]);
  if (bodies_ == 0) return;
  drive_ = dt * u.segment(start_, m_);
  if (!drive_.allFinite()) {
    Eigen::Index body = 0;
    while (drive_.segment(10 * body, 10).allFinite()) ++body;
    std::ostringstream where;
    where << " (parameters " << start_ + 10 * body << "..)";
    throw SimulationError{not_finite(label_, body, where.str().c_str()), time};
  }
  target_ = z_ + drive_;
  point_ = x_.segment(start_, m_);
  if (std::isinf(squared_distance_)) {
    inverses_at_point();
    keep();
  }
  const bool fresh = squared_distance_ == 0.0;
  residual_ = gradient_x_ - target_;
  double length = chord(time);
  if (std::sqrt(squared_distance_) + length > kRadius && !fresh) {
    inverses_at_point();
    keep();
    length = chord(time);
  }
  z_next_ = target_;
  following_ = point_ - step_;
  if (std::sqrt(squared_distance_) + length <= kRadius) {
    pseudo_inertia(following_, J_following_);
    if (positive_definite(J_following_, J_following_inverse_)) {
      const double moved = (point_ - reference_).dot(pushed_);
      squared_distance_next_ =
          std::max(squared_distance_ - 2.0 * moved / floor_ + length * length, 0.0);
      gradient(following_, J_following_inverse_, gradient_next_);
      next_.segment(start_, m_) = following_;
      return;
    }
  }
  squared_distance_ = kInfinity;  // the exact step computes its own Hessians
  inverses_at_point();
  exact(time);
  squared_distance_next_ = kInfinity;
  gradient_next_ = gradient_;
  next_.segment(start_, m_) = point_;
}

void MirrorPart::inverses_at_point() {
  pseudo_inertia(point_, J_);
  for (Eigen::Index b = 0; b < bodies_; ++b)
    J_inverse_[static_cast<size_t>(b)] = J_[static_cast<size_t>(b)].inverse();
}

void MirrorPart::pseudo_inertia(const Vector& p, Matrix4s& J) const {
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    Matrix4& out = J[static_cast<size_t>(b)];
    out.setZero();
    for (Eigen::Index k = 0; k < 10; ++k) out += p[10 * b + k] * basis_[static_cast<size_t>(k)];
  }
}

bool MirrorPart::positive_definite(const Matrix4s& J, Matrix4s& inverse) const {
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    const Matrix4& body = J[static_cast<size_t>(b)];
    Matrix4& body_inverse = inverse[static_cast<size_t>(b)];
    Eigen::LLT<Matrix4> llt(body);
    bool known = false;
    if (llt.info() == Eigen::Success) {
      body_inverse = body.inverse();
      // smallest eigenvalue >= 1 / tr J^-1 and largest <= tr J: enough when far from the
      // bound; else the eigenvalues decide
      known = 1.0 / body_inverse.trace() > 1e-12 * body.trace();
    }
    if (!known) {
      const Eigen::Vector4d eigenvalues =
          Eigen::SelfAdjointEigenSolver<Matrix4>(body, Eigen::EigenvaluesOnly).eigenvalues();
      if (!(eigenvalues[0] > 1e-12 * eigenvalues[3])) return false;
      body_inverse = body.inverse();
    }
  }
  return true;
}

void MirrorPart::gradient(const Vector& p, const Matrix4s& inverse, Vector& out) const {
  if (diagonal_)
    out = G_diagonal_.cwiseProduct(p);
  else
    out.noalias() = G_ * p;
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    const double* entries = inverse[static_cast<size_t>(b)].data();  // column-major
    const double w = weights_[b];
    for (size_t k = 0; k < 10; ++k) {
      double trace = 0.0;
      for (const Term& t : trace_terms_[k]) trace += t.value * entries[t.a];
      out[10 * b + static_cast<Eigen::Index>(k)] -= w * trace;
    }
  }
}

void MirrorPart::barrier_blocks(const Matrix4s& inverse) {
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    const double* entries = inverse[static_cast<size_t>(b)].data();  // column-major
    const double w = weights_[b];
    Block& block = blocks_[static_cast<size_t>(b)];
    size_t pair = 0;
    for (size_t k = 0; k < 10; ++k) {
      for (size_t l = 0; l <= k; ++l, ++pair) {
        double sum = 0.0;
        for (size_t i = pair_start_[pair]; i < pair_start_[pair + 1]; ++i) {
          const Term& t = pair_terms_[i];
          sum += t.value * entries[t.a] * entries[t.b];
        }
        const auto row = static_cast<Eigen::Index>(k), col = static_cast<Eigen::Index>(l);
        block(row, col) = block(col, row) = w * sum;
      }
    }
  }
}

void MirrorPart::keep() {
  barrier_blocks(J_inverse_);
  barrier_reference_ = blocks_;
  factor();
  reference_ = point_;
  squared_distance_ = 0.0;
}

void MirrorPart::factor() {
  use_lu_ = false;
  if (diagonal_) {  // the bodies decouple: nb factors of 10 x 10
    for (Eigen::Index b = 0; b < bodies_; ++b) {
      const auto i = static_cast<size_t>(b);
      Block& block = blocks_[i];
      block.diagonal() += G_diagonal_.segment<10>(10 * b);
      block_llt_[i].compute(block);
      block_uses_lu_[i] = block_llt_[i].info() != Eigen::Success;
      if (block_uses_lu_[i]) block_lu_[i].compute(block);
    }
    return;
  }
  if (coupled_factor()) return;
  H_ = G_;  // rounding made a pivot fail: LU of the whole H
  for (Eigen::Index b = 0; b < bodies_; ++b)
    H_.block<10, 10>(10 * b, 10 * b) += blocks_[static_cast<size_t>(b)];
  lu_.compute(H_);
  use_lu_ = true;
}

bool MirrorPart::coupled_factor() {
  // H = [H_uu H_uc; H_cu H_cc] with H_uu and H_uc block diagonal by body (G is diagonal
  // on the uncoupled rows): S = H_cc - sum_b H_cu,b H_uu,b^-1 H_uc,b = S's L L'.
  S_ = G_coupled_;
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    Body& body = body_[static_cast<size_t>(b)];
    const Block& B = blocks_[static_cast<size_t>(b)];
    const auto& u = body.uncoupled;
    const auto& c = body.coupled;
    const auto nu = static_cast<Eigen::Index>(u.size());
    const auto nc = static_cast<Eigen::Index>(c.size());
    for (Eigen::Index i = 0; i < nc; ++i)
      for (Eigen::Index j = 0; j < nc; ++j) S_(body.offset + i, body.offset + j) += B(c[i], c[j]);
    if (nu == 0) continue;
    for (Eigen::Index i = 0; i < nu; ++i) {
      for (Eigen::Index j = 0; j < nu; ++j) body.H_uu(i, j) = B(u[i], u[j]);
      body.H_uu(i, i) += G_(10 * b + u[i], 10 * b + u[i]);
      for (Eigen::Index j = 0; j < nc; ++j) body.W(i, j) = B(u[i], c[j]);
    }
    body.llt.compute(body.H_uu);
    if (body.llt.info() != Eigen::Success) return false;
    body.llt.matrixL().solveInPlace(body.W);
    S_.block(body.offset, body.offset, nc, nc).noalias() -= body.W.transpose() * body.W;
  }
  llt_.compute(S_);
  return llt_.info() == Eigen::Success;
}

double MirrorPart::solve(double time) {
  if (use_lu_) {
    step_ = lu_.solve(residual_);
  } else if (diagonal_) {
    for (Eigen::Index b = 0; b < bodies_; ++b) {
      const auto i = static_cast<size_t>(b);
      const auto r = residual_.segment<10>(10 * b);
      if (block_uses_lu_[i])
        step_.segment<10>(10 * b) = block_lu_[i].solve(r);
      else
        step_.segment<10>(10 * b) = block_llt_[i].solve(r);
    }
  } else {
    coupled_solve();
  }
  const double length = std::sqrt(std::max(step_.dot(residual_), 0.0) / floor_);
  if (!std::isfinite(length)) {
    Eigen::Index body = 0;
    for (Eigen::Index b = 0; b < bodies_; ++b) {
      const auto part = step_.segment<10>(10 * b).cwiseProduct(residual_.segment<10>(10 * b));
      if (!part.allFinite()) {
        body = b;
        break;
      }
    }
    throw SimulationError{not_finite(label_, body, ""), time};
  }
  return length;
}

double MirrorPart::chord(double time) {
  solve(time);
  for (Eigen::Index b = 0; b < bodies_; ++b)
    pushed_.segment<10>(10 * b).noalias() =
        barrier_reference_[static_cast<size_t>(b)] * step_.segment<10>(10 * b);
  return std::sqrt(std::max(step_.dot(pushed_), 0.0) / floor_);
}

void MirrorPart::coupled_solve() {
  // S s_c = r_c - sum_b W_b' y_b with y_b = L_b^-1 r_u,b, then s_u,b = L_b^-T (y_b - W_b
  // s_c,b).
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    Body& body = body_[static_cast<size_t>(b)];
    const auto nc = static_cast<Eigen::Index>(body.coupled.size());
    for (Eigen::Index i = 0; i < nc; ++i)
      r_coupled_[body.offset + i] = residual_[10 * b + body.coupled[static_cast<size_t>(i)]];
    if (body.uncoupled.empty()) continue;
    for (size_t i = 0; i < body.uncoupled.size(); ++i)
      body.y[static_cast<Eigen::Index>(i)] = residual_[10 * b + body.uncoupled[i]];
    body.llt.matrixL().solveInPlace(body.y);
    r_coupled_.segment(body.offset, nc).noalias() -= body.W.transpose() * body.y;
  }
  llt_.solveInPlace(r_coupled_);  // now s_c
  for (Eigen::Index b = 0; b < bodies_; ++b) {
    Body& body = body_[static_cast<size_t>(b)];
    const auto nc = static_cast<Eigen::Index>(body.coupled.size());
    for (Eigen::Index i = 0; i < nc; ++i)
      step_[10 * b + body.coupled[static_cast<size_t>(i)]] = r_coupled_[body.offset + i];
    if (body.uncoupled.empty()) continue;
    body.y.noalias() -= body.W * r_coupled_.segment(body.offset, nc);
    body.llt.matrixU().solveInPlace(body.y);
    for (size_t i = 0; i < body.uncoupled.size(); ++i)
      step_[10 * b + body.uncoupled[i]] = body.y[static_cast<Eigen::Index>(i)];
  }
}

void MirrorPart::exact(double time) {
  // pinadapt.laws.barrier.mirror_step from point_ (J_inverse_ its J^-1) to target_.
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    gradient(point_, J_inverse_, gradient_);
    barrier_blocks(J_inverse_);
    factor();
    residual_ = gradient_ - target_;
    const double decrement = solve(time);
    const bool damped = decrement > 0.25;
    following_ = point_ - step_ / (damped ? 1.0 + decrement : 1.0);
    // Every damped iterate is consistent in exact arithmetic; one that rounding pushed out
    // is not taken (the bodies keep their last consistent iterate).
    pseudo_inertia(following_, J_following_);
    if (!positive_definite(J_following_, J_following_inverse_)) break;
    point_.swap(following_);
    J_.swap(J_following_);
    J_inverse_.swap(J_following_inverse_);
    // after a full step the decrement is at most (lambda / (1 - lambda))^2
    const double bound = decrement / (1.0 - decrement);
    const bool solved = !damped && bound * bound < kTolerance;
    if (solved || step_.cwiseAbs().maxCoeff() <= 1e-13 * point_.cwiseAbs().maxCoeff()) break;
  }
  gradient(point_, J_inverse_, gradient_);
}

}  // namespace pinadapt
