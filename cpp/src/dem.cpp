#include "rfppo/dem.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>
#include <gdal_alg.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "gdal_scope.hpp"
#include "rfppo/errors.hpp"

namespace rfppo {
namespace {

/// Refuses, before allocating, work that needs more than half of the machine's physical memory.
void requireFitsInMemory(double bytes, const std::string& what) {
  const long pages = sysconf(_SC_PHYS_PAGES), page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return;  // unknown: rely on max_cells
  const double budget = 0.5 * static_cast<double>(pages) * static_cast<double>(page_size);
  if (bytes > budget)
    throw std::invalid_argument(what + " needs about " + std::to_string(static_cast<long long>(bytes / 1048576.0)) +
                                " MiB, more than half of this machine's memory (" +
                                std::to_string(static_cast<long long>(2.0 * budget / 1048576.0)) +
                                " MiB); crop it or choose a coarser resolution");
}


using detail::Dataset;
using detail::ensureGdalRegistered;
using detail::GdalErrorScope;
using detail::withGdalReason;

std::string percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f %%", 100.0 * fraction);
  return text;
}

/// True for a netCDF raster whose axes are CF longitude/latitude coordinate variables.
bool hasCfLonLatAxes(GDALDatasetH ds) {
  GDALDriverH driver = GDALGetDatasetDriver(ds);
  if (!driver || std::string(GDALGetDriverShortName(driver)) != "netCDF") return false;
  auto item = [&](const char* key) {
    const char* value = GDALGetMetadataItem(ds, key, nullptr);
    return value ? std::string(value) : std::string();
  };
  auto axis = [&](const char* name, const char* unit, const char* standard_name) {
    const std::string prefix(name);
    return item((prefix + "#units").c_str()).rfind(unit, 0) == 0 ||
           item((prefix + "#standard_name").c_str()) == standard_name;
  };
  return (axis("lat", "degrees_north", "latitude") || axis("latitude", "degrees_north", "latitude")) &&
         (axis("lon", "degrees_east", "longitude") || axis("longitude", "degrees_east", "longitude"));
}

/// One opened source raster with its georeferencing checked.
struct Source {
  std::string path;
  Dataset dataset;
  std::array<double, 6> geotransform{};
  OGRSpatialReference srs;
};

Source openSource(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileNotFound(path);
  if (fs::is_directory(path, ec))
    throw std::invalid_argument("'" + path + "' is a directory, not an elevation raster");
  Source source;
  source.path = path;
  source.dataset.reset(GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr,
                                  nullptr, nullptr));
  if (!source.dataset)
    throw std::invalid_argument(withGdalReason(
        "cannot read '" + path + "' as an elevation raster (not a format GDAL recognises, "
        "or a truncated file)"));
  GDALDatasetH ds = source.dataset.get();
  if (GDALGetRasterCount(ds) < 1) {
    std::string hint;
    char** subdatasets = GDALGetMetadata(ds, "SUBDATASETS");
    if (subdatasets && subdatasets[0]) {
      const std::string first = subdatasets[0];
      hint = "; it holds sub-datasets, pass one of them, e.g. '" +
             first.substr(first.find('=') + 1) + "'";
    }
    throw std::invalid_argument("'" + path + "' has no raster band" + hint);
  }
  if (GDALGetGeoTransform(ds, source.geotransform.data()) != CE_None)
    throw std::invalid_argument("'" + path + "' has no georeferencing (no geotransform)");
  const auto& gt = source.geotransform;
  if (gt[2] != 0.0 || gt[4] != 0.0)
    throw std::invalid_argument("'" + path + "' is a rotated raster, which is not supported");
  if (!(gt[1] > 0) || gt[5] == 0.0 || !std::isfinite(gt[0]) || !std::isfinite(gt[3]))
    throw std::invalid_argument("'" + path + "' has an invalid geotransform");
  OGRSpatialReferenceH srs = GDALGetSpatialRef(ds);
  if (srs != nullptr && !OGRSpatialReference::FromHandle(srs)->IsEmpty()) {
    source.srs = *OGRSpatialReference::FromHandle(srs);
  } else if (hasCfLonLatAxes(ds)) {
    // CF convention: latitude/longitude axes in degrees_north/degrees_east without a
    // grid_mapping are geographic coordinates (GEBCO grids are written this way), WGS 84.
    source.srs.importFromEPSG(4326);
  } else {
    throw std::invalid_argument("'" + path +
                                "' has no georeferencing (no coordinate reference system)");
  }
  source.srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (!source.srs.IsGeographic() && !source.srs.IsProjected())
    throw std::invalid_argument("'" + path +
                                "' is neither in geographic nor in projected coordinates");
  return source;
}

