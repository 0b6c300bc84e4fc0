#include "rfppo/versions.hpp"

#include <gdal_version.h>
#include <ompl/config.h>

#include <Eigen/Core>

namespace rfppo {

std::map<std::string, std::string> libraryVersions() {
  auto dotted = [](int a, int b, int c) {
    return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
  };
  return {{"gdal", GDAL_RELEASE_NAME},
          {"ompl", dotted(OMPL_MAJOR_VERSION, OMPL_MINOR_VERSION, OMPL_PATCH_VERSION)},
          {"eigen", dotted(EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)}};
}

}  // namespace rfppo
