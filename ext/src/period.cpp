#include "period.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/regressor.hpp>

namespace pinadapt {

namespace {

// 1 / (2 sqrt 2), as in pinadapt.model.regressor.
const double kTwoCallPlus = 0.5 / std::sqrt(2.0);
// Step [rad or m] of the central difference along dq, as pinadapt.model.filtered.
const double kDifferenceStep = 1e-5;

bool is_diagonal(const Matrix& m) {
  Matrix off = m;
  off.diagonal().setZero();
  return (off.array() == 0.0).all();
}

std::string number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}

}  // namespace

Period::Period(const pinocchio::Model& model, int calls, bool armature, const Matrix& K,
               double K_bandwidth, const Matrix& Lambda, double sign_width,
               const Vector& initial, const std::vector<std::string>& names)
    : model_(model),
      free_(model),
      data_(free_),
      calls_(calls),
      nv_(model.nv),
      n_inertial_(10 * (model.njoints - 1)),
      p_(n_inertial_ + (armature ? model.nv : 0)),
      n_(p_ + 2 * model.nv),
      armature_(armature),
      K_(K),
      Lambda_(Lambda),
      K_bandwidth_(K_bandwidth),
      K_diagonal_(K.diagonal()),
      Lambda_diagonal_(Lambda.diagonal()),
      K_is_diagonal_(is_diagonal(K)),
      Lambda_is_diagonal_(is_diagonal(Lambda)),
      sign_width_(sign_width),
      initial_(initial),
      theta_(initial),
      theta_next_(initial),
      u_(Vector::Zero(n_)),
      names_(names) {
  if (calls != 2 && calls != 3) throw InputError{"calls must be 2 or 3"};
  if (K.rows() != nv_ || K.cols() != nv_ || Lambda.rows() != nv_ || Lambda.cols() != nv_)
    throw InputError{"K and Lambda must be (nv, nv)"};
  if (initial.size() != n_ || static_cast<Eigen::Index>(names.size()) != n_)
    throw InputError{"initial estimate and names must have n_parameters + 2 nv entries"};
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
    if (model.nqs[j] == 2) continuous_.push_back(model.idx_qs[j]);
  for (Vector* v : {&error_, &de_, &dq_r_, &ddq_r_, &sigma_, &sign_, &plus_, &minus_, &scratch_,
                    &tau_})
    v->setZero(nv_);
  zero_.setZero(nv_);
  q_checked_.setZero(model.nq);
  q_des_checked_.setZero(model.nq);
  Y_.setZero(nv_, n_inertial_);
}

void Period::set_mimic(const pinocchio::Model& free, const Matrix& Q, const Vector& c,
                       const Matrix& G) {
  if (free.njoints != model_.njoints || Q.rows() != free.nq || Q.cols() != model_.nq ||
      c.size() != free.nq || G.rows() != free.nv || G.cols() != model_.nv) {
    std::ostringstream out;
    out << "set_mimic: the free model (" << free.njoints << " joints, nq " << free.nq
        << ", nv " << free.nv << ") and Q (" << Q.rows() << ", " << Q.cols() << "), c ("
        << c.size() << ",), G (" << G.rows() << ", " << G.cols()
        << ") do not fit the robot's model (" << model_.njoints << " joints, nq "
        << model_.nq << ", nv " << model_.nv << ")";
    throw InputError{out.str()};
  }
  mimic_ = true;
  free_ = free;
  data_ = pinocchio::Data(free_);
  Q_ = Q;
  c_ = c;
  G_ = G;
  q_free_.setZero(free.nq);
  for (Vector* v : {&plus_free_, &minus_free_, &ddq_free_, &zero_free_, &sigma_free_,
                    &M_sigma_free_})
    v->setZero(free.nv);
  Y_free_.setZero(free.nv, n_inertial_);
}

void Period::add_fixed(Eigen::Index start, Eigen::Index size) {
  Segment s;
  s.kind = Segment::Fixed;
  s.start = start;
  s.size = size;
  segments_.push_back(s);
}

void Period::add_gradient(Eigen::Index start, const Matrix& gamma) {
  Segment s;
  s.kind = Segment::Gradient;
  s.start = start;
  s.size = gamma.rows();
  s.diagonal = is_diagonal(gamma);
  s.gamma_diagonal = gamma.diagonal();
  s.gamma = gamma;
  segments_.push_back(s);
}

