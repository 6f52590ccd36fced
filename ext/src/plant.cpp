#include "plant.hpp"

#include <cmath>

#include <limits>
#include <sstream>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

namespace pinadapt {

Rk4Plant::Rk4Plant(const std::vector<pinocchio::Model>& models, const Eigen::VectorXd& viscous,
                   const Eigen::VectorXd& coulomb, double sign_width, double amplitude,
                   double frequency)
    : models_(models),
      viscous_(viscous),
      coulomb_(coulomb),
      has_coulomb_((coulomb.array() != 0.0).any()),
      sign_width_(sign_width),
      amplitude_(amplitude),
      frequency_(frequency) {
  for (const pinocchio::Model& model : models_) datas_.emplace_back(model);
  const Eigen::Index nv = viscous.size();
  for (Eigen::VectorXd* x : {&tau_, &start_, &middle_, &end_, &load_, &v_, &dq_}) x->setZero(nv);
  q_.setZero(models_.front().nq);
  q_stage_.setZero(models_.front().nq);
  V_.setZero(nv, 4);
  A_.setZero(nv, 4);
}

void Rk4Plant::set_mimic(const std::vector<pinocchio::Model>& free_models,
                         const Eigen::MatrixXd& Q, const Eigen::VectorXd& c,
                         const Eigen::MatrixXd& G) {
  const pinocchio::Model& model = models_.front();
  bool fits = free_models.size() == models_.size() && Q.cols() == model.nq &&
              G.cols() == model.nv && !free_models.empty();
  for (const pinocchio::Model& free : free_models)
    fits = fits && Q.rows() == free.nq && c.size() == free.nq && G.rows() == free.nv;
  if (!fits) {
    std::ostringstream out;
    out << "set_mimic: " << free_models.size() << " free models for " << models_.size()
        << " stages, Q (" << Q.rows() << ", " << Q.cols() << "), c (" << c.size()
        << ",), G (" << G.rows() << ", " << G.cols() << ") do not fit the robot's model (nq "
        << model.nq << ", nv " << model.nv << ")";
    throw InputError{out.str()};
  }
  mimic_ = true;
  free_models_ = free_models;
  datas_.clear();
  for (const pinocchio::Model& free : free_models_) datas_.emplace_back(free);
  Q_ = Q;
  c_ = c;
  G_ = G;
  q_free_.setZero(Q.rows());
  v_free_.setZero(G.rows());
  MG_.setZero(G.rows(), G.cols());
  M_.setZero(G.cols(), G.cols());
  force_.setZero(G.cols());
  llt_ = Eigen::LLT<Eigen::MatrixXd>(G.cols());
}

void Rk4Plant::accelerate(int stage, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                          int k) {
  pinocchio::Data& data = datas_[static_cast<size_t>(stage)];
  if (!mimic_) {
    A_.col(k) = pinocchio::aba(models_[static_cast<size_t>(stage)], data, q, v, load_);
    return;
  }
  const pinocchio::Model& free = free_models_[static_cast<size_t>(stage)];
  q_free_.noalias() = Q_ * q;
  q_free_ += c_;
  v_free_.noalias() = G_ * v;
  pinocchio::crba(free, data, q_free_);
  data.M.triangularView<Eigen::StrictlyLower>() =
      data.M.transpose().triangularView<Eigen::StrictlyLower>();
  MG_.noalias() = data.M * G_;
  M_.noalias() = G_.transpose() * MG_;
  force_ = load_;
  force_.noalias() -= G_.transpose() * pinocchio::nonLinearEffects(free, data, q_free_, v_free_);
  llt_.compute(M_);
  if (llt_.info() != Eigen::Success)
    A_.col(k).setConstant(std::numeric_limits<double>::quiet_NaN());
  else
    A_.col(k) = llt_.solve(force_);
}

void Rk4Plant::load(const Eigen::VectorXd& tau_d, const Eigen::VectorXd& x) {
  // As JointFriction.torque: Fv x, then + Fc sgn(x) (tanh(x / width) when smooth).
  load_ = viscous_.cwiseProduct(x);
  if (has_coulomb_) {
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double s = sign_width_ > 0 ? std::tanh(x[i] / sign_width_)
                                       : static_cast<double>((x[i] > 0) - (x[i] < 0));
      load_[i] += s * coulomb_[i];
    }
  }
  load_ = tau_d - load_;
}

void Rk4Plant::step(int stage, double t, double h) {
  const pinocchio::Model& model = models_[static_cast<size_t>(stage)];
  // Plant._rk4: one classical Runge-Kutta 4 step of (q_, v_) over h.
  const double half = 0.5 * h;
  if (amplitude_ != 0.0) {
    start_.setConstant(amplitude_ * std::sin(frequency_ * t));
    middle_.setConstant(amplitude_ * std::sin(frequency_ * (t + half)));
    end_.setConstant(amplitude_ * std::sin(frequency_ * (t + h)));
    start_ = tau_ - start_;
    middle_ = tau_ - middle_;
    end_ = tau_ - end_;
  } else {
    start_ = middle_ = end_ = tau_;
  }
  V_.col(0) = v_;
  dq_ = v_;
  load(start_, dq_);
  accelerate(stage, q_, dq_, 0);
  V_.col(1) = A_.col(0) * half + v_;
  pinocchio::integrate(model, q_, half * v_, q_stage_);
  dq_ = V_.col(1);
  load(middle_, dq_);
  accelerate(stage, q_stage_, dq_, 1);
  V_.col(2) = A_.col(1) * half + v_;
  pinocchio::integrate(model, q_, half * V_.col(1), q_stage_);
  dq_ = V_.col(2);
  load(middle_, dq_);
  accelerate(stage, q_stage_, dq_, 2);
  V_.col(3) = A_.col(2) * h + v_;
  pinocchio::integrate(model, q_, h * V_.col(2), q_stage_);
  dq_ = V_.col(3);
  load(end_, dq_);
  accelerate(stage, q_stage_, dq_, 3);
  const double w1 = (1.0 / 6.0) * h, w2 = (2.0 / 6.0) * h;  // (1, 2, 2, 1) / 6 * h
  dq_ = w1 * V_.col(0) + w2 * V_.col(1) + w2 * V_.col(2) + w1 * V_.col(3);
  pinocchio::integrate(model, q_, dq_, q_stage_);
  q_ = q_stage_;
  v_ += w1 * A_.col(0) + w2 * A_.col(1) + w2 * A_.col(2) + w1 * A_.col(3);
}

void Rk4Plant::advance(int stage, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v,
                       const Eigen::Ref<const Eigen::VectorXd>& tau, double t, double dt,
                       int steps) {
  if (stage < 0 || stage >= stages()) throw InputError{"advance: no such payload stage"};
  q_ = q;
  v_ = v;
  tau_ = tau;
  const double h = dt / steps;
  for (int k = 0; k < steps; ++k) {
    step(stage, t, h);
    t += h;
  }
}

}  // namespace pinadapt
