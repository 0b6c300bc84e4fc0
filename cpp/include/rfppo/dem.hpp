#pragma once
// Loading real elevation rasters with GDAL: any GDAL-readable DEM (SRTM .hgt, GeoTIFF,
// netCDF, ...), several tiles mosaicked, voids filled by interpolation, projected into one
// local metric frame. Also writing a terrain back as a GeoTIFF.
#include <optional>
#include <string>
#include <vector>

#include "rfppo/terrain.hpp"

namespace rfppo {

/// A longitude/latitude box in degrees.
struct LonLatBox {
  double lon_min_deg, lon_max_deg, lat_min_deg, lat_max_deg;
};

struct DemLoadConfig {
  /// Keep only this lon/lat box (must lie inside the raster).
  std::optional<LonLatBox> crop;
  /// Grid spacing of the metric grid; 0 = the raster's native spacing (the finer of its two
  /// axes, in metres at the map centre).
  double resolution_m = 0.0;
  /// A raster (or crop) with a larger share of void cells is refused.
  double max_void_fraction = 0.5;
  /// Heights outside [min, max] are treated as voids (SRTM uses -32768 for voids).
  double min_valid_height_m = -12000.0;
  double max_valid_height_m = 9000.0;
  /// Refuse grids with more nodes than this (protects the machine's memory).
  double max_cells = 400e6;
};

/// Facts about a load, for summaries.
struct DemLoadReport {
  std::vector<std::string> sources;
  std::size_t source_cells = 0;  ///< cells read from the sources (mosaic window)
  std::size_t void_cells = 0;    ///< of those, voids filled by interpolation
  bool reprojected = false;      ///< geographic source warped into a transverse Mercator frame
};

/// Loads and mosaics `paths`. Throws FileNotFound for a missing path and
/// std::invalid_argument naming the file and the problem for anything GDAL cannot read, a
/// raster without georeferencing, mixed CRSs, a mostly void raster or a crop off the raster.
Terrain loadDem(const std::vector<std::string>& paths, const DemLoadConfig& config = {},
                DemLoadReport* report = nullptr);

/// Writes the metric grid as a compressed float32 GeoTIFF in the terrain's frame, so that
/// loadDem() reads it back unchanged. Throws std::runtime_error on an I/O failure.
void saveGeoTiff(const Terrain& terrain, const std::string& path);

}  // namespace rfppo