void Period::add_exponential(Eigen::Index start, const Vector& scale, const Vector& z_per_u,
                             double half_limit) {
  Segment s;
  s.kind = Segment::Exponential;
  s.start = start;
  s.size = scale.size();
  s.two_c = 2.0 * scale;
  s.z_per_u = z_per_u;
  s.half_limit = half_limit;
  s.z_cap = std::log(half_limit) + 1.0;
  s.z.setZero(s.size);
  s.z_next.setZero(s.size);
  s.z_frozen.setZero(s.size);
  segments_.push_back(s);
}

void Period::add_mirror(Eigen::Index start, Eigen::Index size) {
  check_slice(start, size, "add_mirror");
  Segment s;
  s.kind = Segment::Mirror;
  s.start = start;
  s.size = size;
  segments_.push_back(s);
}

void Period::add_mirror_part(const Vector& initial, const Vector& gain, const Vector& lower,
                             Eigen::Index bodies_start, const Vector& weights, const Matrix& G,
                             const Matrix& basis, const std::string& label) {
  if (segments_.empty() || segments_.back().kind != Segment::Mirror ||
      segments_.back().size != initial.size())
    throw InputError{"add_mirror_part: after add_mirror, with the mirror segment's size"};
  segments_.back().parts.emplace_back(initial, gain, lower, bodies_start, weights, G, basis,
                                      label);
}

void Period::add_natural(Eigen::Index start, const Vector& gradient, const Vector& lower,
                         const Vector& prior, double rate, Eigen::Index bodies_start,
                         const Vector& rates, const Matrix& factor) {
  check_slice(start, gradient.size(), "add_natural");
  Segment s;
  s.kind = Segment::Natural;
  s.start = start;
  s.size = gradient.size();
  s.natural = NaturalPart(gradient, lower, prior, rate, bodies_start, rates, factor);
  segments_.push_back(std::move(s));
}

void Period::set_prediction(double bandwidth) {
  if (!(std::isfinite(bandwidth) && bandwidth > 0))
    throw InputError{"set_prediction: the bandwidth must be a positive number, got " +
                     number(bandwidth)};
  predicts_ = true;
  bandwidth_ = bandwidth;
  for (Matrix* m : {&W_, &B_, &B_previous_, &mean_}) m->setZero(nv_, n_);
  for (Matrix* m : {&A_, &A_previous_}) m->setZero(nv_, p_);
  for (Matrix* m : {&forward_, &backward_}) m->setZero(nv_, n_inertial_);
  for (Vector* v : {&tau_f_, &torque_previous_, &prediction_error_, &h_dq_, &dq_copy_})
    v->setZero(nv_);
  q_step_.setZero(model_.nq);
  has_previous_ = false;
  alpha_dt_ = alpha_ = 0.0;
}

void Period::add_composite(Eigen::Index start, const Matrix& P, double kappa,
                           bool least_squares, double forgetting, double bound) {
  if (!predicts_) throw InputError{"add_composite: set_prediction first"};
  if (P.rows() != P.cols()) throw InputError{"add_composite: P must be square"};
  check_slice(start, P.rows(), "add_composite");
  Segment s;
  s.kind = Segment::Composite;
  s.start = start;
  s.size = P.rows();
  s.P = s.P_initial = s.P_next = s.transposed = P;
  s.PWt.setZero(s.size, nv_);
  s.solved.setZero(nv_, s.size);
  s.inner.setZero(nv_, nv_);
  s.lu = Eigen::PartialPivLU<Matrix>(nv_);
  s.drive.setZero(s.size);
  s.step.setZero(s.size);
  s.P_is_diagonal = !least_squares && is_diagonal(P);
  s.P_diagonal = P.diagonal();
  s.kappa = kappa;
  s.least_squares = least_squares;
  s.forgetting = forgetting;
  s.bound = bound;
  segments_.push_back(std::move(s));
}

void Period::check_slice(Eigen::Index start, Eigen::Index size, const char* name) const {
  if (start < 0 || size < 0 || start + size > n_) {
    std::ostringstream out;
    out << name << ": the slice [" << start << ", " << start + size
        << ") is not within the estimate's " << n_ << " entries";
    throw InputError{out.str()};
  }
}

