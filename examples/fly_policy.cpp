// The C++ API in one page: load a DEM and a policy file (rfppo-train writes NAME.policy.safetensors
// beside every checkpoint), fly the paper's scenario of a seed in closed loop among its moving
// threats, and print what happened. Build: link rfppo::core (the top-level CMakeLists.txt builds
// this file as rfppo-example-fly). Run: rfppo-example-fly DEM POLICY [SEED]
#include <iostream>
#include <memory>
#include <string>

#include "rfppo/dem.hpp"
#include "rfppo/policy_pilot.hpp"
#include "rfppo/scenario.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: rfppo-example-fly DEM POLICY [SEED]\n";
    return 2;
  }
  try {
    auto terrain = std::make_shared<rfppo::Terrain>(rfppo::loadDem({argv[1]}));
    rfppo::PolicyPilot pilot(rfppo::loadPolicyFile(argv[2]));
    const std::uint64_t seed = argc > 3 ? std::stoull(argv[3]) : 1000000;
    const rfppo::Scenario scenario = rfppo::paperScenario(terrain, seed);

    rfppo::PolicyFlightOptions options;
    options.safety_filter = pilot.policy().env.safety;  // the look-ahead filter, as trained
    const rfppo::Flight flight = rfppo::flyPolicy(scenario, pilot, options);

    const rfppo::FlightMetrics m = rfppo::computeMetrics(flight, scenario);
    std::cout << "seed " << seed << ": " << rfppo::statusName(flight.status) << " after " << m.steps << " steps, "
              << m.path_length_km << " km, max climb " << m.max_climb_deg << " deg, " << 100.0 * m.clearance_in_band_frac
              << " % in the clearance band, decision " << m.decision_ms_median << " ms (median)\n";
    return flight.status == rfppo::FlightStatus::ReachedGoal ? 0 : 3;
  } catch (const std::exception& e) {
    std::cerr << "rfppo-example-fly: error: " << e.what() << "\n";
    return 1;
  }
}
