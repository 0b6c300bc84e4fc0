#pragma once
// Every flight metric once (FlightMetrics, computeMetrics in rfppo/flight.hpp): its key in JSON and
// Python, what kind of value it is, its unit and meaning. The bindings (Flight.metrics()),
// rfppo-plan's JSON summary and rfppo-eval's aggregates read this table, so that none of them can
// lose a metric.
#include <functional>
#include <string>
#include <vector>

#include "rfppo/flight.hpp"

namespace rfppo {

struct FlightMetricField {
  enum class Kind { Flag, Count, Real, RealOrNone };  ///< RealOrNone: not finite -> null / None
  std::string key;
  Kind kind;
  std::string unit;
  std::string doc;
  bool aggregated;  ///< summarised over flights by rfppo-eval (median, mean, p90, ...)
  std::function<double(const FlightMetrics&)> get;
};

/// The metrics in the order every output lists them.
const std::vector<FlightMetricField>& flightMetricTable();

}  // namespace rfppo