void Period::add_leak(Eigen::Index start, double rate, const Matrix& inverse_gain,
                      const Vector& prior) {
  Modifier m;
  m.kind = Modifier::Leak;
  m.start = start;
  m.size = prior.size();
  check_slice(start, m.size, "add_leak");
  if (inverse_gain.rows() != m.size || inverse_gain.cols() != m.size)
    throw InputError{"add_leak: the inverse gain must be (size, size) of the prior's size"};
  m.rate = rate;
  m.diagonal = is_diagonal(inverse_gain);
  m.scaled_inverse = rate * inverse_gain.diagonal();  // as LeakLaw: (rate G0^-1) * change
  m.inverse = inverse_gain;
  m.prior = prior;
  change_.setZero(n_);
  modifiers_.push_back(m);
}

void Period::add_dead_zone(Eigen::Index start, Eigen::Index size, double width) {
  check_slice(start, size, "add_dead_zone");
  Modifier m;
  m.kind = Modifier::DeadZone;
  m.start = start;
  m.size = size;
  m.width = width;
  modifiers_.push_back(m);
}

void Period::add_projection(Eigen::Index start, const Vector& lower, const Vector& upper) {
  check_slice(start, lower.size(), "add_projection");
  if (upper.size() != lower.size())
    throw InputError{"add_projection: lower and upper must have the same size"};
  Modifier m;
  m.kind = Modifier::Projection;
  m.start = start;
  m.size = lower.size();
  m.lower = lower;
  m.upper = upper;
  modifiers_.push_back(m);
  projects_ = true;
  u_frozen_.setZero(n_);
  theta_frozen_.setZero(n_);
  for (std::vector<char>* flags : {&overflowed_, &overflowed_frozen_, &projected_})
    flags->assign(static_cast<size_t>(n_), 0);
}

bool Period::covered() const {
  Eigen::Index next = 0;
  for (const Segment& s : segments_) {
    if (s.start != next) return false;
    next += s.size;
  }
  return next == n_;
}

void Period::reset() {
  theta_ = initial_;
  for (Segment& s : segments_) {
    if (s.kind == Segment::Exponential) s.z.setZero();
    for (MirrorPart& part : s.parts) part.reset();
    if (s.kind == Segment::Composite) s.P = s.P_initial;
    if (s.kind == Segment::Natural) s.natural.reset();
  }
  if (predicts_) {
    W_.setZero();
    tau_f_.setZero();
    torque_previous_.setZero();
    has_previous_ = false;
  }
  time_ = 0.0;
}

void Period::restore(const Eigen::Ref<const Vector>& theta, const Eigen::Ref<const Vector>& z,
                     const Eigen::Ref<const Vector>& mirror, double time) {
  if (theta.size() != n_ || z.size() != n_ || mirror.size() != mirror_state().size())
    throw std::invalid_argument(
        "restore: theta and z must have the estimate's size, mirror mirror_state()'s");
  theta_ = theta;
  Eigen::Index next = 0;
  for (Segment& s : segments_) {
    if (s.kind == Segment::Exponential) s.z = z.segment(s.start, s.size);
    for (MirrorPart& part : s.parts) {
      part.set(mirror.segment(next, part.state_size()));
      next += part.state_size();
    }
  }
  time_ = time;
}

Vector Period::mirror_state() const {
  Eigen::Index size = 0;
  for (const Segment& s : segments_)
    for (const MirrorPart& part : s.parts) size += part.state_size();
  Vector state(size);
  Eigen::Index next = 0;
  for (const Segment& s : segments_)
    for (const MirrorPart& part : s.parts) {
      state.segment(next, part.state_size()) = part.state();
      next += part.state_size();
    }
  return state;
}

Vector Period::exponential_state() const {
  Vector z = Vector::Zero(n_);
  for (const Segment& s : segments_)
    if (s.kind == Segment::Exponential) z.segment(s.start, s.size) = s.z;
  return z;
}

void Period::set_prediction_state(const Matrix& W, const Vector& torque, const Matrix& A,
                                  const Matrix& B, bool previous, const Vector& last_torque,
                                  double alpha_dt, double alpha) {
  if (!predicts_) throw InputError{"set_prediction_state: the period has no filters"};
  if (W.rows() != nv_ || W.cols() != n_ || torque.size() != nv_ ||
      last_torque.size() != nv_ || (previous && (A.rows() != nv_ || A.cols() != p_ ||
                                                 B.rows() != nv_ || B.cols() != n_)))
    throw InputError{
        "set_prediction_state: W and B must be (nv, n), A (nv, p), the torques (nv,)"};
  W_ = W;
  tau_f_ = torque;
  has_previous_ = previous;
  if (previous) {
    A_previous_ = A;
    B_previous_ = B;
  }
  torque_previous_ = last_torque;
  alpha_dt_ = alpha_dt;
  alpha_ = alpha;
}

