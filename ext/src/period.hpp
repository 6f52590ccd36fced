// One control period of pinadapt's AdaptiveController, compiled: errors, reference signals,
// the two-call Slotine-Li regressor, the friction columns, the torque, the filtered regressor
// and torque of the composite laws, and the law update.
// A robot with mimic joints takes its regressor from the model without them (set_mimic):
// Y = G' Y_free(Q q + c, G dq, G dq_r, G ddq_r), as pinadapt.model.mimic.MimicMap.
// The Python AdaptiveController.step_unchecked is the reference; see its docstring for the
// equations. Every buffer is allocated once, in the constructor.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "errors.hpp"
#include "mirror.hpp"
#include "natural.hpp"

namespace pinadapt {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The estimation law on a slice [start, start + size) of theta = [pi_hat; beta_hat].
struct Segment {
  enum Kind { Fixed, Gradient, Exponential, Mirror, Composite, Natural } kind = Fixed;
  Eigen::Index start = 0, size = 0;
  // Gradient (Slotine-Li): theta += Gamma u dt, Gamma diagonal or full.
  bool diagonal = true;
  Vector gamma_diagonal;
  Matrix gamma;
  // Exponential: z = -g s / (2c); theta = theta0 + 2c (exp(z) - exp(2z)).
  Vector z_per_u, two_c, z, z_next, z_frozen;  // z_frozen: the projection's second trial
  double half_limit = 0.0, z_cap = 0.0;
  // Mirror (the barrier family): theta = the sum of the parts' estimates.
  std::vector<MirrorPart> parts;
  // Composite (pinadapt.laws.composite.CompositeLaw): P (size, size), its value at reset
  // and after the trial (least squares), kappa, lambda_0 and k_0 of the forgetting; a
  // constant diagonal P (the gradient gain of a diagonal Gamma) as its diagonal.
  Matrix P, P_initial, P_next, transposed, PWt, inner, solved;
  Vector drive, step, P_diagonal;
  bool P_is_diagonal = false;
  Eigen::PartialPivLU<Matrix> lu;
  double kappa = 0.0, forgetting = 0.0, bound = 0.0;
  bool least_squares = false;
  // Natural (pinadapt.laws.natural.NaturalLaw).
  NaturalPart natural;
};

// A robust modification (pinadapt.laws.robust) of the input u on a slice [start, start +
// size) of theta, in the order the laws nest (the outermost first).
struct Modifier {
  enum Kind { Leak, DeadZone, Projection } kind = Leak;
  Eigen::Index start = 0, size = 0;
  // Leak: u -= rate G0^-1 (theta - theta0); scaled_inverse = rate G0^-1 when diagonal.
  double rate = 0.0;
  bool diagonal = true;
  Vector scaled_inverse, prior;
  Matrix inverse;
  // DeadZone: u *= max(0, 1 - width / rms(sigma)) (0 when sigma is 0).
  double width = 0.0;
  // Projection onto [lower, upper] over elementwise laws: an entry whose step would leave
  // the box (or overflow) takes the step of a zero input at the projection instead.
  Vector lower, upper;
};

class Period {
 public:
  // calls: 2 or 3 Pinocchio regressor calls (the Python SlotineLiRegressor's ``calls``).
  // K_bandwidth: 0 for the constant K, else k of the scheduled K(q) = k M(q) (K unused).
  // sign_width: 0 for the exact sign in Yf, else the width of tanh(x / width).
  // names: one per entry of theta, for the overflow error.
  Period(const pinocchio::Model& model, int calls, bool armature, const Matrix& K,
         double K_bandwidth, const Matrix& Lambda, double sign_width, const Vector& initial,
         const std::vector<std::string>& names);

  // The robot has mimic joints: ``model`` (the constructor's) is the coupled model, ``free``
  // the same without mimic joints; q_free = Q q + c (nq_free, nq), dq_free = G dq
  // (nv_free, nv). The regressor and K(q) are computed on ``free``. Throws InputError.
  void set_mimic(const pinocchio::Model& free, const Matrix& Q, const Vector& c,
                 const Matrix& G);

