#include "rfppo/geo_frame.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace rfppo {

struct GeoFrame::Impl {
  OGRSpatialReference projected;
  OGRSpatialReference geographic;
  std::unique_ptr<OGRCoordinateTransformation> to_xy;
  std::unique_ptr<OGRCoordinateTransformation> to_lonlat;
  std::string projected_wkt;
  std::string geographic_wkt;
  std::mutex mutex;  // OGRCoordinateTransformation is not thread-safe
};

namespace {

std::string exportWkt(const OGRSpatialReference& srs) {
  char* text = nullptr;
  const char* options[] = {"FORMAT=WKT2_2018", nullptr};
  if (srs.exportToWkt(&text, options) != OGRERR_NONE || text == nullptr) {
    CPLFree(text);
    throw std::runtime_error("cannot export a coordinate reference system as WKT");
  }
  std::string wkt(text);
  CPLFree(text);
  return wkt;
}

std::unique_ptr<GeoFrame::Impl> makeImpl(OGRSpatialReference projected) {
  auto impl = std::make_unique<GeoFrame::Impl>();
  impl->projected = std::move(projected);
  impl->projected.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (!impl->projected.IsProjected())
    throw std::invalid_argument("a map frame needs a projected coordinate reference system");
  if (std::abs(impl->projected.GetLinearUnits() - 1.0) > 1e-12)
    throw std::invalid_argument("the map frame's linear unit must be the metre, got " +
                                std::to_string(impl->projected.GetLinearUnits()) + " m");
  OGRSpatialReference* geographic = impl->projected.CloneGeogCS();
  if (geographic == nullptr)
    throw std::invalid_argument("the projected CRS has no geographic base CRS");
  impl->geographic = *geographic;
  OGRSpatialReference::DestroySpatialReference(geographic);
  impl->geographic.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  impl->to_xy.reset(OGRCreateCoordinateTransformation(&impl->geographic, &impl->projected));
  impl->to_lonlat.reset(OGRCreateCoordinateTransformation(&impl->projected, &impl->geographic));
  if (!impl->to_xy || !impl->to_lonlat)
    throw std::runtime_error("PROJ cannot build the transformation of the map frame");
  impl->projected_wkt = exportWkt(impl->projected);
  impl->geographic_wkt = exportWkt(impl->geographic);
  return impl;
}

void transform(OGRCoordinateTransformation& ct, std::mutex& mutex, const double* a,
               const double* b, double* out_a, double* out_b, std::size_t n,
               const char* what) {
  std::copy_n(a, n, out_a);
  std::copy_n(b, n, out_b);
  if (n == 0) return;
  std::vector<int> ok(n, 0);
  {
    std::lock_guard<std::mutex> lock(mutex);
    ct.Transform(static_cast<int>(n), out_a, out_b, nullptr, ok.data());
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!ok[k] || !std::isfinite(out_a[k]) || !std::isfinite(out_b[k])) {
      std::ostringstream msg;
      msg.precision(12);
      msg << "cannot convert " << what << " " << k << " (" << a[k] << ", " << b[k] << ")";
      throw std::invalid_argument(msg.str());
    }
  }
}

}  // namespace