std::vector<Matrix> Period::composite_gains() const {
  std::vector<Matrix> gains;
  for (const Segment& s : segments_)
    if (s.kind == Segment::Composite) gains.push_back(s.P);
  return gains;
}

void Period::restore_composite_gains(const std::vector<Matrix>& gains) {
  size_t next = 0;
  for (Segment& s : segments_) {
    if (s.kind != Segment::Composite) continue;
    if (next >= gains.size() || gains[next].rows() != s.size || gains[next].cols() != s.size)
      throw InputError{"restore_composite_gains: one (size, size) P per composite law"};
    s.P = gains[next++];
  }
  if (next != gains.size())
    throw InputError{"restore_composite_gains: one (size, size) P per composite law"};
}

std::vector<Matrix> Period::natural_factors() const {
  std::vector<Matrix> factors;
  for (const Segment& s : segments_)
    if (s.kind == Segment::Natural) factors.push_back(s.natural.factor());
  return factors;
}

void Period::restore_natural_factors(const std::vector<Matrix>& factors) {
  size_t next = 0;
  for (Segment& s : segments_) {
    if (s.kind != Segment::Natural) continue;
    if (next >= factors.size())
      throw InputError{"restore_natural_factors: one (4 nb, 4) factor per natural law"};
    s.natural.set_factor(factors[next++]);
  }
  if (next != factors.size())
    throw InputError{"restore_natural_factors: one (4 nb, 4) factor per natural law"};
}

void Period::free_regressor(const Eigen::Ref<const Vector>& q, Vector& plus, Vector& minus,
                            const Vector& ddq_r, const Vector& zero, Matrix& Y) {
  // Y = 2 Yt(q, (dq + dq_r) / (2 sqrt 2), ddq_r) - Yt(q, (dq - dq_r) / 2, ddq_r), or the
  // three-call form; plus = dq + dq_r and minus = dq - dq_r on entry.
  if (calls_ == 2) {
    plus *= kTwoCallPlus;
    minus *= 0.5;
    Y = 2.0 * pinocchio::computeJointTorqueRegressor(free_, data_, q, plus, ddq_r);
    Y -= pinocchio::computeJointTorqueRegressor(free_, data_, q, minus, ddq_r);
  } else {
    Y = pinocchio::computeJointTorqueRegressor(free_, data_, q, plus, zero);
    Y -= pinocchio::computeJointTorqueRegressor(free_, data_, q, minus, zero);
    Y *= 0.25;
    Y += pinocchio::computeJointTorqueRegressor(free_, data_, q, zero, ddq_r);
  }
}

void Period::regressor(const Eigen::Ref<const Vector>& q) {
  // plus_ = dq + dq_r and minus_ = dq - dq_r on entry.
  if (!mimic_) {
    free_regressor(q, plus_, minus_, ddq_r_, zero_, Y_);
    return;
  }
  q_free_.noalias() = Q_ * q;
  q_free_ += c_;
  plus_free_.noalias() = G_ * plus_;
  minus_free_.noalias() = G_ * minus_;
  ddq_free_.noalias() = G_ * ddq_r_;
  free_regressor(q_free_, plus_free_, minus_free_, ddq_free_, zero_free_, Y_free_);
  Y_.noalias() = G_.transpose() * Y_free_;
}

void Period::mass_times_sigma(const Eigen::Ref<const Vector>& q) {
  // M symmetric as pinocchio.crba gives it in Python; M = G' M_free G with mimic joints.
  pinocchio::crba(free_, data_, mimic_ ? Eigen::Ref<const Vector>(q_free_) : q);
  data_.M.triangularView<Eigen::StrictlyLower>() =
      data_.M.transpose().triangularView<Eigen::StrictlyLower>();
  if (!mimic_) {
    scratch_.noalias() = data_.M * sigma_;
    return;
  }
  sigma_free_.noalias() = G_ * sigma_;
  M_sigma_free_.noalias() = data_.M * sigma_free_;
  scratch_.noalias() = G_.transpose() * M_sigma_free_;
}