  // The laws, in the SI gains they have after their reset (see pinadapt.compiled).
  void add_fixed(Eigen::Index start, Eigen::Index size);
  void add_gradient(Eigen::Index start, const Matrix& gamma);
  // scale c (n,), z_per_u = -g / (2c) (n,), half_limit: the largest exp(z) allowed.
  void add_exponential(Eigen::Index start, const Vector& scale, const Vector& z_per_u,
                       double half_limit);
  // A law of the barrier family on [start, start + size): add_mirror, then each of its parts
  // (MirrorPart's arguments; BarrierLaw has one, BarrierNaturalLaw two).
  void add_mirror(Eigen::Index start, Eigen::Index size);
  void add_mirror_part(const Vector& initial, const Vector& gain, const Vector& lower,
                       Eigen::Index bodies_start, const Vector& weights, const Matrix& G,
                       const Matrix& basis, const std::string& label);
  // A natural law on [start, start + gradient.size()): NaturalPart's arguments.
  void add_natural(Eigen::Index start, const Vector& gradient, const Vector& lower,
                   const Vector& prior, double rate, Eigen::Index bodies_start,
                   const Vector& rates, const Matrix& factor);
  // The filtered regressor and torque of the composite laws (pinadapt.model.filtered.
  // FilteredRegressor, with the period's sign width), filters a / (s + a), a = bandwidth
  // [1/s]; before add_composite.
  void set_prediction(double bandwidth);
  // A composite law on [start, start + P.rows()): P its gain after reset (SI), kappa >= 0,
  // least_squares with lambda_0 = forgetting [1/s] and k_0 = bound (the law's _bound).
  void add_composite(Eigen::Index start, const Matrix& P, double kappa, bool least_squares,
                     double forgetting, double bound);
  // The modifiers, outermost first (LeakLaw, DeadZoneLaw, ProjectionLaw); a projection's
  // laws inside it are elementwise and hold no other projection (pinadapt.compiled checks).
  void add_leak(Eigen::Index start, double rate, const Matrix& inverse_gain,
                const Vector& prior);
  void add_dead_zone(Eigen::Index start, Eigen::Index size, double width);
  void add_projection(Eigen::Index start, const Vector& lower, const Vector& upper);

  void reset();
  // The torque (nv,), then the estimates advance by dt. Throws SimulationError when the
  // torque is not finite, EstimatorOverflow when the exponential law leaves double range.
  const Vector& step(const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq,
                     const Eigen::Ref<const Vector>& q_des,
                     const Eigen::Ref<const Vector>& dq_des,
                     const Eigen::Ref<const Vector>& ddq_des, double dt);
  // The same after the checks of AdaptiveController.step (shape, finite, dt > 0, unit
  // (cos, sin) pairs of continuous joints, which are normalised). Throws InputError.
  const Vector& step_checked(const Eigen::Ref<const Vector>& q,
                             const Eigen::Ref<const Vector>& dq,
                             const Eigen::Ref<const Vector>& q_des,
                             const Eigen::Ref<const Vector>& dq_des,
                             const Eigen::Ref<const Vector>& ddq_des, double dt);

  // The Slotine-Li regressor Y (nv, 10 bodies) alone, as the period computes it.
  const Matrix& slotine_li(const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq,
                           const Eigen::Ref<const Vector>& dq_r,
                           const Eigen::Ref<const Vector>& ddq_r);

  const Vector& estimate() const { return theta_; }
  // The exponential segments' state z = -g s / (2c) (0 elsewhere).
  Vector exponential_state() const;
  // The mirror segments' parts' states (MirrorPart::state), one after another in theta's
  // order.
  Vector mirror_state() const;
  // Put back a state read with estimate(), exponential_state(), mirror_state() and time()
  // (a restart).
  void restore(const Eigen::Ref<const Vector>& theta, const Eigen::Ref<const Vector>& z,
               const Eigen::Ref<const Vector>& mirror, double time);
  double time() const { return time_; }
  // The filters' state (FilteredRegressor.W, .torque, ._previous, ._alpha and the torque of
  // the last period), the last prediction error tau_f - W theta (before the update) and the
  // composite laws' P, one after another in theta's order; put back with
  // set_prediction_state and restore_composite_gains.
  const Matrix& filtered_regressor() const { return W_; }
  const Vector& filtered_torque() const { return tau_f_; }
  const Matrix& previous_A() const { return A_previous_; }
  const Matrix& previous_B() const { return B_previous_; }
  bool has_previous() const { return has_previous_; }
  const Vector& last_torque() const { return torque_previous_; }
  double alpha_dt() const { return alpha_dt_; }
  double alpha() const { return alpha_; }
  const Vector& prediction_error() const { return prediction_error_; }
  void set_prediction_state(const Matrix& W, const Vector& torque, const Matrix& A,
                            const Matrix& B, bool previous, const Vector& last_torque,
                            double alpha_dt, double alpha);
  std::vector<Matrix> composite_gains() const;
  void restore_composite_gains(const std::vector<Matrix>& gains);
  // The natural laws' factors F (4 nb, 4) in theta's order, and putting them back.
  std::vector<Matrix> natural_factors() const;
  void restore_natural_factors(const std::vector<Matrix>& factors);
  bool covered() const;  // whether the segments cover theta exactly once