GeoFrame::GeoFrame(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GeoFrame::~GeoFrame() = default;

std::shared_ptr<const GeoFrame> GeoFrame::transverseMercator(const std::string& geographic_wkt,
                                                             double lon0_deg, double lat0_deg) {
  if (!std::isfinite(lon0_deg) || !std::isfinite(lat0_deg) || std::abs(lat0_deg) > 90.0 ||
      std::abs(lon0_deg) > 360.0)
    throw std::invalid_argument("transverse Mercator centre (" + std::to_string(lon0_deg) +
                                ", " + std::to_string(lat0_deg) + ") is not a lon/lat in degrees");
  OGRSpatialReference base;
  CPLPushErrorHandler(CPLQuietErrorHandler);  // our exception reports it; GDAL stays silent
  const OGRErr parsed = base.importFromWkt(geographic_wkt.c_str());
  CPLPopErrorHandler();
  if (parsed != OGRERR_NONE)
    throw std::invalid_argument("cannot parse the geographic CRS WKT");
  OGRSpatialReference projected;
  if (projected.CopyGeogCSFrom(&base) != OGRERR_NONE)
    throw std::invalid_argument("the CRS has no geographic part to base a frame on");
  projected.SetProjCS("rfppo local transverse Mercator");
  projected.SetTM(lat0_deg, lon0_deg, 1.0, 0.0, 0.0);
  projected.SetLinearUnits(SRS_UL_METER, 1.0);
  return std::shared_ptr<const GeoFrame>(new GeoFrame(makeImpl(std::move(projected))));
}

std::shared_ptr<const GeoFrame> GeoFrame::fromProjectedWkt(const std::string& projected_wkt) {
  OGRSpatialReference projected;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const OGRErr parsed = projected.importFromWkt(projected_wkt.c_str());
  CPLPopErrorHandler();
  if (parsed != OGRERR_NONE) throw std::invalid_argument("cannot parse the projected CRS WKT");
  return std::shared_ptr<const GeoFrame>(new GeoFrame(makeImpl(std::move(projected))));
}

const std::string& GeoFrame::projectedWkt() const { return impl_->projected_wkt; }
const std::string& GeoFrame::geographicWkt() const { return impl_->geographic_wkt; }

void GeoFrame::toXY(const double* lon, const double* lat, double* x, double* y,
                    std::size_t n) const {
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(lon[k]) || !std::isfinite(lat[k]) || std::abs(lat[k]) > 90.0 ||
        std::abs(lon[k]) > 360.0) {
      std::ostringstream msg;
      msg.precision(12);
      msg << "lon/lat " << k << " (" << lon[k] << ", " << lat[k]
          << ") is not a finite longitude/latitude in degrees";
      throw std::invalid_argument(msg.str());
    }
  }
  transform(*impl_->to_xy, impl_->mutex, lon, lat, x, y, n, "lon/lat");
}

void GeoFrame::toLonLat(const double* x, const double* y, double* lon, double* lat,
                        std::size_t n) const {
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(x[k]) || !std::isfinite(y[k])) {
      std::ostringstream msg;
      msg.precision(12);
      msg << "point " << k << " (" << x[k] << ", " << y[k] << ") has a non-finite coordinate";
      throw std::invalid_argument(msg.str());
    }
  }
  transform(*impl_->to_lonlat, impl_->mutex, x, y, lon, lat, n, "point");
}

std::array<double, 4> GeoFrame::boxInside(double lon_min, double lon_max, double lat_min,
                                          double lat_max) const {
  if (!(lon_min < lon_max) || !(lat_min < lat_max)) {
    std::ostringstream msg;
    msg.precision(12);
    msg << "lon/lat box (lon " << lon_min << " .. " << lon_max << ", lat " << lat_min << " .. "
        << lat_max << ") needs lon_min < lon_max and lat_min < lat_max";
    throw std::invalid_argument(msg.str());
  }
  constexpr std::size_t kPerEdge = 65;
  std::vector<double> lon(4 * kPerEdge), lat(4 * kPerEdge), x(4 * kPerEdge), y(4 * kPerEdge);
  for (std::size_t k = 0; k < kPerEdge; ++k) {
    const double t = static_cast<double>(k) / (kPerEdge - 1);
    const double along_lat = lat_min + t * (lat_max - lat_min);
    const double along_lon = lon_min + t * (lon_max - lon_min);
    lon[k] = lon_min, lat[k] = along_lat;                             // west edge
    lon[kPerEdge + k] = lon_max, lat[kPerEdge + k] = along_lat;       // east edge
    lon[2 * kPerEdge + k] = along_lon, lat[2 * kPerEdge + k] = lat_min;  // south edge
    lon[3 * kPerEdge + k] = along_lon, lat[3 * kPerEdge + k] = lat_max;  // north edge
  }
  toXY(lon.data(), lat.data(), x.data(), y.data(), lon.size());
  std::array<double, 4> box{-INFINITY, INFINITY, -INFINITY, INFINITY};
  for (std::size_t k = 0; k < kPerEdge; ++k) {
    box[0] = std::max(box[0], x[k]);
    box[1] = std::min(box[1], x[kPerEdge + k]);
    box[2] = std::max(box[2], y[2 * kPerEdge + k]);
    box[3] = std::min(box[3], y[3 * kPerEdge + k]);
  }
  return box;
}

}  // namespace rfppo