void Period::joint_regressor(const Eigen::Ref<const Vector>& q, const Vector& v,
                             const Vector& a, Eigen::Ref<Matrix> out) {
  if (!mimic_) {
    out = pinocchio::computeJointTorqueRegressor(free_, data_, q, v, a);
    return;
  }
  q_free_.noalias() = Q_ * q;
  q_free_ += c_;
  plus_free_.noalias() = G_ * v;
  ddq_free_.noalias() = G_ * a;
  Y_free_ = pinocchio::computeJointTorqueRegressor(free_, data_, q_free_, plus_free_, ddq_free_);
  out.noalias() = G_.transpose() * Y_free_;
}

void Period::filter_terms(const Eigen::Ref<const Vector>& q,
                          const Eigen::Ref<const Vector>& dq) {
  // A = Y(q, 0, 0, dq) (M dq + g) and B = Y(q, dq, dq, 0) (C dq + g) - D, D the central
  // difference of A along dq, then the friction columns [diag(dq), diag(sgn dq)].
  dq_copy_ = dq;
  joint_regressor(q, zero_, dq_copy_, A_.leftCols(n_inertial_));
  if (armature_) A_.rightCols(nv_) = dq_copy_.asDiagonal();
  B_.setZero();
  joint_regressor(q, dq_copy_, zero_, B_.leftCols(n_inertial_));
  const double speed = dq_copy_.cwiseAbs().maxCoeff();
  if (speed > 0) {
    const double h = kDifferenceStep / speed;
    h_dq_ = h * dq_copy_;
    pinocchio::integrate(model_, q, h_dq_, q_step_);
    joint_regressor(q_step_, zero_, dq_copy_, forward_);
    h_dq_ = -h * dq_copy_;
    pinocchio::integrate(model_, q, h_dq_, q_step_);
    joint_regressor(q_step_, zero_, dq_copy_, backward_);
    forward_ -= backward_;
    forward_ /= 2 * h;
    B_.leftCols(n_inertial_) -= forward_;
  }
  for (Eigen::Index i = 0; i < nv_; ++i) {
    const double x = dq_copy_[i];
    B_(i, p_ + i) = x;
    B_(i, p_ + nv_ + i) = sign_width_ > 0 ? std::tanh(x / sign_width_)
                                          : static_cast<double>((x > 0) - (x < 0));
  }
}

void Period::predict(const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq,
                     double dt) {
  // FilteredRegressor.update: the mean over the period of the terms (exact for A's
  // derivative, trapezoidal for B), filtered as the held torque is.
  filter_terms(q, dq);
  if (has_previous_) {
    if (alpha_dt_ != dt) {
      alpha_dt_ = dt;
      alpha_ = std::exp(-bandwidth_ * dt);
    }
    mean_ = B_ + B_previous_;
    mean_ *= 0.5;
    mean_.leftCols(p_) += (A_ - A_previous_) / dt;
    W_ *= alpha_;
    W_ += (1 - alpha_) * mean_;
    tau_f_ *= alpha_;
    tau_f_ += (1 - alpha_) * torque_previous_;
  }
  A_previous_.swap(A_);
  B_previous_.swap(B_);
  has_previous_ = true;
  prediction_error_ = tau_f_;
  prediction_error_.noalias() -= W_ * theta_;
  torque_previous_ = tau_;
}

const Matrix& Period::slotine_li(const Eigen::Ref<const Vector>& q,
                                 const Eigen::Ref<const Vector>& dq,
                                 const Eigen::Ref<const Vector>& dq_r,
                                 const Eigen::Ref<const Vector>& ddq_r) {
  ddq_r_ = ddq_r;
  plus_ = dq + dq_r;
  minus_ = dq - dq_r;
  regressor(q);
  return Y_;
}

