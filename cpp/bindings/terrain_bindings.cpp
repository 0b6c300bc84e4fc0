// Bindings of rfppo::Terrain and the DEM loader. Arrays cross without copies where the
// layout allows (C-contiguous float64); batch calls release the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rfppo/dem.hpp"
#include "rfppo/terrain.hpp"
#include "rfppo/terrain_error.hpp"

namespace py = pybind11;
using rfppo::Terrain;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

namespace {

std::size_t requireVector(const Array& a, const char* name) {
  if (a.ndim() != 1)
    throw std::invalid_argument(std::string(name) + " must be a 1-D array, got " +
                                std::to_string(a.ndim()) + " dimensions");
  return static_cast<std::size_t>(a.shape(0));
}

std::size_t requirePoints(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw std::invalid_argument(std::string(name) + " must be an (n, 3) array of points");
  return static_cast<std::size_t>(a.shape(0));
}

std::size_t requireSameLength(const Array& a, const Array& b, const char* na, const char* nb) {
  const std::size_t n = requireVector(a, na);
  if (requireVector(b, nb) != n)
    throw std::invalid_argument(std::string(na) + " and " + nb + " differ in length (" +
                                std::to_string(n) + " vs " + std::to_string(b.shape(0)) + ")");
  return n;
}

const rfppo::GeoFrame& requireFrame(const Terrain& t) {
  if (!t.frame())
    throw std::invalid_argument("this terrain has no geographic frame (built from an array)");
  return *t.frame();
}

}  // namespace

