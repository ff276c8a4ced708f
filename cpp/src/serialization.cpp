// Arm::from_string: a Model from Pinocchio's own text serialisation (boost::serialization), the
// way a Model crosses from Python (model.saveToString()) without depending on binding internals.
// Its own translation unit, compiled in parallel with arm.cpp.
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/serialization/model.hpp>

#include "nasmc/arm.hpp"

namespace nasmc {

Arm Arm::from_string(const std::string& serialized) {
  pinocchio::Model model;
  model.loadFromString(serialized);
  return Arm(model);
}

}  // namespace nasmc