const Vector& Period::step(const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq,
                           const Eigen::Ref<const Vector>& q_des,
                           const Eigen::Ref<const Vector>& dq_des,
                           const Eigen::Ref<const Vector>& ddq_des, double dt) {
  pinocchio::difference(model_, q, q_des, error_);
  de_ = dq_des - dq;
  if (Lambda_is_diagonal_) {
    dq_r_ = Lambda_diagonal_.cwiseProduct(error_);
    ddq_r_ = Lambda_diagonal_.cwiseProduct(de_);
  } else {
    dq_r_.noalias() = Lambda_ * error_;
    ddq_r_.noalias() = Lambda_ * de_;
  }
  dq_r_ += dq_des;
  ddq_r_ += ddq_des;
  sigma_ = dq_r_ - dq;
  plus_ = dq + dq_r_;
  minus_ = dq - dq_r_;
  regressor(q);
  for (Eigen::Index i = 0; i < nv_; ++i) {
    const double x = dq_r_[i];
    sign_[i] = sign_width_ > 0 ? std::tanh(x / sign_width_)
                               : static_cast<double>((x > 0) - (x < 0));
  }

  // tau = [Y, diag(ddq_r), diag(dq_r), diag(sgn dq_r)] theta + K sigma, and u = that
  // extended regressor transposed times sigma.
  const Eigen::Index p = p_;
  tau_.noalias() = Y_ * theta_.head(n_inertial_);
  if (armature_) tau_ += ddq_r_.cwiseProduct(theta_.segment(n_inertial_, nv_));
  tau_ += dq_r_.cwiseProduct(theta_.segment(p, nv_));
  tau_ += sign_.cwiseProduct(theta_.segment(p + nv_, nv_));
  if (K_bandwidth_ > 0) {  // K(q) = k M(q)
    mass_times_sigma(q);
    scratch_ *= K_bandwidth_;
    tau_ += scratch_;
  } else if (K_is_diagonal_)
    tau_ += K_diagonal_.cwiseProduct(sigma_);
  else
    tau_.noalias() += K_ * sigma_;
  if (!tau_.allFinite())
    throw SimulationError{"the torque is not finite (estimates or state too large)", time_};
  if (predicts_) predict(q, dq, dt);

  u_.head(n_inertial_).noalias() = Y_.transpose() * sigma_;
  if (armature_) u_.segment(n_inertial_, nv_) = ddq_r_.cwiseProduct(sigma_);
  u_.segment(p, nv_) = dq_r_.cwiseProduct(sigma_);
  u_.segment(p + nv_, nv_) = sign_.cwiseProduct(sigma_);
  update(dt);
  time_ += dt;
  return tau_;
}

void Period::modify(const Modifier& m, Vector& u) {
  auto part = u.segment(m.start, m.size);
  switch (m.kind) {
    case Modifier::Leak: {  // LeakLaw.modified: u - rate G0^-1 (theta - theta0)
      auto change = change_.head(m.size);
      change = theta_.segment(m.start, m.size) - m.prior;
      if (m.diagonal)
        part -= m.scaled_inverse.cwiseProduct(change);
      else
        part -= m.rate * (m.inverse * change);
      break;
    }
    case Modifier::DeadZone: {  // DeadZoneLaw: u max(0, 1 - width / rms(sigma))
      const double size = std::sqrt(sigma_.squaredNorm() / static_cast<double>(nv_));
      part *= size > 0 ? std::max(0.0, 1.0 - m.width / size) : 0.0;
      break;
    }
    case Modifier::Projection:
      break;  // acts in update
  }
}

void Period::overflow(const Segment& s, Eigen::Index i, double z, double dt) const {
  // the running integral is z / z_per_u
  throw EstimatorOverflow{names_[static_cast<size_t>(s.start + i)], z / s.z_per_u[i],
                          time_ + dt, std::log(s.half_limit) / s.z_per_u[i], dt};
}

void Period::trial(const Vector& u, double dt, Vector& theta_out, bool frozen,
                   std::vector<char>* overflowed) {
  for (Segment& s : segments_) {
    auto theta = theta_.segment(s.start, s.size);
    auto out = theta_out.segment(s.start, s.size);
    auto in = u.segment(s.start, s.size);
    switch (s.kind) {
      case Segment::Fixed:
        out = theta;
        break;
      case Segment::Gradient:
        if (s.diagonal)
          out = theta + (s.gamma_diagonal.cwiseProduct(in)) * dt;
        else
          out = theta + (s.gamma * in) * dt;
        break;
      case Segment::Exponential: {
        Vector& z_out = frozen ? s.z_frozen : s.z_next;
        for (Eigen::Index i = 0; i < s.size; ++i) {
          const double z = s.z[i] + (in[i] * dt) * s.z_per_u[i];
          const double half = std::exp(std::min(z, s.z_cap));
          z_out[i] = z;
          if (!(half <= s.half_limit)) {  // also true for NaN
            if (overflowed == nullptr) overflow(s, i, z, dt);
            (*overflowed)[static_cast<size_t>(s.start + i)] = 1;
            out[i] = theta[i];
            continue;
          }
          out[i] = (half - half * half) * s.two_c[i] + initial_[s.start + i];
        }
        break;
      }
      case Segment::Natural:  // never under a projection, as the composite law
        if (frozen)
          out = theta;
        else
          s.natural.trial(theta, in, dt, time_, out);
        break;
      case Segment::Composite:
        // Never under a projection (pinadapt.compiled does not compile it there): with a
        // projection elsewhere, its step is the first trial's.
        if (frozen)
          out = theta;
        else
          composite_trial(s, in, dt, out);
        break;
      case Segment::Mirror:
        // Never under a projection (ProjectionLaw refuses a coupled law): with a projection
        // elsewhere, its step is the first trial's.
        if (frozen) {
          out = theta;
          break;
        }
        out.setZero();
        for (MirrorPart& part : s.parts) {
          part.trial(in, dt, time_);
          out += part.next();
        }
        break;
    }
  }
}

