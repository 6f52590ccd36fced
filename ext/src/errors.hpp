// The errors of the compiled period and plant, turned into pinadapt's Python exceptions by
// the bindings.
#pragma once

#include <string>

namespace pinadapt {

struct InputError {
  std::string message;
};
struct SimulationError {
  std::string message;
  double time;
};
struct EstimatorOverflow {
  std::string parameter;
  double integral;
  double time;
  double limit;  // the integral at which this parameter's estimate leaves double precision
  double dt;     // the period whose step took it there
};

}  // namespace pinadapt