/// Transforms points in place between two CRSs; throws naming the context on failure.
void transformPoints(const OGRSpatialReference& from, const OGRSpatialReference& to,
                     std::vector<double>& xs, std::vector<double>& ys, const std::string& what) {
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&from, &to));
  if (!ct) throw std::runtime_error(withGdalReason("PROJ cannot transform " + what));
  std::vector<int> ok(xs.size(), 0);
  ct->Transform(static_cast<int>(xs.size()), xs.data(), ys.data(), nullptr, ok.data());
  for (std::size_t k = 0; k < xs.size(); ++k)
    if (!ok[k] || !std::isfinite(xs[k]) || !std::isfinite(ys[k]))
      throw std::invalid_argument("cannot transform " + what + " between coordinate systems");
}

/// Points along the four edges of a box (counter-clockwise), `per_edge` per edge.
struct EdgePoints {
  std::vector<double> xs, ys;
  std::size_t per_edge;
};
EdgePoints sampleBoxEdges(double xmin, double xmax, double ymin, double ymax,
                          std::size_t per_edge = 64) {
  EdgePoints e{{}, {}, per_edge};
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  for (int edge = 0; edge < 4; ++edge)
    for (std::size_t k = 0; k < per_edge; ++k) {
      const double t = static_cast<double>(k) / static_cast<double>(per_edge - 1);
      switch (edge) {
        case 0: e.xs.push_back(xmin); e.ys.push_back(lerp(ymin, ymax, t)); break;  // west
        case 1: e.xs.push_back(xmax); e.ys.push_back(lerp(ymin, ymax, t)); break;  // east
        case 2: e.xs.push_back(lerp(xmin, xmax, t)); e.ys.push_back(ymin); break;  // south
        default: e.xs.push_back(lerp(xmin, xmax, t)); e.ys.push_back(ymax); break;  // north
      }
    }
  return e;
}

/// Largest axis-aligned box inside a transformed box, from its transformed edge samples.
Bounds inscribedBox(const EdgePoints& e) {
  const std::size_t n = e.per_edge;
  Bounds b{-INFINITY, INFINITY, -INFINITY, INFINITY};
  for (std::size_t k = 0; k < n; ++k) {
    b.xmin = std::max(b.xmin, e.xs[k]);
    b.xmax = std::min(b.xmax, e.xs[n + k]);
    b.ymin = std::max(b.ymin, e.ys[2 * n + k]);
    b.ymax = std::min(b.ymax, e.ys[3 * n + k]);
  }
  return b;
}