void Period::composite_trial(Segment& s, const Eigen::Ref<const Vector>& in, double dt,
                             Eigen::Ref<Vector> out) {
  // CompositeLaw.update: with least squares P+ = ((1 - lambda dt) P^-1 + dt kappa W'W)^-1
  // (Woodbury), theta+ = theta + dt P+ (u + kappa W' e); with Gamma, the backward Euler
  // step theta+ = theta + dt (Gamma - Gamma W' (I / (dt kappa) + W Gamma W')^-1 W Gamma) (u +
  // kappa W' e). e = tau_f - W theta over the whole estimate (as StackedLaw.observe).
  const auto W = W_.middleCols(s.start, s.size);
  const double kappa = s.kappa;
  const Matrix* P = &s.P;
  if (s.least_squares) {
    const double rate = s.forgetting * std::max(0.0, 1.0 - s.P.trace() / s.bound);
    s.P_next = s.P;
    if (rate > 0) s.P_next /= (1.0 - rate * dt);
    if (kappa > 0) {
      s.PWt.noalias() = s.P_next * W.transpose();
      s.inner.noalias() = W * s.PWt;
      s.inner.diagonal().array() += 1.0 / (dt * kappa);
      s.lu.compute(s.inner);
      s.solved = s.lu.solve(s.PWt.transpose());
      s.P_next.noalias() -= s.PWt * s.solved;
      s.transposed = s.P_next.transpose();  // P's symmetric part
      s.P_next += s.transposed;
      s.P_next *= 0.5;
    }
    P = &s.P_next;
  }
  s.drive = in;
  if (kappa > 0) s.drive.noalias() += kappa * (W.transpose() * prediction_error_);
  if (s.P_is_diagonal)  // the products with P's zeros left out: the same sums
    s.step = s.P_diagonal.cwiseProduct(s.drive);
  else
    s.step.noalias() = *P * s.drive;
  if (kappa > 0 && !s.least_squares) {
    if (s.P_is_diagonal)
      s.PWt = s.P_diagonal.asDiagonal() * W.transpose();
    else
      s.PWt.noalias() = s.P * W.transpose();
    s.inner.noalias() = W * s.PWt;
    s.inner.diagonal().array() += 1.0 / (dt * kappa);
    s.lu.compute(s.inner);
    s.step.noalias() -= s.PWt * s.lu.solve(s.PWt.transpose() * s.drive);
  }
  out = theta_.segment(s.start, s.size) + dt * s.step;
}

void Period::accept() {
  for (Segment& s : segments_) {
    for (MirrorPart& part : s.parts) part.accept();
    if (s.kind == Segment::Composite && s.least_squares) s.P.swap(s.P_next);
    if (s.kind == Segment::Natural) s.natural.accept();
  }
}

