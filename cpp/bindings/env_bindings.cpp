// Bindings of the batched RL environment: buffers are numpy views of the C++ arrays (no
// copies), the batch step releases the GIL, and a Python key-point judge re-acquires it.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "settings_dict.hpp"
#include "rfppo/batch_env.hpp"
#include "rfppo/key_point_judge.hpp"
#include "rfppo/rollout.hpp"

namespace py = pybind11;
using namespace rfppo;

namespace {

/// An EnvConfig from a dict of Python values (names, kinds and ranges from envConfigSettings()).
EnvConfig configFromDict(const py::dict& d) { return bindings::configFromDict(envConfigSettings(), d, "env config"); }

py::list observationLayoutList(const EnvConfig& config) {
  py::list out;
  for (const ObservationBlock& b : observationLayout(config))
    out.append(py::dict(py::arg("name") = b.name, py::arg("start") = b.start, py::arg("size") = b.size,
                        py::arg("scale") = b.scale, py::arg("doc") = b.doc));
  return out;
}

template <typename T>
py::array_t<T> view(const std::vector<T>& v, std::vector<py::ssize_t> shape, py::handle owner) {
  return py::array_t<T>(shape, v.data(), owner);
}

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// The rows of a 2-D array of `dim` columns; throws naming `what` for another shape.
std::size_t rows(const FloatArray& x, std::size_t dim, const char* what) {
  if (x.ndim() != 2 || static_cast<std::size_t>(x.shape(1)) != dim)
    throw std::invalid_argument(std::string(what) + " must have shape (rows, " + std::to_string(dim) + ")");
  return static_cast<std::size_t>(x.shape(0));
}

}  // namespace

/// A DenseNetwork from [(W [inputs, outputs], b [outputs]), ...] (numpy, float32).
DenseNetwork networkFromLayers(const py::list& layers, const char* name) {
  DenseNetwork net;
  if (layers.empty()) throw std::invalid_argument(std::string("the ") + name + " has no layers");
  for (py::handle item : layers) {
    auto pair = item.cast<py::tuple>();
    if (pair.size() != 2) throw std::invalid_argument(std::string("each ") + name + " layer is a (weight, bias) pair");
    auto w = pair[0].cast<FloatArray>();
    auto b = pair[1].cast<FloatArray>();
    if (w.ndim() != 2 || b.ndim() != 1)
      throw std::invalid_argument(std::string("a ") + name + " layer needs a 2-D weight [inputs, outputs] and a 1-D bias");
    net.addLayer(std::vector<float>(w.data(), w.data() + w.size()), std::vector<float>(b.data(), b.data() + b.size()),
                 static_cast<std::size_t>(w.shape(0)), static_cast<std::size_t>(w.shape(1)));
  }
  return net;
}

