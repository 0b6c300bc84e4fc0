#pragma once
// The local metric frame of a map: a projected CRS (x east, y north, metres) and the
// geographic CRS it is based on. Conversions go through GDAL/OGR (PROJ), never through a
// hand-written spherical approximation.
#include <array>
#include <cstddef>
#include <memory>
#include <string>

namespace rfppo {

class GeoFrame {
 public:
  /// A transverse Mercator frame (scale 1, no false easting/northing) centred on
  /// (lon0_deg, lat0_deg) over the geographic CRS given as WKT (e.g. the DEM's datum).
  static std::shared_ptr<const GeoFrame> transverseMercator(const std::string& geographic_wkt,
                                                            double lon0_deg, double lat0_deg);
  /// A frame from an existing projected CRS (WKT) whose linear unit is the metre.
  static std::shared_ptr<const GeoFrame> fromProjectedWkt(const std::string& projected_wkt);

  ~GeoFrame();
  GeoFrame(const GeoFrame&) = delete;
  GeoFrame& operator=(const GeoFrame&) = delete;

  /// WKT of the projected (metric) CRS.
  const std::string& projectedWkt() const;
  /// WKT of the geographic CRS that longitudes and latitudes refer to.
  const std::string& geographicWkt() const;

  /// (lon, lat) in degrees -> (x, y) in metres, n points. Throws std::invalid_argument naming
  /// the first non-finite or out-of-range input, std::runtime_error if PROJ fails.
  void toXY(const double* lon_deg, const double* lat_deg, double* x_m, double* y_m,
            std::size_t n) const;
  /// (x, y) in metres -> (lon, lat) in degrees, n points.
  void toLonLat(const double* x_m, const double* y_m, double* lon_deg, double* lat_deg,
                std::size_t n) const;

  /// The largest metric box (xmin, xmax, ymin, ymax) inside the lon/lat box, whose edges
  /// are curves in the projection. Throws std::invalid_argument for an empty or invalid box.
  std::array<double, 4> boxInside(double lon_min_deg, double lon_max_deg, double lat_min_deg,
                                  double lat_max_deg) const;

  struct Impl;

 private:
  explicit GeoFrame(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rfppo
