#include "rfppo/action_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "rfppo/angles.hpp"
#include "validate.hpp"

namespace rfppo {

FieldAction ActionMap::map(const float* a) const {
  double c[4];
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(a[i]))
      throw std::invalid_argument("action component " + std::to_string(i) + " is not finite (" +
                                  detail::str(a[i]) + ")");
    c[i] = std::clamp(static_cast<double>(a[i]), -1.0, 1.0);
  }
  return {beta * std::exp(c[0] * beta_log_span), rho * std::exp(c[1] * rho_log_span),
          sigma * std::exp(c[2] * sigma_log_span), theta + c[3] * theta_span};
}

void ActionMap::unmap(const FieldAction& field, float out[4]) const {
  field.validate();
  const double c[4] = {std::log(field.beta / beta) / beta_log_span, std::log(field.rho / rho) / rho_log_span,
                       std::log(field.sigma / sigma) / sigma_log_span, wrapAngle(field.theta - theta) / theta_span};
  for (int i = 0; i < 4; ++i) out[i] = static_cast<float>(std::clamp(c[i], -1.0, 1.0));
}

void ActionMap::smoothed(const float previous[4], const float* proposed, float out[4]) const {
  for (int i = 0; i < 4; ++i) {
    const double asked = std::isfinite(proposed[i]) ? std::clamp(static_cast<double>(proposed[i]), -1.0, 1.0) : proposed[i];
    out[i] = static_cast<float>(previous[i] + smoothing * (asked - previous[i]));
  }
}

}  // namespace rfppo