namespace {

void bindEnvConfig(py::module_& m) {
  m.attr("STATUS_UNREACHABLE") = kStatusUnreachable;
  {
    py::dict statuses;  // every episode outcome code and its name (FlightStatus, plus Alg 2's)
    for (FlightStatus s : {FlightStatus::Flying, FlightStatus::ReachedGoal, FlightStatus::TerrainCollision,
                           FlightStatus::ThreatCollision, FlightStatus::LeftMap, FlightStatus::StepLimit})
      statuses[py::int_(static_cast<int>(s))] = statusName(s);
    statuses[py::int_(kStatusUnreachable)] = "unreachable";
    m.attr("EPISODE_STATUSES") = statuses;
    const FieldAction paper;
    m.attr("PAPER_IFDS") = py::make_tuple(paper.beta, paper.rho, paper.sigma, paper.theta);
  }
  m.attr("OBSERVATION_LIMIT") = kObservationLimit;
  m.def("reward_terms", [] {
    py::list out;
    for (const RewardTermField& term : kRewardTermTable)
      out.append(py::dict(py::arg("name") = term.name, py::arg("doc") = term.doc));
    return out;
  }, "The reward terms in the order the env reports them (BatchEnv.reward_terms() columns): [{name, doc}].");
  m.def("env_config_settings", [] { return bindings::settingsInfo(envConfigSettings()); },
        "The schema of the env config: [{name, kind, unit, default, min, max, max_entries, doc}].");
  m.def("safety_filter_settings", [] { return bindings::settingsInfo(safetyFilterSettings()); },
        "The schema of the safety filter's settings.");
  py::class_<EnvConfig>(m, "NativeEnvConfig", "An env config (observation layout, action map, rewards).")
      .def(py::init([](const py::dict& d) { return configFromDict(d); }), py::arg("config") = py::dict())
      .def_property_readonly("observation_size", &EnvConfig::observationSize)
      .def("observation_layout", &observationLayoutList, "The observation's blocks (rfppo._core.observation_layout).")
      .def("settings", [](const EnvConfig& c) { return bindings::settingsDict(envConfigSettings(), c); },
           "Every setting by name, as the C++ config holds it.")
      .def("map_action", [](const EnvConfig& c, const std::vector<float>& a) {
        if (a.size() != 4) throw std::invalid_argument("an action has 4 components");
        const FieldAction f = c.action.map(a.data());
        return py::make_tuple(f.beta, f.rho, f.sigma, f.theta);
      }, py::arg("action"), "(beta, rho, sigma, theta) of an action in [-1, 1]^4 (clipped).")
      .def("unmap_action", [](const EnvConfig& c, double beta, double rho, double sigma, double theta) {
        float a[4];
        c.action.unmap(FieldAction{beta, rho, sigma, theta}, a);
        return py::make_tuple(a[0], a[1], a[2], a[3]);
      }, py::arg("beta"), py::arg("rho"), py::arg("sigma"), py::arg("theta"),
         "The action in [-1, 1]^4 that maps to (beta, rho, sigma, theta) (each component clipped).")
      .def("trained_field", [](const EnvConfig& c, const FluidFieldConfig& field) { return trainedField(c, field); },
           py::arg("field"), "`field` with this env's ground field and look-ahead constants (what a policy "
           "trained in it flies).");
  m.def("observation_layout", &observationLayoutList, py::arg("config"),
        "The observation's blocks for an env config, in order, every block listed (size 0 where the config has "
        "none of it): [{name, start, size, scale, doc}].");
  m.def("observation", [](const FlightSimulator& sim, const EnvConfig& config, const std::vector<float>& previous_action) {
    if (previous_action.size() != 4) throw std::invalid_argument("previous_action has 4 components");
    const Scenario& sc = sim.scenario();
    py::array_t<float> out(static_cast<py::ssize_t>(config.observationSize()));
    buildObservation(sim, config, std::max(1.0, (sc.goal - sc.start).norm()), previous_action.data(), out.mutable_data());
    return out;
  }, py::arg("simulator"), py::arg("config"), py::arg("previous_action"),
     "The env's observation of a flight in progress (the same code as the env).");
}

void bindBatchEnv(py::module_& m) {
  py::class_<BatchEnv>(m, "BatchEnv")
      .def(py::init([](std::shared_ptr<Terrain> terrain, std::size_t n, const py::dict& config,
                       const std::vector<Scenario>& scenarios) {
             return std::make_unique<BatchEnv>(terrain, n, configFromDict(config), scenarios);
           }),
           py::arg("terrain"), py::arg("num_envs"), py::arg("config") = py::dict(),
           py::arg("scenarios") = std::vector<Scenario>{})
      .def_property_readonly("num_envs", &BatchEnv::size)
      .def_property_readonly("observation_size", &BatchEnv::observationSize)
      .def_property_readonly("key_point_checks", &BatchEnv::keyPointChecks)
      .def("reset", &BatchEnv::reset, py::arg("seed"), py::call_guard<py::gil_scoped_release>())
      .def("reset_one", &BatchEnv::resetOne, py::arg("index"), py::arg("seed"))
      .def("step",
           [](BatchEnv& env, const py::array_t<float, py::array::c_style | py::array::forcecast>& actions) {
             if (actions.ndim() != 2 || actions.shape(0) != static_cast<py::ssize_t>(env.size()) ||
                 actions.shape(1) != 4)
               throw std::invalid_argument("actions must have shape (" + std::to_string(env.size()) + ", 4)");
             py::gil_scoped_release release;
             env.step(actions.data());
           },
           py::arg("actions"))
      .def("episode_replays",
           [](const BatchEnv& env) {
             py::list out;
             for (const EpisodeReplay& r : env.episodeReplays()) {
               py::array_t<float> actions({static_cast<py::ssize_t>(r.actions.size() / 4), py::ssize_t{4}});
               std::copy(r.actions.begin(), r.actions.end(), actions.mutable_data());
               py::dict d;
               d["rng_state"] = r.rng_state;
               d["episodes_before"] = r.episodes_before;
               d["actions"] = actions;
               if (r.scenario_seed) d["scenario_seed"] = *r.scenario_seed;
               out.append(d);
             }
             return out;
           },
           "Per environment {rng_state, episodes_before, actions (steps x 4), scenario_seed}: what resumes its "
           "episode.")
      .def("restore_episode_replays",
           [](BatchEnv& env, const py::list& replays) {
             std::vector<EpisodeReplay> native;
             for (const py::handle& item : replays) {
               const auto d = item.cast<py::dict>();
               for (const char* key : {"rng_state", "episodes_before", "actions"})
                 if (!d.contains(key)) throw std::invalid_argument(std::string("an episode replay lacks '") + key + "'");
               const auto actions = d["actions"].cast<py::array_t<float, py::array::c_style | py::array::forcecast>>();
               if (actions.ndim() != 2 || actions.shape(1) != 4)
                 throw std::invalid_argument("an episode replay's actions must have shape (steps, 4)");
               std::optional<std::uint64_t> seed;  // absent in checkpoints written before hard-scenario replay
               if (d.contains("scenario_seed")) seed = d["scenario_seed"].cast<std::uint64_t>();
               native.push_back({d["rng_state"].cast<std::string>(), d["episodes_before"].cast<std::uint64_t>(),
                                 std::vector<float>(actions.data(), actions.data() + actions.size()), seed});
             }
             py::gil_scoped_release release;
             env.restoreEpisodeReplays(native);
           },
           py::arg("replays"), "Rebuilds every environment's episode in progress from episode_replays().")
      .def("set_judge",
           [](BatchEnv& env, py::object judge) {
             if (judge.is_none()) {
               env.setJudge(nullptr);
               return;
             }
             if (!PyCallable_Check(judge.ptr())) throw std::invalid_argument("the judge must be callable or None");
             // Called from the batch step with the GIL released: take it back for the call.
             auto fn = std::make_shared<py::object>(judge);
             env.setJudge([fn](const ReachabilityQuery& q) {
               py::gil_scoped_acquire acquire;
               try {
                 py::object out = (*fn)(q.state.position, q.state.track_rad, q.state.climb_rad, q.time_s,
                                        *q.scenario);
                 auto pair = out.cast<std::pair<bool, double>>();
                 return Reachability{pair.first, pair.second};
               } catch (py::error_already_set& e) {
                 throw std::runtime_error(std::string("key-point judge failed: ") + e.what());
               } catch (const py::cast_error&) {
                 throw std::runtime_error("key-point judge must return (reachable: bool, fail_step: float)");
               }
             });
           },
           py::arg("judge"),
           "judge(position, track, climb, time, scenario) -> (reachable, fail_step), or None.")
      .def("set_md_rrt_judge",
           [](BatchEnv& env, std::shared_ptr<Terrain> terrain, const MdRrtStarConfig& config, std::size_t max_iterations,
              double time_limit) { env.setJudge(mdRrtStarJudge(terrain, config, max_iterations, time_limit)); },
           py::arg("terrain"), py::arg("config"), py::arg("max_iterations"), py::arg("time_limit"),
           "Alg 2 with MD-RRT* in C++ (no Python in the loop).");
}

/// The env's buffers: numpy views of the C++ arrays (no copies).
void bindBatchEnvBuffers(py::module_& m) {
  auto env = py::reinterpret_borrow<py::class_<BatchEnv>>(m.attr("BatchEnv"));
  env
      .def("observations", [](py::object self) {
        const BatchEnv& e = self.cast<const BatchEnv&>();
        return view(e.observations(), {static_cast<py::ssize_t>(e.size()), static_cast<py::ssize_t>(e.observationSize())}, self);
      })
      .def("final_observations", [](py::object self) {
        const BatchEnv& e = self.cast<const BatchEnv&>();
        return view(e.finalObservations(), {static_cast<py::ssize_t>(e.size()), static_cast<py::ssize_t>(e.observationSize())}, self);
      })
      .def("final_mask", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.finalMask(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("rewards", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.rewards(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("terminated", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.terminated(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("truncated", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.truncated(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("reward_terms", [](py::object self) {
        const BatchEnv& e = self.cast<const BatchEnv&>();
        return view(e.rewardTerms(), {static_cast<py::ssize_t>(e.size()), BatchEnv::kRewardTerms}, self);
      })
      .def("teacher_actions", [](py::object self) {
        const BatchEnv& e = self.cast<const BatchEnv&>();
        return view(e.teacherActions(), {static_cast<py::ssize_t>(e.size()), 4}, self);
      }, "[N, 4]: the safety filter's field as an action where it replaced this step's proposal (else the proposal).")
      .def("teacher_mask", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.teacherMask(), {static_cast<py::ssize_t>(e.size())}, self); },
           "[N]: 1 where teacher_actions holds the filter's replacement, else 0.")
      .def("scenario_seeds", [](py::object self) {
        const BatchEnv& e = self.cast<const BatchEnv&>();
        return view(e.scenarioSeeds(), {static_cast<py::ssize_t>(e.size())}, self);
      }, "[N]: the generated scenario's seed of the episode that ended this step (else of the running one).")
      .def("set_hard_scenario_seeds", &BatchEnv::setHardScenarioSeeds, py::arg("seeds"),
           "Hard-scenario replay (env setting hard_replay_probability): the seeds an episode replays.")
      .def_property_readonly("hard_scenario_seeds", &BatchEnv::hardScenarioSeeds)
      .def("episode_filtered_steps", [](py::object self) {
        const BatchEnv& e = self.cast<const BatchEnv&>();
        return view(e.episodeFilteredSteps(), {static_cast<py::ssize_t>(e.size())}, self);
      }, "[N]: steps of the episode that ended this step the safety filter replaced.")
      .def("end_status", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.endStatus(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("episode_returns", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.episodeReturns(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("episode_lengths", [](py::object self) { const BatchEnv& e = self.cast<const BatchEnv&>(); return view(e.episodeLengths(), {static_cast<py::ssize_t>(e.size())}, self); })
      .def("scenario", [](const BatchEnv& e, std::size_t i) { return e.simulator(i).scenario(); }, py::arg("index"))
      .def("state", [](const BatchEnv& e, std::size_t i) {
        const FlightSimulator& s = e.simulator(i);
        return py::make_tuple(s.state().position, s.state().track_rad, s.state().climb_rad, s.time(), s.steps());
      }, py::arg("index"), "(position, track, climb, time, steps) of the running episode.")
      .def("map_action", [](const BatchEnv& e, const std::vector<float>& a) {
        if (a.size() != 4) throw std::invalid_argument("an action has 4 components");
        const FieldAction f = e.config().action.map(a.data());
        return py::make_tuple(f.beta, f.rho, f.sigma, f.theta);
      }, py::arg("action"), "(beta, rho, sigma, theta) of an action in [-1, 1]^4 (clipped).");

}

void bindGaussianPolicy(py::module_& m) {
  py::class_<GaussianPolicy>(m, "GaussianPolicy", "The policy outside autograd (rfppo/gaussian_policy.hpp).")
      .def(py::init([](const py::list& actor, const py::list& critic, const FloatArray& log_std, std::size_t dim) {
             return GaussianPolicy(networkFromLayers(actor, "actor"),
                                   critic.empty() ? DenseNetwork{} : networkFromLayers(critic, "critic"),
                                   std::vector<float>(log_std.data(), log_std.data() + log_std.size()), dim);
           }),
           py::arg("actor"), py::arg("critic"), py::arg("log_std"), py::arg("observation_size"),
           "actor/critic: [(W [inputs, outputs], b), ...] float32, ReLU between layers (critic [] to act only).")
      .def("mean", [](const GaussianPolicy& p, const FloatArray& x) {
             const std::size_t n = rows(x, p.observationSize(), "observations");
             py::array_t<float> out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(p.actionSize())});
             std::vector<float> scratch;
             p.mean(x.data(), n, out.mutable_data(), scratch);
             return out;
           }, py::arg("normalized"), "tanh(actor(x)) for normalised observations [rows, D]: the deterministic action.")
      .def("value", [](const GaussianPolicy& p, const FloatArray& x) {
             const std::size_t n = rows(x, p.observationSize(), "observations");
             py::array_t<float> out(static_cast<py::ssize_t>(n));
             std::vector<float> scratch;
             p.value(x.data(), n, out.mutable_data(), scratch);
             return out;
           }, py::arg("normalized"))
      .def("sample", [](const GaussianPolicy& p, const FloatArray& x, const FloatArray& noise) {
             const std::size_t n = rows(x, p.observationSize(), "observations");
             if (rows(noise, p.actionSize(), "noise") != n) throw std::invalid_argument("noise needs one row per observation");
             py::array_t<float> raw({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(p.actionSize())}),
                 logp(static_cast<py::ssize_t>(n)),
                 values(static_cast<py::ssize_t>(n));
             std::vector<float> scratch;
             p.sample(x.data(), n, noise.data(), raw.mutable_data(), logp.mutable_data(), values.mutable_data(), scratch);
             return py::make_tuple(raw, logp, values);
           }, py::arg("normalized"), py::arg("noise"), "(raw actions, log probabilities, values) for given noise.");
  m.def("normalize_observations",
        [](const FloatArray& x, const DoubleArray& mean, const DoubleArray& var, double clip) {
          const std::size_t dim = static_cast<std::size_t>(mean.size());
          if (var.size() != mean.size()) throw std::invalid_argument("mean and var differ in length");
          const std::size_t n = rows(x, dim, "observations");
          const RunningMeanStd stats{std::vector<double>(mean.data(), mean.data() + dim),
                                     std::vector<double>(var.data(), var.data() + dim), 0.0};
          py::array_t<float> out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(dim)});
          stats.normalize(x.data(), n, clip, out.mutable_data());
          return out;
        }, py::arg("observations"), py::arg("mean"), py::arg("var"), py::arg("clip"),
        "clip((x - mean) / sqrt(var + 1e-8), -clip, clip) as float32 (the rollouts' normalisation).");
  m.def("update_observation_statistics",
        [](const FloatArray& x, py::array_t<double, py::array::c_style> mean, py::array_t<double, py::array::c_style> var,
               double count) {
          const std::size_t dim = static_cast<std::size_t>(mean.size());
          if (var.size() != mean.size() || !mean.writeable() || !var.writeable())
            throw std::invalid_argument("mean and var must be writeable arrays of one length");
          const std::size_t n = rows(x, dim, "observations");
          RunningMeanStd stats{std::vector<double>(mean.data(), mean.data() + dim),
                               std::vector<double>(var.data(), var.data() + dim), count};
          stats.update(x.data(), n);
          std::copy(stats.mean.begin(), stats.mean.end(), mean.mutable_data());
          std::copy(stats.var.begin(), stats.var.end(), var.mutable_data());
          return stats.count;
        }, py::arg("observations"), py::arg("mean"), py::arg("var"), py::arg("count"),
        "Adds a batch to running statistics (mean, var updated in place); returns the new count.");
}

void bindRolloutCollector(py::module_& m) {
  py::class_<RolloutCollector>(m, "RolloutCollector",
                               "Collects a PPO rollout from a BatchEnv in one call (see rfppo/rollout.hpp).")
      .def(py::init([](BatchEnv& env, std::size_t steps, double gamma, double reward_scale, bool normalize,
                       double obs_clip) {
             return std::make_unique<RolloutCollector>(env, RolloutSettings{steps, gamma, reward_scale, normalize, obs_clip});
           }),
           py::arg("env"), py::arg("steps"), py::arg("gamma"), py::arg("reward_scale") = 1.0,
           py::arg("normalize") = true, py::arg("obs_clip") = 10.0, py::keep_alive<1, 2>())
      .def("set_policy",
           [](RolloutCollector& c, const py::list& actor, const py::list& critic, const FloatArray& log_std) {
             c.setPolicy(networkFromLayers(actor, "actor"), networkFromLayers(critic, "critic"),
                         std::vector<float>(log_std.data(), log_std.data() + log_std.size()));
           },
           py::arg("actor"), py::arg("critic"), py::arg("log_std"),
           "actor/critic: [(W [inputs, outputs], b), ...] with ReLU between layers; log_std: 4 values.")
      .def("collect",
           [](RolloutCollector& c, py::array_t<float, py::array::c_style | py::array::forcecast> noise,
              py::array_t<double, py::array::c_style> mean, py::array_t<double, py::array::c_style> var,
              double count) {
             const std::size_t T = c.settings().steps;
             const py::ssize_t n = static_cast<py::ssize_t>(c.nextValues().size());
             if (noise.ndim() != 3 || noise.shape(0) != static_cast<py::ssize_t>(T) || noise.shape(1) != n ||
                 noise.shape(2) != 4)
               throw std::invalid_argument("noise must have shape (" + std::to_string(T) + ", " + std::to_string(n) + ", 4)");
             if (mean.ndim() != 1 || var.ndim() != 1 || mean.size() != var.size())
               throw std::invalid_argument("mean and var must be 1-D arrays of one length");
             if (!mean.writeable() || !var.writeable()) throw std::invalid_argument("mean and var must be writeable");
             RunningMeanStd stats{std::vector<double>(mean.data(), mean.data() + mean.size()),
                                  std::vector<double>(var.data(), var.data() + var.size()), count};
             std::vector<EpisodeRecord> episodes;
             {
               py::gil_scoped_release release;
               episodes = c.collect(noise.data(), stats);
             }
             std::copy(stats.mean.begin(), stats.mean.end(), mean.mutable_data());
             std::copy(stats.var.begin(), stats.var.end(), var.mutable_data());
             py::array_t<double> records({static_cast<py::ssize_t>(episodes.size()), py::ssize_t{4}});
             auto r = records.mutable_unchecked<2>();
             for (std::size_t k = 0; k < episodes.size(); ++k) {
               r(k, 0) = episodes[k].episode_return;
               r(k, 1) = episodes[k].length;
               r(k, 2) = episodes[k].status;
               r(k, 3) = episodes[k].filtered_steps;
             }
             py::array_t<std::uint64_t> seeds(static_cast<py::ssize_t>(episodes.size()));
             for (std::size_t k = 0; k < episodes.size(); ++k) seeds.mutable_data()[k] = episodes[k].scenario_seed;
             return py::make_tuple(stats.count, records, seeds);
           },
           py::arg("noise"), py::arg("obs_mean"), py::arg("obs_var"), py::arg("obs_count"),
           "Runs one rollout; updates obs_mean/obs_var in place; returns (obs_count, episodes [K, 4]: "
           "return, length, status, steps the safety filter replaced; scenario seeds [K]).")
      .def("buffers", [](py::object self) {
        const RolloutCollector& c = self.cast<const RolloutCollector&>();
        const auto T = static_cast<py::ssize_t>(c.settings().steps);
        const auto N = static_cast<py::ssize_t>(c.nextValues().size());
        const auto D = static_cast<py::ssize_t>(c.observations().size() / static_cast<std::size_t>(T * N));
        py::dict out;
        out["obs"] = view(c.observations(), {T, N, D}, self);
        out["actions"] = view(c.actions(), {T, N, 4}, self);
        out["log_probs"] = view(c.logProbs(), {T, N}, self);
        out["values"] = view(c.values(), {T, N}, self);
        out["rewards"] = view(c.rewards(), {T, N}, self);
        out["dones"] = view(c.dones(), {T, N}, self);
        out["next_values"] = view(c.nextValues(), {N}, self);
        out["teacher_actions"] = view(c.teacherActions(), {T, N, 4}, self);
        out["teacher_mask"] = view(c.teacherMask(), {T, N}, self);
        return out;
      }, "Views (no copies) of the buffers the next collect() overwrites.");
}

}  // namespace

void bindEnv(py::module_& m) {
  bindEnvConfig(m);
  bindBatchEnv(m);
  bindBatchEnvBuffers(m);
  bindGaussianPolicy(m);
  bindRolloutCollector(m);
}
