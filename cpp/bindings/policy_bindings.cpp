// Bindings of the policy file and the policy pilot (rfppo/policy_file.hpp, policy_pilot.hpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>

#include "flight_dicts.hpp"
#include "rfppo/policy_pilot.hpp"
#include "rfppo/step_timing.hpp"
#include "settings_dict.hpp"

namespace py = pybind11;
using namespace rfppo;

DenseNetwork networkFromLayers(const py::list& layers, const char* name);  // env_bindings.cpp

void bindPolicy(py::module_& m) {
  using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
  using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
  m.attr("POLICY_FILE_FORMAT") = kPolicyFileFormat;
  py::class_<PolicyFile>(m, "PolicyFile", "A trained policy as C++ reads it (rfppo/policy_file.hpp).")
      .def(py::init([](const py::list& actor, const FloatArray& log_std, const DoubleArray& mean, const DoubleArray& var,
                       bool normalize, double obs_clip, const py::dict& env_config, const std::string& aircraft,
                       const std::string& source) {
             return makePolicyFile(networkFromLayers(actor, "actor"),
                                   std::vector<float>(log_std.data(), log_std.data() + log_std.size()),
                                   std::vector<double>(mean.data(), mean.data() + mean.size()),
                                   std::vector<double>(var.data(), var.data() + var.size()), normalize, obs_clip,
                                   bindings::configFromDict(envConfigSettings(), env_config, "env config"), aircraft,
                                   source);
           }),
           py::arg("actor"), py::arg("log_std"), py::arg("obs_mean"), py::arg("obs_var"), py::arg("normalize"),
           py::arg("obs_clip"), py::arg("env_config"), py::arg("aircraft") = "paper", py::arg("source") = "<policy>")
      .def_static("load", &loadPolicyFile, py::arg("path"), "Reads a policy file (format rfppo-policy/1).")
      .def_property_readonly("source", [](const PolicyFile& f) { return f.source; })
      .def_property_readonly("aircraft", [](const PolicyFile& f) { return f.aircraft; })
      .def_property_readonly("rfppo_version", [](const PolicyFile& f) { return f.rfppo_version; })
      .def_property_readonly("observation_size", [](const PolicyFile& f) { return f.env.observationSize(); })
      .def_property_readonly("normalize", [](const PolicyFile& f) { return f.normalize; })
      .def_property_readonly("obs_clip", [](const PolicyFile& f) { return f.obs_clip; })
      .def_property_readonly("env_config", [](const PolicyFile& f) { return bindings::settingsDict(envConfigSettings(), f.env); })
      .def_property_readonly("obs_mean", [](const PolicyFile& f) { return f.statistics.mean; })
      .def_property_readonly("obs_var", [](const PolicyFile& f) { return f.statistics.var; })
      .def("mean_action", [](const PolicyFile& f, const FloatArray& x) {
             const std::size_t dim = f.env.observationSize();
             if (x.ndim() != 2 || static_cast<std::size_t>(x.shape(1)) != dim)
               throw std::invalid_argument("observations must have shape (rows, " + std::to_string(dim) + ")");
             const std::size_t n = static_cast<std::size_t>(x.shape(0));
             py::array_t<float> out({static_cast<py::ssize_t>(n), py::ssize_t{4}});
             std::vector<float> normalized, scratch;
             meanActions(f, x.data(), n, out.mutable_data(), normalized, scratch);
             return out;
           }, py::arg("observations"), "The deterministic actions in [-1, 1]^4 for raw observations [rows, D].");
  py::class_<PolicyPilot>(m, "PolicyPilot", "Flies a PolicyFile step by step (rfppo/policy_pilot.hpp).")
      .def(py::init<PolicyFile>(), py::arg("policy"))
      .def("reset", &PolicyPilot::reset)
      .def("act", [](PolicyPilot& p, const FlightSimulator& sim) {
             const FieldAction a = p.act(sim);
             return py::make_tuple(a.beta, a.rho, a.sigma, a.theta);
           }, py::arg("simulator"), "(beta, rho, sigma, theta) for the flight's next step.")
      .def_property_readonly("previous_action", [](const PolicyPilot& p) {
             return std::vector<float>(p.previousAction().begin(), p.previousAction().end());
           })
      .def_property_readonly("policy", &PolicyPilot::policy, py::return_value_policy::reference_internal);
  m.def("time_policy_step",
        [](PolicyPilot& pilot, const FlightSimulator& sim, int samples, int repeats) {
          py::gil_scoped_release release;
          return timePolicyStep(pilot, sim, samples, repeats);
        },
        py::arg("pilot"), py::arg("simulator"), py::arg("samples") = 31, py::arg("repeats") = 2000,
        "Benchmark: median seconds of one C++ policy decision (observation, normalisation, actor, action map).");
  m.def("fly_policy",
        [](const Scenario& scenario, PolicyPilot& pilot, const py::object& safety_filter, std::size_t max_steps) {
          PolicyFlightOptions options;
          options.max_steps = max_steps;
          if (!safety_filter.is_none())
            options.safety_filter = bindings::configFromDict(safetyFilterSettings(), safety_filter.cast<py::dict>(),
                                                             "safety filter setting");
          Flight flight;
          {
            py::gil_scoped_release release;
            flight = flyPolicy(scenario, pilot, options);
          }
          return py::make_tuple(bindings::flightArrays(flight), bindings::metricsDict(computeMetrics(flight, scenario)));
        },
        py::arg("scenario"), py::arg("pilot"), py::arg("safety_filter") = py::none(), py::arg("max_steps") = 0,
        "The whole closed loop in C++: (arrays, metrics) as FlightSimulator.arrays()/metrics() give them.");
}