 private:
  void regressor(const Eigen::Ref<const Vector>& q);
  // Yt of the model without mimic joints into Y; plus and minus are scaled in place.
  void free_regressor(const Eigen::Ref<const Vector>& q, Vector& plus, Vector& minus,
                      const Vector& ddq_r, const Vector& zero, Matrix& Y);
  // M(q) sigma into scratch_ (q_free_ holds Q q + c for a robot with mimic joints).
  void mass_times_sigma(const Eigen::Ref<const Vector>& q);
  // Yt(q, v, a) (nv, n_inertial) of the robot into out (through the free model with mimic
  // joints), one Pinocchio call.
  void joint_regressor(const Eigen::Ref<const Vector>& q, const Vector& v, const Vector& a,
                       Eigen::Ref<Matrix> out);
  // FilteredRegressor.terms at (q, dq) into A_ (nv, p) and B_ (nv, n).
  void filter_terms(const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq);
  // FilteredRegressor.update with the last period's torque, then the prediction error
  // tau_f - W theta; this period's torque becomes the last one.
  void predict(const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq, double dt);
  // CompositeLaw.update of segment s on input `in` into `out` (its P after it into P_next).
  void composite_trial(Segment& s, const Eigen::Ref<const Vector>& in, double dt,
                       Eigen::Ref<Vector> out);
  void update(double dt);
  void accept();  // the mirror parts' and natural laws' trials, least-squares P: the state
  // The estimates after a period of input u into theta_out, each exponential segment's state
  // into z_next (frozen: z_frozen); an overflow throws, or with `overflowed` is marked there.
  void trial(const Vector& u, double dt, Vector& theta_out, bool frozen,
             std::vector<char>* overflowed);
  void modify(const Modifier& m, Vector& u);
  void check_slice(Eigen::Index start, Eigen::Index size, const char* name) const;
  [[noreturn]] void overflow(const Segment& s, Eigen::Index i, double z, double dt) const;
  void check(const Eigen::Ref<const Vector>& x, Eigen::Index size, const char* name) const;
  void check_configuration(const Eigen::Ref<const Vector>& q, const char* name,
                           Vector& normalised) const;

  pinocchio::Model model_;  // the robot's (coupled when it has mimic joints)
  pinocchio::Model free_;   // the regressor's: without mimic joints
  pinocchio::Data data_;    // of free_
  int calls_;
  Eigen::Index nv_, n_inertial_, p_, n_;
  bool armature_;
  Matrix K_, Lambda_;
  double K_bandwidth_;
  Vector K_diagonal_, Lambda_diagonal_;
  bool K_is_diagonal_, Lambda_is_diagonal_;
  double sign_width_;
  Vector initial_, theta_, theta_next_, u_;
  std::vector<std::string> names_;
  std::vector<Segment> segments_;
  std::vector<Modifier> modifiers_;
  bool projects_ = false;  // a ProjectionLaw among the modifiers
  Vector u_frozen_, theta_frozen_, change_;
  std::vector<char> overflowed_, overflowed_frozen_, projected_;
  std::vector<Eigen::Index> continuous_;  // idx_q of every (cos, sin) joint
  double time_ = 0.0;
  // Work buffers.
  Vector error_, de_, dq_r_, ddq_r_, sigma_, sign_, plus_, minus_, scratch_, zero_, tau_;
  Vector q_checked_, q_des_checked_;
  Matrix Y_;  // (nv, n_inertial)
  // Mimic joints (set_mimic): the maps and the free model's buffers.
  bool mimic_ = false;
  Matrix Q_, G_;
  Vector c_, q_free_, plus_free_, minus_free_, ddq_free_, zero_free_, sigma_free_, M_sigma_free_;
  Matrix Y_free_;  // (nv_free, n_inertial)
  // The composite laws' filters (set_prediction).
  bool predicts_ = false, has_previous_ = false;
  double bandwidth_ = 0.0, alpha_dt_ = 0.0, alpha_ = 0.0;
  Matrix W_, A_, B_, A_previous_, B_previous_, mean_, forward_, backward_;
  Vector tau_f_, torque_previous_, prediction_error_, q_step_, h_dq_, dq_copy_;
};

}  // namespace pinadapt
