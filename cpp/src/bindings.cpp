// Python bindings of the core (nanobind): nasmc.compiled._core. NumPy arrays cross as pointers;
// the loop writes straight into the arrays that nasmc.simulate allocated.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nasmc/arm.hpp"
#include "nasmc/control.hpp"
#include "nasmc/simulation.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using nasmc::Arm;
using nasmc::Matrix;
using nasmc::Vector;

namespace {

using In1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out1 = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out2 = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using OutLong = nb::ndarray<int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Array1 = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using Array2 = nb::ndarray<nb::numpy, double, nb::ndim<2>>;

Eigen::Map<const Vector> view(const In1& a) { return {a.data(), static_cast<Eigen::Index>(a.shape(0))}; }

Vector vector(const In1& a) { return view(a); }

// A vector of n values (the loop's own calls: NaN goes on to the divergence check, as in Python).
void need_size(const In1& a, int n, const char* what) {
  if (static_cast<int>(a.shape(0)) != n)
    throw std::invalid_argument(std::string("nasmc: ") + what + " needs " + std::to_string(n) + " values");
}

// A vector of n finite values, or ValueError (nasmc's Python side then raises its own error).
void need(const In1& a, int n, const char* what) {
  if (static_cast<int>(a.shape(0)) != n)
    throw std::invalid_argument(std::string("nasmc: ") + what + " needs " + std::to_string(n) + " values");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(a.data()[i])) throw std::invalid_argument(std::string("nasmc: ") + what + " is not finite");
}

Array1 to_numpy(const Vector& v) {
  auto* data = new double[v.size()];
  std::copy_n(v.data(), v.size(), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Array1(data, {static_cast<size_t>(v.size())}, owner);
}

Array2 to_numpy(const Matrix& m) {  // C order for NumPy
  auto* data = new double[m.size()];
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(data, m.rows(), m.cols()) = m;
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Array2(data, {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())}, owner);
}

nasmc::Switching switching_code(int code) {
  if (code < 0 || code > 2) throw std::invalid_argument("nasmc: switching code must be 0 (sign), 1 (sat) or 2 (tanh)");
  return static_cast<nasmc::Switching>(code);
}

// One run of the loop: the arrays it reads and writes stay referenced while it lives.
struct Run {
  nasmc::Controller* controller;
  std::vector<Arm*> arms;
  nasmc::Plant plant;
  std::size_t plant_index = 0;
  nasmc::Inputs inputs;
  nasmc::Logs logs;
  long steps;
  int substeps;
  double period, bound;
  std::vector<nb::object> keep;
};

// The data of an optional array of a given shape (columns < 0 for a vector), kept alive by `keep`.
template <typename Array, typename Data>
Data* checked(const nb::object& o, std::vector<nb::object>& keep, const char* what, long rows, long columns) {
  if (o.is_none()) return nullptr;
  auto array = nb::cast<Array>(o);
  const bool vector = columns < 0;
  if (static_cast<long>(array.shape(0)) != rows || (!vector && static_cast<long>(array.shape(1)) != columns))
    throw std::invalid_argument(std::string("nasmc: ") + what + " has the wrong shape for this run");
  keep.push_back(o);
  return array.data();
}

