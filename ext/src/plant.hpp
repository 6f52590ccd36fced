// The plant's control period of pinadapt.Plant, compiled: the held torque integrated by
// classical RK4 in fixed sub-steps with Pinocchio's ABA, viscous + Coulomb friction and a
// sine disturbance. The Python Plant._rk4 is the reference; it keeps the payload schedule,
// the torque limits and the divergence check, and passes the stage in force. A robot with
// mimic joints (which ABA refuses) is accelerated as pinadapt.model.mimic.MimicMap does:
// M^-1 (tau - h), M = G' M_free G and h = G' h_free, by a Cholesky solve (NaN where M is
// not positive definite).
#pragma once

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "errors.hpp"

namespace pinadapt {

class Rk4Plant {
 public:
  // models: the true robot of each payload stage; sign_width 0 for the exact sign;
  // the disturbance amplitude * sin(frequency * t) on every joint (amplitude 0: none).
  Rk4Plant(const std::vector<pinocchio::Model>& models, const Eigen::VectorXd& viscous,
           const Eigen::VectorXd& coulomb, double sign_width, double amplitude,
           double frequency);

  // The robot has mimic joints: free_models (one per stage, as the constructor's models)
  // without them, q_free = Q q + c (nq_free, nq), dq_free = G dq (nv_free, nv).
  void set_mimic(const std::vector<pinocchio::Model>& free_models, const Eigen::MatrixXd& Q,
                 const Eigen::VectorXd& c, const Eigen::MatrixXd& G);

  // (q, dq) after `steps` RK4 steps of dt / steps with the torque held; see q(), v().
  void advance(int stage, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v,
               const Eigen::Ref<const Eigen::VectorXd>& tau, double t, double dt, int steps);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& v() const { return v_; }
  int stages() const { return static_cast<int>(models_.size()); }

 private:
  // tau_d - F(x) into load_: the force that accelerates the robot.
  void load(const Eigen::VectorXd& tau_d, const Eigen::VectorXd& x);
  void step(int stage, double t, double h);
  // The acceleration (nv,) at (q, v) under load_ into column k of A_.
  void accelerate(int stage, const Eigen::VectorXd& q, const Eigen::VectorXd& v, int k);

  std::vector<pinocchio::Model> models_;
  std::vector<pinocchio::Data> datas_;
  Eigen::VectorXd viscous_, coulomb_;
  bool has_coulomb_;
  double sign_width_, amplitude_, frequency_;
  Eigen::VectorXd tau_, start_, middle_, end_, load_, q_, v_, q_stage_, dq_;
  Eigen::MatrixXd V_, A_;  // (nv, 4): the stages' velocities and accelerations
  // Mimic joints (set_mimic): datas_ are the free models', the maps and their buffers.
  bool mimic_ = false;
  std::vector<pinocchio::Model> free_models_;
  Eigen::MatrixXd Q_, G_, MG_, M_;
  Eigen::VectorXd c_, q_free_, v_free_, force_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace pinadapt
