// Python module pinadapt_compiled._period: the Period class, with pinadapt's own errors.
// Built with Boost.Python and eigenpy, the way Pinocchio binds itself, so that a
// pinocchio.Model passed from Python is the C++ object the wheel built (import pinocchio
// first: it registers the Model converters).
#include <eigenpy/eigenpy.hpp>
#include <boost/python.hpp>
#include <boost/python/stl_iterator.hpp>

#include "period.hpp"
#include "plant.hpp"

namespace bp = boost::python;
using pinadapt::Matrix;
using pinadapt::Period;
using pinadapt::Rk4Plant;
using pinadapt::Vector;

namespace {

bp::object error_class(const char* name) {
  return bp::import("pinadapt.errors").attr(name);
}

void raise(const bp::object& cls, const bp::object& error) {
  PyErr_SetObject(cls.ptr(), error.ptr());
}

void translate_input(const pinadapt::InputError& e) {
  bp::object cls = error_class("InputError");
  raise(cls, cls(e.message));
}

void translate_simulation(const pinadapt::SimulationError& e) {
  bp::object cls = error_class("SimulationError");
  raise(cls, cls(e.message, e.time));
}

void translate_overflow(const pinadapt::EstimatorOverflow& e) {
  bp::object cls = error_class("EstimatorOverflowError");
  raise(cls, cls(e.parameter, e.integral, e.time, e.limit, e.dt));
}

Period* make_period(const pinocchio::Model& model, int calls, bool armature, const Matrix& K,
                    double K_bandwidth, const Matrix& Lambda, double sign_width,
                    const Vector& initial, const bp::object& names) {
  bp::stl_input_iterator<std::string> begin(names), end;
  std::vector<std::string> list(begin, end);
  return new Period(model, calls, armature, K, K_bandwidth, Lambda, sign_width, initial, list);
}

// The torque as a new array (a snapshot), from the period's buffer.
Vector step(Period& self, const Eigen::Ref<const Vector>& q, const Eigen::Ref<const Vector>& dq,
            const Eigen::Ref<const Vector>& q_des, const Eigen::Ref<const Vector>& dq_des,
            const Eigen::Ref<const Vector>& ddq_des, double dt) {
  return self.step(q, dq, q_des, dq_des, ddq_des, dt);
}

Vector step_checked(Period& self, const Eigen::Ref<const Vector>& q,
                    const Eigen::Ref<const Vector>& dq, const Eigen::Ref<const Vector>& q_des,
                    const Eigen::Ref<const Vector>& dq_des,
                    const Eigen::Ref<const Vector>& ddq_des, double dt) {
  return self.step_checked(q, dq, q_des, dq_des, ddq_des, dt);
}

Vector estimate(const Period& self) { return self.estimate(); }

Matrix slotine_li(Period& self, const Eigen::Ref<const Vector>& q,
                  const Eigen::Ref<const Vector>& dq, const Eigen::Ref<const Vector>& dq_r,
                  const Eigen::Ref<const Vector>& ddq_r) {
  return self.slotine_li(q, dq, dq_r, ddq_r);
}

// The filters' state: (W, tau_f, A, B, previous, last torque, alpha's dt, alpha), then the
// last prediction error tau_f - W theta.
bp::tuple prediction_state(const Period& self) {
  return bp::make_tuple(Matrix(self.filtered_regressor()), Vector(self.filtered_torque()),
                        Matrix(self.previous_A()), Matrix(self.previous_B()),
                        self.has_previous(), Vector(self.last_torque()), self.alpha_dt(),
                        self.alpha(), Vector(self.prediction_error()));
}

bp::list composite_gains(const Period& self) {
  bp::list gains;
  for (const Matrix& P : self.composite_gains()) gains.append(P);
  return gains;
}

void restore_composite_gains(Period& self, const bp::object& gains) {
  std::vector<Matrix> list;
  for (bp::stl_input_iterator<bp::object> it(gains), end; it != end; ++it)
    list.push_back(bp::extract<Matrix>(*it)());
  self.restore_composite_gains(list);
}

bp::list natural_factors(const Period& self) {
  bp::list factors;
  for (const Matrix& F : self.natural_factors()) factors.append(F);
  return factors;
}

void restore_natural_factors(Period& self, const bp::object& factors) {
  std::vector<Matrix> list;
  for (bp::stl_input_iterator<bp::object> it(factors), end; it != end; ++it)
    list.push_back(bp::extract<Matrix>(*it)());
  self.restore_natural_factors(list);
}

std::vector<pinocchio::Model> model_list(const bp::object& models) {
  std::vector<pinocchio::Model> list;
  for (bp::stl_input_iterator<bp::object> it(models), end; it != end; ++it)
    list.push_back(bp::extract<const pinocchio::Model&>(*it)());
  return list;
}

Rk4Plant* make_plant(const bp::object& models, const Vector& viscous, const Vector& coulomb,
                     double sign_width, double amplitude, double frequency) {
  std::vector<pinocchio::Model> list = model_list(models);
  if (list.empty()) throw pinadapt::InputError{"the plant needs at least one model"};
  return new Rk4Plant(list, viscous, coulomb, sign_width, amplitude, frequency);
}

void set_plant_mimic(Rk4Plant& self, const bp::object& free_models, const Matrix& Q,
                     const Vector& c, const Matrix& G) {
  self.set_mimic(model_list(free_models), Q, c, G);
}

// The new (q, dq) as new arrays, sum |dq_i| and sum q_i (Plant's divergence check: a speed
// and whether q is finite, without two more numpy calls).
bp::tuple advance(Rk4Plant& self, int stage, const Eigen::Ref<const Vector>& q,
                  const Eigen::Ref<const Vector>& v, const Eigen::Ref<const Vector>& tau,
                  double t, double dt, int steps) {
  self.advance(stage, q, v, tau, t, dt, steps);
  return bp::make_tuple(Vector(self.q()), Vector(self.v()), self.v().lpNorm<1>(),
                        self.q().sum());
}

}  // namespace

