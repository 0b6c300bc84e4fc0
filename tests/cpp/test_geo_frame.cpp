#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rfppo/geo_frame.hpp"

namespace {
// WGS 84 geographic CRS.
const char* kWgs84 =
    "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
    "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433],AUTHORITY[\"EPSG\",\"4326\"]]";
}  // namespace

TEST(GeoFrame, CentreMapsToOriginAndRoundTrips) {
  const auto frame = rfppo::GeoFrame::transverseMercator(kWgs84, 1.5, 42.0);
  double lon[3] = {1.5, 1.0, 2.0}, lat[3] = {42.0, 41.0, 43.0};
  double x[3], y[3], lon2[3], lat2[3];
  frame->toXY(lon, lat, x, y, 3);
  EXPECT_NEAR(x[0], 0.0, 1e-6);
  EXPECT_NEAR(y[0], 0.0, 1e-6);
  EXPECT_LT(x[1], 0.0);  // west is negative x
  EXPECT_LT(y[1], 0.0);  // south is negative y
  frame->toLonLat(x, y, lon2, lat2, 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(lon2[k], lon[k], 1e-9);
    EXPECT_NEAR(lat2[k], lat[k], 1e-9);
  }
}

TEST(GeoFrame, OneDegreeOfLatitudeIsAMeridianArc) {
  const auto frame = rfppo::GeoFrame::transverseMercator(kWgs84, 1.5, 42.0);
  double lon[2] = {1.5, 1.5}, lat[2] = {42.0, 43.0}, x[2], y[2];
  frame->toXY(lon, lat, x, y, 2);
  // WGS84 meridian arc 42..43 N: 111 083.0 m (Karney's geodesic, geographiclib). On the
  // central meridian the scale factor is 1, so the projected distance is the arc.
  EXPECT_NEAR(y[1] - y[0], 111083.0, 1.0);
}

TEST(GeoFrame, RejectsNonFiniteInput) {
  const auto frame = rfppo::GeoFrame::transverseMercator(kWgs84, 1.5, 42.0);
  double lon[1] = {NAN}, lat[1] = {42}, x[1], y[1];
  EXPECT_THROW(frame->toXY(lon, lat, x, y, 1), std::invalid_argument);
  double bad_lat[1] = {95.0}, ok_lon[1] = {1.0};
  EXPECT_THROW(frame->toXY(ok_lon, bad_lat, x, y, 1), std::invalid_argument);
  EXPECT_THROW(rfppo::GeoFrame::transverseMercator(kWgs84, NAN, 0), std::invalid_argument);
  EXPECT_THROW(rfppo::GeoFrame::transverseMercator("not wkt", 0, 0), std::invalid_argument);
}