struct PixelWindow {
  int x0, y0, width, height;
  std::size_t cells() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

/// The sources mosaicked into one virtual raster (shared edge rows of SRTM tiles coincide).
struct Mosaic {
  std::vector<Source> sources;  ///< kept open: the virtual raster reads them
  Dataset dataset;
  std::array<double, 6> gt{};
  int width = 0, height = 0;
  std::string label;                 ///< for messages
  OGRSpatialReference lonlat_srs;    ///< the sources' geographic base CRS, lon/lat order
  double cx_min = 0, cx_max = 0, cy_min = 0, cy_max = 0;  ///< extent of cell centres (source CRS)
  const OGRSpatialReference& srs() const { return sources[0].srs; }
  double pixelX(double col) const { return gt[0] + (col + 0.5) * gt[1]; }
  double pixelY(double row) const { return gt[3] + (row + 0.5) * gt[5]; }
};

// ---- open every source, all in one CRS, and mosaic them
Mosaic openMosaic(const std::vector<std::string>& paths) {
  Mosaic m;
  for (const auto& path : paths) m.sources.push_back(openSource(path));
  for (std::size_t k = 1; k < m.sources.size(); ++k)
    if (!m.sources[k].srs.IsSame(&m.sources[0].srs))
      throw std::invalid_argument("'" + m.sources[k].path + "' is in another coordinate system than '" +
                                  m.sources[0].path + "'; mosaicked tiles must share one");
  std::vector<GDALDatasetH> handles;
  for (auto& s : m.sources) handles.push_back(s.dataset.get());
  std::vector<std::string> vrt_args = {"-resolution", "highest"};
  std::vector<char*> vrt_argv;
  for (auto& a : vrt_args) vrt_argv.push_back(a.data());
  vrt_argv.push_back(nullptr);
  std::unique_ptr<GDALBuildVRTOptions, decltype(&GDALBuildVRTOptionsFree)> vrt_options(
      GDALBuildVRTOptionsNew(vrt_argv.data(), nullptr), GDALBuildVRTOptionsFree);
  int usage_error = 0;
  m.dataset = Dataset(GDALBuildVRT("", static_cast<int>(handles.size()), handles.data(), nullptr, vrt_options.get(),
                                   &usage_error));
  if (!m.dataset) throw std::invalid_argument(withGdalReason("cannot mosaic the given rasters"));
  GDALGetGeoTransform(m.dataset.get(), m.gt.data());
  m.width = GDALGetRasterXSize(m.dataset.get());
  m.height = GDALGetRasterYSize(m.dataset.get());
  m.label = m.sources.size() == 1 ? "'" + m.sources[0].path + "'" : std::to_string(m.sources.size()) + " mosaicked rasters";
  m.cx_min = m.pixelX(0), m.cx_max = m.pixelX(m.width - 1);
  m.cy_min = std::min(m.pixelY(0), m.pixelY(m.height - 1));
  m.cy_max = std::max(m.pixelY(0), m.pixelY(m.height - 1));
  OGRSpatialReference* g = m.srs().CloneGeogCS();
  if (!g) throw std::invalid_argument(m.label + " has no geographic base CRS");
  m.lonlat_srs = *g;
  OGRSpatialReference::DestroySpatialReference(g);
  m.lonlat_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return m;
}

// ---- the region to keep, as edge samples in source coordinates and in lon/lat
void regionEdges(const Mosaic& m, const DemLoadConfig& config, EdgePoints& region_src, EdgePoints& region_lonlat) {
  if (!config.crop) {
    region_src = sampleBoxEdges(m.cx_min, m.cx_max, m.cy_min, m.cy_max);
    region_lonlat = region_src;
    transformPoints(m.srs(), m.lonlat_srs, region_lonlat.xs, region_lonlat.ys, "the raster extent");
    return;
  }
  const LonLatBox& c = *config.crop;
  const bool finite = std::isfinite(c.lon_min_deg) && std::isfinite(c.lon_max_deg) && std::isfinite(c.lat_min_deg) &&
                      std::isfinite(c.lat_max_deg);
  if (!finite || !(c.lon_min_deg < c.lon_max_deg) || !(c.lat_min_deg < c.lat_max_deg) || std::abs(c.lat_min_deg) > 90 ||
      std::abs(c.lat_max_deg) > 90) {
    std::ostringstream msg;
    msg << "crop box (lon " << c.lon_min_deg << " .. " << c.lon_max_deg << ", lat " << c.lat_min_deg << " .. "
        << c.lat_max_deg << ") must be finite degrees with lon_min < lon_max and lat_min < lat_max";
    throw std::invalid_argument(msg.str());
  }
  region_lonlat = sampleBoxEdges(c.lon_min_deg, c.lon_max_deg, c.lat_min_deg, c.lat_max_deg);
  region_src = region_lonlat;
  transformPoints(m.lonlat_srs, m.srs(), region_src.xs, region_src.ys, "the crop box");
  const double tol_x = 1e-6 * std::abs(m.gt[1]), tol_y = 1e-6 * std::abs(m.gt[5]);
  for (std::size_t k = 0; k < region_src.xs.size(); ++k) {
    if (region_src.xs[k] < m.cx_min - tol_x || region_src.xs[k] > m.cx_max + tol_x ||
        region_src.ys[k] < m.cy_min - tol_y || region_src.ys[k] > m.cy_max + tol_y) {
      std::ostringstream msg;
      msg.precision(10);
      msg << "crop box (lon " << c.lon_min_deg << " .. " << c.lon_max_deg << ", lat " << c.lat_min_deg << " .. "
          << c.lat_max_deg << ") is not inside " << m.label << " (x " << m.cx_min << " .. " << m.cx_max << ", y "
          << m.cy_min << " .. " << m.cy_max << " in its own coordinates)";
      throw std::invalid_argument(msg.str());
    }
  }
}

// ---- pixel window of the region (plus a margin for interpolation), within the size limits
PixelWindow pixelWindow(const Mosaic& m, const EdgePoints& region_src, const DemLoadConfig& config) {
  const auto& gt = m.gt;
  const auto [xmin_it, xmax_it] = std::minmax_element(region_src.xs.begin(), region_src.xs.end());
  const auto [ymin_it, ymax_it] = std::minmax_element(region_src.ys.begin(), region_src.ys.end());
  const double c0 = (*xmin_it - gt[0]) / gt[1] - 0.5, c1 = (*xmax_it - gt[0]) / gt[1] - 0.5;
  double r0 = (*ymax_it - gt[3]) / gt[5] - 0.5, r1 = (*ymin_it - gt[3]) / gt[5] - 0.5;
  if (r0 > r1) std::swap(r0, r1);
  const int margin = 2;
  const int x0 = std::max(0, static_cast<int>(std::floor(c0)) - margin);
  const int y0 = std::max(0, static_cast<int>(std::floor(r0)) - margin);
  const int x1 = std::min(m.width - 1, static_cast<int>(std::ceil(c1)) + margin);
  const int y1 = std::min(m.height - 1, static_cast<int>(std::ceil(r1)) + margin);
  const PixelWindow win{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  if (win.width < 2 || win.height < 2)
    throw std::invalid_argument("the region of " + m.label + " covers fewer than 2 x 2 cells");
  const double window_cells = static_cast<double>(win.width) * static_cast<double>(win.height);
  // float heights + byte mask + the filled copy, before any grid is built
  requireFitsInMemory(window_cells * 9.0, m.label + " region (" + std::to_string(win.width) + " x " +
                                              std::to_string(win.height) + " cells)");
  if (window_cells > config.max_cells)
    throw std::invalid_argument(m.label + " region has " + std::to_string(win.width) + " x " +
                                std::to_string(win.height) + " cells, more than the limit of " +
                                std::to_string(static_cast<long long>(config.max_cells)) +
                                "; crop it or raise max_cells");
  return win;
}

constexpr float kVoid = -1.0e30f;

// ---- read heights and the validity mask; returns the number of voids (marked kVoid)
std::size_t readHeights(const Mosaic& m, const PixelWindow& win, const DemLoadConfig& config, std::vector<float>& data) {
  GDALRasterBandH band = GDALGetRasterBand(m.dataset.get(), 1);
  const std::size_t n_cells = win.cells();
  data.assign(n_cells, 0.0f);
  std::vector<unsigned char> mask(n_cells, 255);
  if (GDALRasterIO(band, GF_Read, win.x0, win.y0, win.width, win.height, data.data(), win.width, win.height,
                   GDT_Float32, 0, 0) != CE_None)
    throw std::invalid_argument(withGdalReason("cannot read the heights of " + m.label));
  if (!(GDALGetMaskFlags(band) & GMF_ALL_VALID)) {
    GDALRasterBandH mask_band = GDALGetMaskBand(band);
    if (GDALRasterIO(mask_band, GF_Read, win.x0, win.y0, win.width, win.height, mask.data(), win.width, win.height,
                     GDT_Byte, 0, 0) != CE_None)
      throw std::invalid_argument(withGdalReason("cannot read the void mask of " + m.label));
  }
  std::size_t voids = 0;
  for (std::size_t k = 0; k < n_cells; ++k) {
    const float h = data[k];
    if (mask[k] == 0 || !std::isfinite(h) || h < config.min_valid_height_m || h > config.max_valid_height_m) {
      data[k] = kVoid;
      ++voids;
    }
  }
  const double void_fraction = static_cast<double>(voids) / static_cast<double>(n_cells);
  if (voids == n_cells || void_fraction > config.max_void_fraction)
    throw std::invalid_argument(m.label + " is " + percent(void_fraction) + " void (limit " +
                                percent(config.max_void_fraction) +
                                "); it holds too little elevation data to fill by interpolation");
  return voids;
}

// ---- the window as an in-memory raster; voids filled by inverse-distance interpolation
Dataset filledWindow(const Mosaic& m, const PixelWindow& win, std::vector<float>& data, std::size_t voids) {
  GDALDriverH mem_driver = GDALGetDriverByName("MEM");
  if (!mem_driver) throw std::runtime_error("GDAL has no MEM driver");
  Dataset window(GDALCreate(mem_driver, "", win.width, win.height, 1, GDT_Float32, nullptr));
  if (!window) throw std::runtime_error(withGdalReason("cannot create an in-memory raster"));
  std::array<double, 6> win_gt = m.gt;
  win_gt[0] = m.gt[0] + win.x0 * m.gt[1];
  win_gt[3] = m.gt[3] + win.y0 * m.gt[5];
  GDALSetGeoTransform(window.get(), win_gt.data());
  GDALSetSpatialRef(window.get(), OGRSpatialReference::ToHandle(const_cast<OGRSpatialReference*>(&m.srs())));
  GDALRasterBandH win_band = GDALGetRasterBand(window.get(), 1);
  GDALSetRasterNoDataValue(win_band, kVoid);
  if (GDALRasterIO(win_band, GF_Write, 0, 0, win.width, win.height, data.data(), win.width, win.height, GDT_Float32, 0,
                   0) != CE_None)
    throw std::runtime_error(withGdalReason("cannot write the in-memory raster"));
  if (voids == 0) return window;
  const double search = static_cast<double>(std::max(win.width, win.height));
  if (GDALFillNodata(win_band, nullptr, search, 0, 0, nullptr, nullptr, nullptr) != CE_None)
    throw std::runtime_error(withGdalReason("cannot fill the voids of " + m.label));
  if (GDALRasterIO(win_band, GF_Read, 0, 0, win.width, win.height, data.data(), win.width, win.height, GDT_Float32, 0,
                   0) != CE_None)
    throw std::runtime_error(withGdalReason("cannot read the filled raster"));
  std::size_t left = 0;
  for (float h : data) left += (h == kVoid || !std::isfinite(h));
  if (left > 0)
    throw std::invalid_argument(m.label + ": " + std::to_string(left) + " void cells could not be filled by interpolation");
  return window;
}

/// A geographic region the local transverse Mercator frame can hold: within kMaxFrameLatitude_deg
/// of the equator (towards a pole a lon/lat tile becomes a wedge: its grid degenerated silently)
/// and narrower than kMaxFrameLongitudeSpan_deg (tiles on both sides of the antimeridian mosaic
/// into one 360-degree-wide raster).
constexpr double kMaxFrameLatitude_deg = 85.0, kMaxFrameLongitudeSpan_deg = 40.0;

void requireLocalRegion(const std::string& label, double lon_lo, double lon_hi, double lat_lo, double lat_hi) {
  std::ostringstream msg;
  msg.precision(6);
  if (lon_lo <= -179.99 && lon_hi >= 179.99) {
    msg << "the region of " << label << " spans longitudes " << lon_lo << " .. " << lon_hi << ": tiles on both sides of the antimeridian "
        << "(180 degrees) cannot be joined in one raster; load one side, or shift the western tiles by +360 degrees "
        << "(gdal_translate -a_ullr) or reproject them to a projected CRS in metres";
    throw std::invalid_argument(msg.str());
  }
  if (lon_hi - lon_lo > kMaxFrameLongitudeSpan_deg) {
    msg << "the region of " << label << " spans " << lon_hi - lon_lo << " degrees of longitude, more than the " << kMaxFrameLongitudeSpan_deg
        << " one local frame holds; crop it (crop box) or load a smaller region";
    throw std::invalid_argument(msg.str());
  }
  if (std::max(std::abs(lat_lo), std::abs(lat_hi)) > kMaxFrameLatitude_deg) {
    msg << label << " reaches latitude " << (std::abs(lat_lo) > std::abs(lat_hi) ? lat_lo : lat_hi)
        << ", beyond the +-" << kMaxFrameLatitude_deg << " degrees a longitude/latitude raster is read at (near a "
        << "pole its cells shrink to wedges); reproject it to a polar stereographic CRS in metres (e.g. EPSG:3413 or "
        << "EPSG:3031, gdalwarp -t_srs) and load that";
    throw std::invalid_argument(msg.str());
  }
}

// ---- the metric frame: the source's own projected CRS, or a transverse Mercator centred on
// the region for geographic sources
std::shared_ptr<const GeoFrame> metricFrame(const Mosaic& m, const EdgePoints& region_lonlat) {
  const OGRSpatialReference& source_srs = m.srs();
  if (source_srs.IsGeographic()) {
    const auto [lon_lo, lon_hi] = std::minmax_element(region_lonlat.xs.begin(), region_lonlat.xs.end());
    const auto [lat_lo, lat_hi] = std::minmax_element(region_lonlat.ys.begin(), region_lonlat.ys.end());
    char* wkt = nullptr;
    m.lonlat_srs.exportToWkt(&wkt);
    const std::string geographic_wkt = wkt ? wkt : "";
    CPLFree(wkt);
    return GeoFrame::transverseMercator(geographic_wkt, 0.5 * (*lon_lo + *lon_hi), 0.5 * (*lat_lo + *lat_hi));
  }
  if (std::abs(source_srs.GetLinearUnits() - 1.0) > 1e-12)
    throw std::invalid_argument(m.label + " is projected in units of " + std::to_string(source_srs.GetLinearUnits()) +
                                " m; rfppo needs metres");
  char* wkt = nullptr;
  const char* options[] = {"FORMAT=WKT2_2018", nullptr};
  source_srs.exportToWkt(&wkt, options);
  const std::string projected_wkt = wkt ? wkt : "";
  CPLFree(wkt);
  return GeoFrame::fromProjectedWkt(projected_wkt);
}

/// Native spacing in metres at the window's centre, in the frame.
double nativeResolution(const Mosaic& m, const PixelWindow& win, const OGRSpatialReference& frame_srs) {
  const double mc = win.x0 + 0.5 * win.width, mr = win.y0 + 0.5 * win.height;
  std::vector<double> xs = {m.pixelX(mc), m.pixelX(mc + 1), m.pixelX(mc)};
  std::vector<double> ys = {m.pixelY(mr), m.pixelY(mr), m.pixelY(mr + 1)};
  transformPoints(m.srs(), frame_srs, xs, ys, "the raster centre");
  return std::min(std::hypot(xs[1] - xs[0], ys[1] - ys[0]), std::hypot(xs[2] - xs[0], ys[2] - ys[0]));
}

// ---- the filled window warped into the frame, on the largest node grid inside the region
std::vector<float> warpToGrid(const Mosaic& m, Dataset& window, const EdgePoints& region_src, const GeoFrame& frame,
                              const OGRSpatialReference& frame_srs, double resolution, double native_res,
                              const DemLoadConfig& config, GridSpec& grid) {
  EdgePoints region_frame = region_src;
  transformPoints(m.srs(), frame_srs, region_frame.xs, region_frame.ys, "the region");
  const Bounds box = inscribedBox(region_frame);
  if (!(box.xmax - box.xmin >= resolution) || !(box.ymax - box.ymin >= resolution))
    throw std::invalid_argument("the region of " + m.label + " is smaller than one grid cell of " +
                                std::to_string(resolution) + " m");
  grid.cols = static_cast<std::size_t>(std::floor((box.xmax - box.xmin) / resolution)) + 1;
  grid.rows = static_cast<std::size_t>(std::floor((box.ymax - box.ymin) / resolution)) + 1;
  requireFitsInMemory(static_cast<double>(grid.cols) * static_cast<double>(grid.rows) * 12.0,
                      "a " + std::to_string(resolution) + " m grid over " + m.label);
  if (static_cast<double>(grid.cols) * static_cast<double>(grid.rows) > config.max_cells)
    throw std::invalid_argument("a " + std::to_string(resolution) + " m grid over " + m.label + " has " +
                                std::to_string(grid.cols) + " x " + std::to_string(grid.rows) +
                                " nodes, more than the limit of " +
                                std::to_string(static_cast<long long>(config.max_cells)));
  // Centre the node grid in the box.
  grid.x0_m = box.xmin + 0.5 * ((box.xmax - box.xmin) - (grid.cols - 1) * resolution);
  grid.y0_m = box.ymin + 0.5 * ((box.ymax - box.ymin) - (grid.rows - 1) * resolution);
  const double half = 0.5 * resolution;
  const double te[4] = {grid.x0_m - half, grid.y0_m - half, grid.x0_m + (grid.cols - 1) * resolution + half,
                        grid.y0_m + (grid.rows - 1) * resolution + half};
  const bool coarser = resolution > 1.5 * native_res;
  std::vector<std::string> args = {"-of", "MEM", "-t_srs", frame.projectedWkt(), "-te"};
  for (double v : te) {
    char text[64];
    std::snprintf(text, sizeof text, "%.17g", v);
    args.emplace_back(text);
  }
  args.insert(args.end(), {"-ts", std::to_string(grid.cols), std::to_string(grid.rows), "-r",
                           coarser ? "average" : "bilinear", "-ot", "Float32", "-dstnodata", "nan", "-et", "0"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::unique_ptr<GDALWarpAppOptions, decltype(&GDALWarpAppOptionsFree)> warp_options(
      GDALWarpAppOptionsNew(argv.data(), nullptr), GDALWarpAppOptionsFree);
  if (!warp_options) throw std::runtime_error(withGdalReason("invalid warp options"));
  GDALDatasetH src_handle = window.get();
  int usage_error = 0;
  Dataset warped(GDALWarp("", nullptr, 1, &src_handle, warp_options.get(), &usage_error));
  if (!warped) throw std::runtime_error(withGdalReason("cannot project " + m.label));
  std::vector<float> north_up(grid.rows * grid.cols);
  if (GDALRasterIO(GDALGetRasterBand(warped.get(), 1), GF_Read, 0, 0, static_cast<int>(grid.cols),
                   static_cast<int>(grid.rows), north_up.data(), static_cast<int>(grid.cols),
                   static_cast<int>(grid.rows), GDT_Float32, 0, 0) != CE_None)
    throw std::runtime_error(withGdalReason("cannot read the projected grid"));
  std::vector<float> heights(north_up.size());
  std::size_t uncovered = 0;
  for (std::size_t r = 0; r < grid.rows; ++r)
    for (std::size_t c = 0; c < grid.cols; ++c) {
      const float h = north_up[(grid.rows - 1 - r) * grid.cols + c];
      uncovered += !std::isfinite(h);
      heights[r * grid.cols + c] = h;
    }
  if (uncovered > 0)
    throw std::runtime_error("projecting " + m.label + " left " + std::to_string(uncovered) +
                             " grid nodes without data");
  return heights;
}

}  // namespace

Terrain loadDem(const std::vector<std::string>& paths, const DemLoadConfig& config, DemLoadReport* report) {
  ensureGdalRegistered();
  GdalErrorScope errors;
  if (paths.empty()) throw std::invalid_argument("no elevation raster given");
  if (!(config.max_void_fraction >= 0.0 && config.max_void_fraction <= 1.0))
    throw std::invalid_argument("max_void_fraction must lie in [0, 1], got " + std::to_string(config.max_void_fraction));
  if (!(config.resolution_m >= 0.0) || !std::isfinite(config.resolution_m))
    throw std::invalid_argument("resolution must be a positive number of metres, got " +
                                std::to_string(config.resolution_m));
  Mosaic mosaic = openMosaic(paths);
  EdgePoints region_src, region_lonlat;
  regionEdges(mosaic, config, region_src, region_lonlat);
  if (mosaic.srs().IsGeographic()) {
    const auto [lon_lo, lon_hi] = std::minmax_element(region_lonlat.xs.begin(), region_lonlat.xs.end());
    const auto [lat_lo, lat_hi] = std::minmax_element(region_lonlat.ys.begin(), region_lonlat.ys.end());
    requireLocalRegion(mosaic.label, *lon_lo, *lon_hi, *lat_lo, *lat_hi);
  }
  const PixelWindow win = pixelWindow(mosaic, region_src, config);
  std::vector<float> data;
  const std::size_t voids = readHeights(mosaic, win, config, data);
  Dataset window = filledWindow(mosaic, win, data, voids);

  const std::shared_ptr<const GeoFrame> frame = metricFrame(mosaic, region_lonlat);
  OGRSpatialReference frame_srs;
  frame_srs.importFromWkt(frame->projectedWkt().c_str());
  frame_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  const double native_res = nativeResolution(mosaic, win, frame_srs);
  const auto& gt = mosaic.gt;
  const bool square_north_up = !mosaic.srs().IsGeographic() && std::abs(gt[1] + gt[5]) < 1e-9 * gt[1];
  const double resolution = config.resolution_m > 0 ? config.resolution_m
                                                    : (square_north_up ? gt[1] : std::round(native_res * 100.0) / 100.0);
  GridSpec grid;
  grid.resolution_m = resolution;
  std::vector<float> heights;
  const bool reprojected = !(square_north_up && !config.crop && config.resolution_m == 0);
  if (!reprojected) {
    // Already a metric north-up grid: use the cells as they are (exact round trip).
    grid.cols = static_cast<std::size_t>(win.width);
    grid.rows = static_cast<std::size_t>(win.height);
    grid.x0_m = mosaic.pixelX(win.x0);
    grid.y0_m = mosaic.pixelY(win.y0 + win.height - 1);
    heights.resize(win.cells());
    for (std::size_t r = 0; r < grid.rows; ++r)
      std::copy_n(&data[(grid.rows - 1 - r) * grid.cols], grid.cols, &heights[r * grid.cols]);
  } else {
    heights = warpToGrid(mosaic, window, region_src, *frame, frame_srs, resolution, native_res, config, grid);
  }
  if (report) {
    report->sources = paths;
    report->source_cells = win.cells();
    report->void_cells = voids;
    report->reprojected = reprojected;
  }
  return Terrain(grid, std::move(heights), frame);
}

void saveGeoTiff(const Terrain& terrain, const std::string& path) {
  ensureGdalRegistered();
  GdalErrorScope errors;
  if (!terrain.frame())
    throw std::invalid_argument("this terrain has no geographic frame to write with it");
  GDALDriverH driver = GDALGetDriverByName("GTiff");
  if (!driver) throw std::runtime_error("GDAL has no GeoTIFF driver");
  const GridSpec& g = terrain.grid();
  const std::string tmp = path + ".tmp";
  const char* options[] = {"COMPRESS=DEFLATE", "PREDICTOR=3", "TILED=YES", nullptr};
  {
    Dataset ds(GDALCreate(driver, tmp.c_str(), static_cast<int>(g.cols), static_cast<int>(g.rows),
                          1, GDT_Float32, const_cast<char**>(options)));
    if (!ds) throw std::runtime_error(withGdalReason("cannot create '" + path + "'"));
    const double res = g.resolution_m;
    const double gt[6] = {g.x0_m - 0.5 * res, res, 0.0,
                          g.y0_m + (static_cast<double>(g.rows) - 0.5) * res, 0.0, -res};
    GDALSetGeoTransform(ds.get(), const_cast<double*>(gt));
    GDALSetProjection(ds.get(), terrain.frame()->projectedWkt().c_str());
    GDALRasterBandH band = GDALGetRasterBand(ds.get(), 1);
    std::vector<float> row(g.cols);
    for (std::size_t r = 0; r < g.rows; ++r) {
      const float* src = &terrain.heights()[(g.rows - 1 - r) * g.cols];
      std::copy_n(src, g.cols, row.data());
      if (GDALRasterIO(band, GF_Write, 0, static_cast<int>(r), static_cast<int>(g.cols), 1,
                       row.data(), static_cast<int>(g.cols), 1, GDT_Float32, 0, 0) != CE_None) {
        ds.reset();
        std::remove(tmp.c_str());
        throw std::runtime_error(withGdalReason("cannot write '" + path + "'"));
      }
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot move the written GeoTIFF to '" + path + "': " + ec.message());
  }
}

}  // namespace rfppo
