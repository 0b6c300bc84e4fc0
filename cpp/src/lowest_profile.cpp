#include "rfppo/lowest_profile.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "validate.hpp"

namespace rfppo {

std::vector<double> lowestProfile(const std::vector<double>& ground, const std::vector<double>& distance,
                                  double clearance, const AircraftConfig& aircraft) {
  if (ground.size() != distance.size())
    throw std::invalid_argument("lowest profile: " + std::to_string(ground.size()) + " ground heights but " +
                                std::to_string(distance.size()) + " distances");
  detail::requireFinite(clearance, "lowest profile clearance");
  aircraft.validate();
  const std::size_t n = ground.size();
  for (std::size_t i = 0; i < n; ++i) {
    detail::requireFinite(ground[i], "lowest profile ground height");
    detail::requireFinite(distance[i], "lowest profile distance");
    if (i > 0 && distance[i] < distance[i - 1])
      throw std::invalid_argument("lowest profile: distances must not decrease (index " + std::to_string(i) + ")");
  }
  std::vector<double> z(n);
  for (std::size_t i = 0; i < n; ++i) z[i] = ground[i] + clearance;
  for (std::size_t i = n; i-- > 1;) {  // climbs: reach z[i] from z[i-1]
    const double rise = (distance[i] - distance[i - 1]) * std::tan(aircraft.climbAngleLimit(z[i]));
    z[i - 1] = std::max(z[i - 1], z[i] - rise);
  }
  for (std::size_t i = 1; i < n; ++i) {  // descents: from z[i-1] no steeper than its dive limit
    const double fall = (distance[i] - distance[i - 1]) * std::tan(aircraft.diveAngleLimit(z[i - 1]));
    z[i] = std::max(z[i], z[i - 1] - fall);
  }
  return z;
}

}  // namespace rfppo