BOOST_PYTHON_MODULE(_period) {
  eigenpy::enableEigenPy();
  bp::register_exception_translator<pinadapt::InputError>(translate_input);
  bp::register_exception_translator<pinadapt::SimulationError>(translate_simulation);
  bp::register_exception_translator<pinadapt::EstimatorOverflow>(translate_overflow);
  bp::scope().attr("pinocchio_version") = PINADAPT_PINOCCHIO_VERSION;
  // What pinadapt.compiled expects of this module (pinadapt.compiled.INTERFACE); raised
  // when a binding changes, so that an extension built from older sources is not used.
  // 2: advance returns the sums, the modifiers; 3: mirror; 4: composite and natural; 5:
  // the mirror parts' dual state
  bp::scope().attr("interface") = 5;

  bp::class_<Period, boost::noncopyable>(
      "Period",
      "One control period of pinadapt.AdaptiveController, compiled (see AdaptiveController).",
      bp::no_init)
      .def("__init__",
           bp::make_constructor(&make_period, bp::default_call_policies(),
                                (bp::arg("model"), "calls", "armature", "K", "K_bandwidth", "Lambda",
                                 "sign_width", "initial", "names")))
      .def("set_mimic", &Period::set_mimic, (bp::arg("self"), "free", "Q", "c", "G"),
           "The robot has mimic joints: its model without them and q_free = Q q + c, "
           "dq_free = G dq.")
      .def("add_fixed", &Period::add_fixed, (bp::arg("self"), "start", "size"))
      .def("add_gradient", &Period::add_gradient, (bp::arg("self"), "start", "gamma"))
      .def("add_exponential", &Period::add_exponential,
           (bp::arg("self"), "start", "scale", "z_per_u", "half_limit"))
      .def("add_mirror", &Period::add_mirror, (bp::arg("self"), "start", "size"))
      .def("add_mirror_part", &Period::add_mirror_part,
           (bp::arg("self"), "initial", "gain", "lower", "bodies_start", "weights", "G", "basis",
            "label"))
      .def("add_natural", &Period::add_natural,
           (bp::arg("self"), "start", "gradient", "lower", "prior", "rate", "bodies_start",
            "rates", "factor"))
      .def("set_prediction", &Period::set_prediction, (bp::arg("self"), "bandwidth"),
           "The filtered regressor and torque of the composite laws, a = bandwidth [1/s].")
      .def("add_composite", &Period::add_composite,
           (bp::arg("self"), "start", "P", "kappa", "least_squares", "forgetting", "bound"))
      .def("add_leak", &Period::add_leak,
           (bp::arg("self"), "start", "rate", "inverse_gain", "prior"))
      .def("add_dead_zone", &Period::add_dead_zone, (bp::arg("self"), "start", "size", "width"))
      .def("add_projection", &Period::add_projection,
           (bp::arg("self"), "start", "lower", "upper"))
      .def("covered", &Period::covered)
      .def("reset", &Period::reset)
      .def("step", &step, (bp::arg("self"), "q", "dq", "q_des", "dq_des", "ddq_des", "dt"))
      .def("step_checked", &step_checked,
           (bp::arg("self"), "q", "dq", "q_des", "dq_des", "ddq_des", "dt"))
      .def("dynamics_regressor", &slotine_li, (bp::arg("self"), "q", "dq", "dq_r", "ddq_r"),
           "Y (nv, 10 per body) of the period's regressor, without the armature columns.")
      .def("estimate", &estimate)
      .def("exponential_state", &Period::exponential_state)
      .def("mirror_state", &Period::mirror_state)
      .def("restore", &Period::restore, (bp::arg("self"), "theta", "z", "mirror", "time"))
      .def("prediction_state", &prediction_state,
           "(W, tau_f, A, B, previous, last torque, alpha's dt, alpha) of the filters and "
           "the last prediction error tau_f - W theta.")
      .def("set_prediction_state", &Period::set_prediction_state,
           (bp::arg("self"), "W", "torque", "A", "B", "previous", "last_torque", "alpha_dt",
            "alpha"))
      .def("composite_gains", &composite_gains, "The composite laws' P, in theta's order.")
      .def("restore_composite_gains", &restore_composite_gains, (bp::arg("self"), "gains"))
      .def("natural_factors", &natural_factors, "The natural laws' F (4 nb, 4), in theta's order.")
      .def("restore_natural_factors", &restore_natural_factors, (bp::arg("self"), "factors"))
      .add_property("time", &Period::time);

  bp::class_<Rk4Plant, boost::noncopyable>(
      "Rk4Plant", "The RK4 integration of pinadapt.Plant over one control period, compiled.",
      bp::no_init)
      .def("__init__", bp::make_constructor(&make_plant, bp::default_call_policies(),
                                            (bp::arg("models"), "viscous", "coulomb",
                                             "sign_width", "amplitude", "frequency")))
      .def("set_mimic", &set_plant_mimic, (bp::arg("self"), "free_models", "Q", "c", "G"),
           "The robot has mimic joints: each stage's model without them and q_free = Q q + c, "
           "dq_free = G dq.")
      .def("advance", &advance,
           (bp::arg("self"), "stage", "q", "dq", "tau", "t", "dt", "steps"))
      .add_property("stages", &Rk4Plant::stages);
}