namespace {

/// Terrain's constructors, loaders and properties.
void bindTerrainMaking(py::module_& m) {
  py::class_<Terrain, std::shared_ptr<Terrain>> cls(m, "Terrain");
  cls.def(py::init([](const py::array_t<float, py::array::c_style | py::array::forcecast>& h,
                      double x0, double y0, double resolution) {
            if (h.ndim() != 2)
              throw std::invalid_argument("heights must be a 2-D array (rows south to north)");
            rfppo::GridSpec g{x0, y0, resolution, static_cast<std::size_t>(h.shape(0)),
                              static_cast<std::size_t>(h.shape(1))};
            std::vector<float> values(h.data(), h.data() + h.size());
            return std::make_shared<Terrain>(g, std::move(values), nullptr);
          }),
          py::arg("heights"), py::arg("x0"), py::arg("y0"), py::arg("resolution"),
          "A terrain from a height array: heights[i, j] at (x0 + j*res, y0 + i*res).");

  cls.def_static(
      "load",
      [](const std::vector<std::string>& paths, std::optional<std::vector<double>> crop,
         double resolution, double max_void_fraction, double max_cells) {
        rfppo::DemLoadConfig config;
        if (crop) {
          if (crop->size() != 4)
            throw std::invalid_argument(
                "crop must be (lon_min, lon_max, lat_min, lat_max) in degrees, got " +
                std::to_string(crop->size()) + " values");
          config.crop = rfppo::LonLatBox{(*crop)[0], (*crop)[1], (*crop)[2], (*crop)[3]};
        }
        config.resolution_m = resolution;
        config.max_void_fraction = max_void_fraction;
        config.max_cells = max_cells;
        rfppo::DemLoadReport report;
        std::shared_ptr<Terrain> terrain;
        {
          py::gil_scoped_release release;
          terrain = std::make_shared<Terrain>(rfppo::loadDem(paths, config, &report));
        }
        py::dict info;
        info["sources"] = report.sources;
        info["source_cells"] = report.source_cells;
        info["void_cells"] = report.void_cells;
        info["reprojected"] = report.reprojected;
        return py::make_tuple(terrain, info);
      },
      py::arg("paths"), py::arg("crop") = py::none(), py::arg("resolution") = 0.0,
      py::arg("max_void_fraction") = 0.5, py::arg("max_cells") = 400e6);

  cls.def_property_readonly("bounds", [](const Terrain& t) {
    const auto b = t.bounds();
    return py::make_tuple(b.xmin, b.xmax, b.ymin, b.ymax);
  });
  cls.def_property_readonly("resolution", &Terrain::resolution);
  cls.def_property_readonly("shape", [](const Terrain& t) {
    return py::make_tuple(t.grid().rows, t.grid().cols);
  });
  cls.def_property_readonly("origin", [](const Terrain& t) {
    return py::make_tuple(t.grid().x0_m, t.grid().y0_m);
  });
  cls.def_property_readonly("min_height", &Terrain::minHeight);
  cls.def_property_readonly("max_height", &Terrain::maxHeight);
  cls.def_property_readonly("mean_height", &Terrain::meanHeight);
  cls.def_property_readonly("has_frame", [](const Terrain& t) { return bool(t.frame()); });
  cls.def_property_readonly("crs_wkt", [](const Terrain& t) { return requireFrame(t).projectedWkt(); });
  cls.def_property_readonly("geographic_crs_wkt",
                            [](const Terrain& t) { return requireFrame(t).geographicWkt(); });
  cls.def_property_readonly("heights", [](py::object self) {
    const Terrain& t = self.cast<const Terrain&>();
    py::array_t<float> view({t.grid().rows, t.grid().cols}, t.heights().data(), self);
    py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return view;
  });

}

/// Terrain's vectorised queries, projections and derived terrains.
void bindTerrainQueries(py::module_& m) {
  auto cls = py::reinterpret_borrow<py::class_<Terrain, std::shared_ptr<Terrain>>>(m.attr("Terrain"));
  cls.def("height", [](const Terrain& t, const Array& x, const Array& y) {
    const std::size_t n = requireSameLength(x, y, "x", "y");
    Array out(static_cast<py::ssize_t>(n));
    {
      py::gil_scoped_release release;
      t.heights(x.data(), y.data(), out.mutable_data(), n);
    }
    return out;
  });
  cls.def("gradient", [](const Terrain& t, const Array& x, const Array& y) {
    const std::size_t n = requireSameLength(x, y, "x", "y");
    Array out({static_cast<py::ssize_t>(n), py::ssize_t{2}});
    {
      py::gil_scoped_release release;
      t.gradients(x.data(), y.data(), out.mutable_data(), n);
    }
    return out;
  });
  cls.def("normal", [](const Terrain& t, const Array& x, const Array& y) {
    const std::size_t n = requireSameLength(x, y, "x", "y");
    Array out({static_cast<py::ssize_t>(n), py::ssize_t{3}});
    {
      py::gil_scoped_release release;
      t.normals(x.data(), y.data(), out.mutable_data(), n);
    }
    return out;
  });
  cls.def("height_above_ground", [](const Terrain& t, const Array& points) {
    const std::size_t n = requirePoints(points, "points");
    Array out(static_cast<py::ssize_t>(n));
    {
      py::gil_scoped_release release;
      t.heightsAboveGround(points.data(), out.mutable_data(), n);
    }
    return out;
  });
  cls.def("clearance", [](const Terrain& t, const Array& p0, const Array& p1) {
    const std::size_t n = requirePoints(p0, "p0");
    if (requirePoints(p1, "p1") != n)
      throw std::invalid_argument("p0 and p1 hold different numbers of points");
    Array min_clearance(static_cast<py::ssize_t>(n)), fraction(static_cast<py::ssize_t>(n));
    {
      py::gil_scoped_release release;
      t.clearances(p0.data(), p1.data(), min_clearance.mutable_data(), fraction.mutable_data(), n);
    }
    return py::make_tuple(min_clearance, fraction);
  });
  cls.def("to_xy", [](const Terrain& t, const Array& lon, const Array& lat) {
    const std::size_t n = requireSameLength(lon, lat, "lon", "lat");
    Array x(static_cast<py::ssize_t>(n)), y(static_cast<py::ssize_t>(n));
    const rfppo::GeoFrame& frame = requireFrame(t);
    {
      py::gil_scoped_release release;
      frame.toXY(lon.data(), lat.data(), x.mutable_data(), y.mutable_data(), n);
    }
    return py::make_tuple(x, y);
  });
  cls.def("to_lonlat", [](const Terrain& t, const Array& x, const Array& y) {
    const std::size_t n = requireSameLength(x, y, "x", "y");
    Array lon(static_cast<py::ssize_t>(n)), lat(static_cast<py::ssize_t>(n));
    const rfppo::GeoFrame& frame = requireFrame(t);
    {
      py::gil_scoped_release release;
      frame.toLonLat(x.data(), y.data(), lon.mutable_data(), lat.mutable_data(), n);
    }
    return py::make_tuple(lon, lat);
  });
  cls.def("cropped", [](const Terrain& t, double xmin, double xmax, double ymin, double ymax) {
    return std::make_shared<Terrain>(t.cropped({xmin, xmax, ymin, ymax}));
  });
  cls.def("cropped_lonlat", [](const Terrain& t, double lon_min, double lon_max, double lat_min,
                              double lat_max) {
    const auto box = requireFrame(t).boxInside(lon_min, lon_max, lat_min, lat_max);
    return std::make_shared<Terrain>(t.cropped({box[0], box[1], box[2], box[3]}));
  });
  cls.def("resampled", [](const Terrain& t, double resolution) {
    py::gil_scoped_release release;
    return std::make_shared<Terrain>(t.resampled(resolution));
  });
  cls.def("coarser", [](const Terrain& t, double factor) {
    py::gil_scoped_release release;
    return std::make_shared<Terrain>(coarserTerrain(t, factor));
  }, py::arg("factor"), "The terrain resampled factor times coarser (rfppo/terrain_error.hpp).");
  cls.def("perturbed", [](const Terrain& t, double sigma_m, double correlation_m, std::uint64_t seed) {
    py::gil_scoped_release release;
    return std::make_shared<Terrain>(perturbedTerrain(t, sigma_m, correlation_m, seed));
  }, py::arg("sigma_m"), py::arg("correlation_m"), py::arg("seed"),
     "The terrain plus a random correlated error of this RMS and correlation length (rfppo/terrain_error.hpp).");
  cls.def("save", [](const Terrain& t, const std::string& path) {
    py::gil_scoped_release release;
    rfppo::saveGeoTiff(t, path);
  });
}

}  // namespace

void bindTerrain(py::module_& m) {
  bindTerrainMaking(m);
  bindTerrainQueries(m);
}