double seconds_per_call(long repeats, const std::function<void()>& call) {
  for (long r = 0; r < std::min(repeats, 100L); ++r) call();  // warm-up
  const auto start = std::chrono::steady_clock::now();
  for (long r = 0; r < repeats; ++r) call();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats;
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "nasmc's compiled core: control laws, the polarised regressor and the fixed-rate loop on Pinocchio.";

  nb::class_<Arm>(m, "Arm", "A robot arm in joint coordinates (a copy of a Pinocchio model, with its own Data).")
      .def(
          "__init__", [](Arm* self, const nb::bytes& serialized) {
            new (self) Arm(Arm::from_string(std::string(serialized.c_str(), serialized.size())));
          },
          "serialized"_a, "From Pinocchio's text serialisation of a Model (model.saveToString().encode()).")
      .def("copy", [](const Arm& a) { return Arm(a); }, "A copy of the model with its own Pinocchio Data.")
      .def_prop_ro("ndof", &Arm::ndof)
      .def_prop_ro("nq", &Arm::nq)
      .def("configuration", [](Arm& a, const In1& q) { need(q, a.ndof(), "q"); return to_numpy(a.configuration(view(q))); })
      .def("mass_matrix", [](Arm& a, const In1& q) { need(q, a.ndof(), "q"); return to_numpy(a.mass_matrix(view(q))); })
      .def("coriolis_matrix", [](Arm& a, const In1& q, const In1& dq) {
        need(q, a.ndof(), "q"); need(dq, a.ndof(), "dq");
        return to_numpy(a.coriolis_matrix(view(q), view(dq)));
      })
      .def("gravity", [](Arm& a, const In1& q) { need(q, a.ndof(), "q"); return to_numpy(a.gravity(view(q))); })
      .def("inverse_dynamics", [](Arm& a, const In1& q, const In1& dq, const In1& ddq) {
        need(q, a.ndof(), "q"); need(dq, a.ndof(), "dq"); need(ddq, a.ndof(), "ddq");
        return to_numpy(a.inverse_dynamics(view(q), view(dq), view(ddq)));
      })
      .def("forward_dynamics", [](Arm& a, const In1& q, const In1& dq, const In1& tau) {
        need(q, a.ndof(), "q"); need(dq, a.ndof(), "dq"); need(tau, a.ndof(), "tau");
        return to_numpy(a.forward_dynamics(view(q), view(dq), view(tau)));
      })
      .def("regressor", [](Arm& a, const In1& q, const In1& dq, const In1& dq_r, const In1& ddq_r) {
        need(q, a.ndof(), "q"); need(dq, a.ndof(), "dq"); need(dq_r, a.ndof(), "dq_r"); need(ddq_r, a.ndof(), "ddq_r");
        return to_numpy(a.regressor(view(q), view(dq), view(dq_r), view(ddq_r)));
      })
      .def(
          "rk4",
          [](Arm& a, const In1& q, const In1& dq, const In1& u, double h, Out1 q_out, Out1 dq_out) {
            const int n = a.ndof();
            need_size(q, n, "q"); need_size(dq, n, "dq"); need_size(u, n, "u");
            if (static_cast<int>(q_out.shape(0)) != n || static_cast<int>(dq_out.shape(0)) != n)
              throw std::invalid_argument("nasmc: q_out and dq_out need one value per joint");
            Eigen::Map<Vector> qo(q_out.data(), n), dqo(dq_out.data(), n);
            return nasmc::rk4(a, view(q), view(dq), view(u), h, qo, dqo);
          },
          "q"_a, "dq"_a, "u"_a, "h"_a, "q_out"_a, "dq_out"_a,
          "One RK4 step of ABA with u held into q_out, dq_out; returns max |dq_out|, or nan when not finite.")
      .def(
          "floor_seconds",
          [](Arm& a, const std::string& call, const In1& q, const In1& dq, long repeats) {
            need(q, a.ndof(), "q"); need(dq, a.ndof(), "dq");
            const Vector config = a.configuration(view(q));
            const Vector v = view(dq);
            const Vector w = 0.5 * v;
            if (call == "aba") return seconds_per_call(repeats, [&] { a.aba_raw(config, v, w); });
            if (call == "rnea") return seconds_per_call(repeats, [&] { a.rnea_raw(config, v, w); });
            if (call == "crba") return seconds_per_call(repeats, [&] { a.crba_raw(config); });
            if (call == "gravity") return seconds_per_call(repeats, [&] { a.gravity_raw(config); });
            if (call == "coriolis") return seconds_per_call(repeats, [&] { a.coriolis_raw(config, v); });
            if (call == "regressor") return seconds_per_call(repeats, [&] { a.regressor_raw(config, v, w); });
            throw std::invalid_argument("nasmc: unknown call " + call);
          },
          "call"_a, "q"_a, "dq"_a, "repeats"_a,
          "Seconds per raw Pinocchio call (aba, rnea, crba, gravity, coriolis, regressor) timed in C++.");

  nb::class_<nasmc::Controller>(m, "Controller", "A control law of the core.")
      .def(
          "step",
          [](nasmc::Controller& c, const In1& q, const In1& dq, const In1& q_d, const In1& dq_d, const In1& ddq_d,
             double period) {
            const int n = c.ndof();
            need_size(q, n, "q"); need_size(dq, n, "dq"); need_size(q_d, n, "q_d"); need_size(dq_d, n, "dq_d");
            need_size(ddq_d, n, "ddq_d");
            return to_numpy(c.step(view(q), view(dq), view(q_d), view(dq_d), view(ddq_d), period));
          },
          "q"_a, "dq"_a, "q_d"_a, "dq_d"_a, "ddq_d"_a, "period"_a)
      .def(
          "step_state",
          [](nasmc::Controller& c, const In1& q, const In1& dq, const In1& q_d, const In1& dq_d, const In1& ddq_d,
             double period, Out1 tau, nb::object eta, nb::object theta) {
            const int n = c.ndof();
            need_size(q, n, "q"); need_size(dq, n, "dq"); need_size(q_d, n, "q_d"); need_size(dq_d, n, "dq_d");
            need_size(ddq_d, n, "ddq_d");
            Vector* estimate = c.estimate();
            double* theta_data = nullptr;
            if (estimate != nullptr && !theta.is_none()) {
              auto array = nb::cast<Out1>(theta);
              if (array.shape(0) != static_cast<size_t>(estimate->size()))
                throw std::invalid_argument("nasmc: theta has the wrong size");
              theta_data = array.data();
              *estimate = Eigen::Map<const Vector>(theta_data, estimate->size());
            }
            const Vector& out = c.step(view(q), view(dq), view(q_d), view(dq_d), view(ddq_d), period);
            std::copy_n(out.data(), n, tau.data());
            if (theta_data != nullptr) std::copy_n(estimate->data(), estimate->size(), theta_data);
            const Vector* sliding = c.sliding_variable();
            if (sliding != nullptr && !eta.is_none()) std::copy_n(sliding->data(), n, nb::cast<Out1>(eta).data());
          },
          "q"_a, "dq"_a, "q_d"_a, "dq_d"_a, "ddq_d"_a, "period"_a, "tau"_a, "eta"_a.none(), "theta"_a.none(),
          "A step whose estimate is read from and written back to theta (in place), η into eta, τ into tau.")
      .def("reset", &nasmc::Controller::reset)
      .def_prop_rw(
          "estimate",
          [](nasmc::Controller& c) -> nb::object {
            const Vector* e = c.estimate();
            return e ? nb::cast(to_numpy(*e)) : nb::none();
          },
          [](nasmc::Controller& c, const In1& value) {
            Vector* e = c.estimate();
            if (!e || value.shape(0) != static_cast<size_t>(e->size()))
              throw std::invalid_argument("nasmc: this controller has no estimate of that size");
            *e = view(value);
          })
      .def_prop_ro("sliding_variable", [](nasmc::Controller& c) -> nb::object {
        const Vector* e = c.sliding_variable();
        return e ? nb::cast(to_numpy(*e)) : nb::none();
      });

  m.def(
      "pd_gravity", [](const Arm& arm, const In1& Kp, const In1& Kd) -> std::unique_ptr<nasmc::Controller> {
        return std::make_unique<nasmc::PDGravity>(arm, vector(Kp), vector(Kd));
      },
      "arm"_a, "Kp"_a, "Kd"_a);
  m.def(
      "computed_torque", [](const Arm& arm, const In1& Kp, const In1& Kd) -> std::unique_ptr<nasmc::Controller> {
        return std::make_unique<nasmc::ComputedTorque>(arm, vector(Kp), vector(Kd));
      },
      "arm"_a, "Kp"_a, "Kd"_a);
  m.def(
      "sliding_mode",
      [](const Arm& arm, const In1& K1, const In1& K2, const In1& sigma, int switching,
         double boundary) -> std::unique_ptr<nasmc::Controller> {
        return std::make_unique<nasmc::SlidingMode>(arm, vector(K1), vector(K2), vector(sigma),
                                                    switching_code(switching), boundary);
      },
      "arm"_a, "K1"_a, "K2"_a, "sigma"_a, "switching"_a, "boundary"_a);
  m.def(
      "adaptive_sliding_mode",
      [](const Arm& arm, const In1& K1, const In1& K2, const In1& sigma, const In1& Lambda, const In1& theta0,
         const In1& lower, const In1& upper, double leakage, const std::vector<int>& columns, int switching,
         double boundary) -> std::unique_ptr<nasmc::Controller> {
        nasmc::Adaptation adaptation{vector(Lambda), vector(theta0), vector(lower), vector(upper), leakage, columns};
        return std::make_unique<nasmc::AdaptiveSlidingMode>(arm, vector(K1), vector(K2), vector(sigma),
                                                            std::move(adaptation), switching_code(switching), boundary);
      },
      "arm"_a, "K1"_a, "K2"_a, "sigma"_a, "Lambda"_a, "theta0"_a, "lower"_a, "upper"_a, "leakage"_a, "columns"_a,
      "switching"_a, "boundary"_a);

  nb::class_<Run>(m, "Run", "One run of the fixed-rate loop over arrays that nasmc.simulate allocated.")
      .def(
          "__init__",
          [](Run* self, nasmc::Controller& controller, std::vector<Arm*> arms, std::vector<long> change_steps,
             nb::object q_des, nb::object dq_des, nb::object ddq_des, nb::object applied, nb::object torque_limit,
             nb::object position_noise, nb::object velocity_noise, nb::object resolution, long delay, nb::object q_log,
             nb::object dq_log, nb::object tau_log, nb::object eta_log, nb::object theta_log, nb::object call_seconds,
             nb::object saturated, long steps, int substeps, double period, double bound) {
            new (self) Run();
            if (arms.empty() || change_steps.size() + 1 != arms.size())
              throw std::invalid_argument("nasmc: give one change step per plant after the first");
            for (Arm* arm : arms)
              if (arm->ndof() != controller.ndof()) throw std::invalid_argument("nasmc: plant and controller differ");
            if (substeps < 1 || steps < 1) throw std::invalid_argument("nasmc: steps and substeps must be >= 1");
            self->controller = &controller;
            self->plant = {arms, change_steps};
            auto& keep = self->keep;
            const long n = controller.ndof();
            const long p = controller.estimate() ? controller.estimate()->size() : 0;
            if (delay < 0) throw std::invalid_argument("nasmc: the sensor delay must be >= 0");
            self->inputs = {checked<In2, const double>(q_des, keep, "q_des", steps, n),
                            checked<In2, const double>(dq_des, keep, "dq_des", steps, n),
                            checked<In2, const double>(ddq_des, keep, "ddq_des", steps, n),
                            checked<In2, const double>(applied, keep, "applied", steps * substeps, n),
                            checked<In1, const double>(torque_limit, keep, "torque_limit", n, -1),
                            checked<In2, const double>(position_noise, keep, "position_noise", steps, n),
                            checked<In2, const double>(velocity_noise, keep, "velocity_noise", steps, n),
                            checked<In1, const double>(resolution, keep, "resolution", n, -1),
                            delay};
            self->logs = {checked<Out2, double>(q_log, keep, "q_log", steps + 1, n),
                          checked<Out2, double>(dq_log, keep, "dq_log", steps + 1, n),
                          checked<Out2, double>(tau_log, keep, "tau_log", steps, n),
                          checked<Out2, double>(eta_log, keep, "eta_log", steps, n),
                          checked<Out2, double>(theta_log, keep, "theta_log", steps, p),
                          checked<Out1, double>(call_seconds, keep, "call_seconds", steps, -1),
                          nullptr};
            if (int64_t* counts = checked<OutLong, int64_t>(saturated, keep, "saturated", n, -1))
              self->logs.saturated = reinterpret_cast<long*>(counts);
            if ((self->inputs.position_noise == nullptr) != (self->inputs.velocity_noise == nullptr))
              throw std::invalid_argument("nasmc: give both sensor noises or neither");
            if (!self->inputs.q_des || !self->inputs.dq_des || !self->inputs.ddq_des || !self->inputs.applied ||
                !self->logs.q || !self->logs.dq || !self->logs.tau)
              throw std::invalid_argument("nasmc: the reference, disturbance and state logs are required");
            if (self->inputs.torque_limit && !self->logs.saturated)
              throw std::invalid_argument("nasmc: a torque limit needs the saturation counts");
            if (self->logs.eta && !controller.sliding_variable())
              throw std::invalid_argument("nasmc: this controller has no sliding variable");
            if (self->logs.theta && !controller.estimate())
              throw std::invalid_argument("nasmc: this controller has no estimate");
            self->steps = steps;
            self->substeps = substeps;
            self->period = period;
            self->bound = bound;
          },
          "controller"_a, "arms"_a, "change_steps"_a, "q_des"_a, "dq_des"_a, "ddq_des"_a, "applied"_a,
          "torque_limit"_a.none(), "position_noise"_a.none(), "velocity_noise"_a.none(), "resolution"_a.none(),
          "delay"_a, "q_log"_a, "dq_log"_a, "tau_log"_a, "eta_log"_a.none(), "theta_log"_a.none(),
          "call_seconds"_a.none(), "saturated"_a.none(), "steps"_a, "substeps"_a, "period"_a, "bound"_a,
          nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>())
      .def_prop_ro("plant_index", [](const Run& r) { return r.plant_index; },
                   "Index of the plant in use (0 the first, i after the i-th change).")
      .def(
          "run",
          [](Run& r, long begin, long end) {
            if (begin < 0 || end > r.steps || begin > end) throw std::invalid_argument("nasmc: steps out of range");
            nb::gil_scoped_release release;
            return nasmc::run_steps(*r.controller, r.plant, r.plant_index, r.inputs, r.logs, r.steps, r.substeps,
                                    r.period, r.bound, begin, end);
          },
          "begin"_a, "end"_a, "Steps [begin, end); returns -1, or the step after which the run diverged.");
}