void Period::update(double dt) {
  // The estimates change only when no element overflows (as pinadapt.laws.ExponentialLaw
  // and StackedLaw do): every segment's trial first, then the new state.
  if (!projects_) {
    for (const Modifier& m : modifiers_) modify(m, u_);
    trial(u_, dt, theta_next_, false, nullptr);
    theta_.swap(theta_next_);
    for (Segment& s : segments_)
      if (s.kind == Segment::Exponential) s.z.swap(s.z_next);
    accept();
    return;
  }
  // ProjectionLaw.update over elementwise laws: an entry whose step leaves the box (or
  // overflows) is advanced again with a zero input at the projection, the others keep
  // their step. Both trials at once: u_frozen_ is the input with each projection's slice
  // zeroed where the projection stands among the modifiers.
  u_frozen_ = u_;
  for (const Modifier& m : modifiers_) {
    if (m.kind == Modifier::Projection) {
      u_frozen_.segment(m.start, m.size).setZero();
      continue;
    }
    modify(m, u_);
    modify(m, u_frozen_);
  }
  std::fill(overflowed_.begin(), overflowed_.end(), 0);
  std::fill(overflowed_frozen_.begin(), overflowed_frozen_.end(), 0);
  std::fill(projected_.begin(), projected_.end(), 0);
  trial(u_, dt, theta_next_, false, &overflowed_);
  trial(u_frozen_, dt, theta_frozen_, true, &overflowed_frozen_);
  for (const Modifier& m : modifiers_) {
    if (m.kind != Modifier::Projection) continue;
    for (Eigen::Index i = 0; i < m.size; ++i) {
      const Eigen::Index k = m.start + i;
      const double x = theta_next_[k];
      projected_[static_cast<size_t>(k)] =
          overflowed_[static_cast<size_t>(k)] || x < m.lower[i] || x > m.upper[i];
    }
  }
  for (const Segment& s : segments_) {  // the first overflow in theta's order is raised
    if (s.kind != Segment::Exponential) continue;
    for (Eigen::Index i = 0; i < s.size; ++i) {
      const size_t k = static_cast<size_t>(s.start + i);
      if (projected_[k] ? overflowed_frozen_[k] : overflowed_[k])
        overflow(s, i, projected_[k] ? s.z_frozen[i] : s.z_next[i], dt);
    }
  }
  for (Segment& s : segments_) {
    for (Eigen::Index i = 0; i < s.size; ++i) {
      const Eigen::Index k = s.start + i;
      const bool frozen = projected_[static_cast<size_t>(k)];
      theta_[k] = frozen ? theta_frozen_[k] : theta_next_[k];
      if (s.kind == Segment::Exponential) s.z[i] = frozen ? s.z_frozen[i] : s.z_next[i];
    }
  }
  accept();
}

void Period::check(const Eigen::Ref<const Vector>& x, Eigen::Index size,
                   const char* name) const {
  if (x.size() != size) {
    std::ostringstream out;
    out << name << " must have shape (" << size << ",), got (" << x.size() << ",)";
    throw InputError{out.str()};
  }
  if (x.allFinite()) return;
  std::ostringstream out, values;
  out << name << " has non-finite entries at [";
  const char* sep = "";
  for (Eigen::Index i = 0; i < size; ++i) {
    if (std::isfinite(x[i])) continue;
    out << sep << i;
    values << sep << number(x[i]);
    sep = ", ";
  }
  out << "]: [" << values.str() << "]";
  throw InputError{out.str()};
}

void Period::check_configuration(const Eigen::Ref<const Vector>& q, const char* name,
                                 Vector& normalised) const {
  check(q, model_.nq, name);
  normalised = q;
  for (Eigen::Index i : continuous_) {
    if (!(std::hypot(q[i], q[i + 1]) > 1e-9)) {
      std::ostringstream out;
      out << name << ": the (cos, sin) pair of a continuous joint at q[" << i
          << "] has norm zero: [" << number(q[i]) << ", " << number(q[i + 1]) << "]";
      throw InputError{out.str()};
    }
  }
  if (!continuous_.empty()) pinocchio::normalize(model_, normalised);
}

const Vector& Period::step_checked(const Eigen::Ref<const Vector>& q,
                                   const Eigen::Ref<const Vector>& dq,
                                   const Eigen::Ref<const Vector>& q_des,
                                   const Eigen::Ref<const Vector>& dq_des,
                                   const Eigen::Ref<const Vector>& ddq_des, double dt) {
  check_configuration(q, "q", q_checked_);
  check(dq, nv_, "dq");
  check_configuration(q_des, "q_des", q_des_checked_);
  check(dq_des, nv_, "dq_des");
  check(ddq_des, nv_, "ddq_des");
  if (!(std::isfinite(dt) && dt > 0))
    throw InputError{"dt must be a positive number, got " + number(dt)};
  return step(q_checked_, dq, q_des_checked_, dq_des, ddq_des, dt);
}

}  // namespace pinadapt
