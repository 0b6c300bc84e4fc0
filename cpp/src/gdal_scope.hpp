#pragma once
// GDAL's process-wide set-up and its error reporting, for the readers that use it (internal):
// the DEMs (dem.cpp) and the route files (route_file.cpp).
#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>

#include <memory>
#include <mutex>
#include <string>

namespace rfppo::detail {

inline void ensureGdalRegistered() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    // Never write .aux.xml side-car files next to the user's DEMs.
    CPLSetConfigOption("GDAL_PAM_ENABLED", "NO");
  });
}

/// Silences GDAL's stderr printing for a scope and keeps the last message for our errors.
class GdalErrorScope {
 public:
  GdalErrorScope() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~GdalErrorScope() { CPLPopErrorHandler(); }
  GdalErrorScope(const GdalErrorScope&) = delete;
  GdalErrorScope& operator=(const GdalErrorScope&) = delete;
  static std::string last() {
    const char* msg = CPLGetLastErrorMsg();
    return (msg && *msg) ? std::string(msg) : std::string();
  }
};

struct DatasetCloser {
  void operator()(GDALDatasetH ds) const {
    if (ds) GDALClose(ds);
  }
};
using Dataset = std::unique_ptr<void, DatasetCloser>;

/// `message`, with GDAL's last error after a colon when it has one.
inline std::string withGdalReason(std::string message) {
  const std::string reason = GdalErrorScope::last();
  if (!reason.empty()) message += ": " + reason;
  return message;
}

}  // namespace rfppo::detail
