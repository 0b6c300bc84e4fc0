// rfppo-dem-info: load one or more DEM files the way rfppo does (mosaic, void filling,
// projection into a local metric frame) and print a JSON summary. No Python needed.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "rfppo/dem.hpp"
#include "rfppo/errors.hpp"

namespace {

void usage(std::ostream& out) {
  out << "usage: rfppo-dem-info [--resolution M] DEM [DEM ...]\n"
         "Loads the DEM files as rfppo does and prints a JSON summary of the metric terrain.\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> paths;
  rfppo::DemLoadConfig config;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg == "-h" || arg == "--help") {
      usage(std::cout);
      return 0;
    }
    if (arg == "--resolution") {
      if (k + 1 >= argc) {
        std::cerr << "rfppo-dem-info: --resolution needs a value in metres\n";
        return 2;
      }
      try {
        std::size_t used = 0;
        config.resolution_m = std::stod(argv[++k], &used);
        if (used != std::string(argv[k]).size() || !(config.resolution_m > 0)) throw 0;
      } catch (...) {
        std::cerr << "rfppo-dem-info: --resolution must be a positive number, got '" << argv[k]
                  << "'\n";
        return 2;
      }
    } else if (!arg.empty() && arg[0] == '-') {
      std::cerr << "rfppo-dem-info: unknown option '" << arg << "'\n";
      usage(std::cerr);
      return 2;
    } else {
      paths.push_back(arg);
    }
  }
  if (paths.empty()) {
    usage(std::cerr);
    return 2;
  }
  try {
    rfppo::DemLoadReport report;
    const rfppo::Terrain t = rfppo::loadDem(paths, config, &report);
    const auto b = t.bounds();
    std::printf(
        "{\"rows\": %zu, \"cols\": %zu, \"resolution_m\": %.3f, \"width_km\": %.3f, "
        "\"height_km\": %.3f, \"min_height_m\": %.1f, \"max_height_m\": %.1f, "
        "\"mean_height_m\": %.1f, \"void_cells_filled\": %zu, \"reprojected\": %s}\n",
        t.grid().rows, t.grid().cols, t.resolution(), (b.xmax - b.xmin) / 1000.0,
        (b.ymax - b.ymin) / 1000.0, t.minHeight(), t.maxHeight(), t.meanHeight(),
        report.void_cells, report.reprojected ? "true" : "false");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rfppo-dem-info: " << e.what() << "\n";
    return 1;
  }
}
