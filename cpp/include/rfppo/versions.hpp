// The versions of the C++ libraries the core was built against (for reports).
#pragma once

#include <map>
#include <string>

namespace rfppo {

/// {"gdal", "ompl", "eigen"} -> version strings, as compiled in.
std::map<std::string, std::string> libraryVersions();

}  // namespace rfppo
