"""Terrain on real data: the bundled SRTM map and the small rasters under tests/data."""

import json
import subprocess
import sys

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

import rfppo

PICA_DESTATS = (1.3983, 42.6667)  # lon, lat; 3143 m, SRTM3 reads about 3100 m
ANDORRA_LA_VELLA = (1.5218, 42.5063)  # about 1023 m, SRTM3 about 1020 m


def height_at(t, lon, lat):
    return t.height(*t.to_xy(lon, lat))


def test_heights_match_known_summits(pyrenees):
    assert 3040.0 < height_at(pyrenees, *PICA_DESTATS) < 3150.0
    assert abs(height_at(pyrenees, *ANDORRA_LA_VELLA) - 1020.0) < 30.0
    # The highest node of the map is Pica d'Estats (within a kilometre).
    top = pyrenees.summary()["highest_point"]
    x, y = pyrenees.to_xy(*PICA_DESTATS)
    assert np.hypot(top["x_m"] - x, top["y_m"] - y) < 1000.0


@pytest.mark.parametrize(
    "a, b",
    [((1.02, 41.02), (1.98, 42.98)),  # diagonal, about 230 km
     ((1.01, 42.5), (1.99, 42.5)),  # east-west across the map
     ((1.5, 41.01), (1.5, 42.99))],  # along the central meridian
)
def test_projected_distance_matches_geodesic(pyrenees, a, b):
    xa, ya = pyrenees.to_xy(*a)
    xb, yb = pyrenees.to_xy(*b)
    projected = np.hypot(xb - xa, yb - ya)
    geodesic = Geodesic.WGS84.Inverse(a[1], a[0], b[1], b[0])["s12"]
    assert abs(projected - geodesic) / geodesic < 1e-3


def test_lonlat_round_trip(pyrenees):
    rng = np.random.default_rng(0)
    lon = rng.uniform(1.0, 2.0, 1000)
    lat = rng.uniform(41.0, 43.0, 1000)
    x, y = pyrenees.to_xy(lon, lat)
    lon2, lat2 = pyrenees.to_lonlat(x, y)
    np.testing.assert_allclose(lon2, lon, atol=1e-9)
    np.testing.assert_allclose(lat2, lat, atol=1e-9)
    # x grows eastward, y northward
    assert np.all(np.diff(pyrenees.to_xy([1.2, 1.8], [42.0, 42.0])[0]) > 0)
    assert np.all(np.diff(pyrenees.to_xy([1.5, 1.5], [41.5, 42.5])[1]) > 0)


def test_grid_facts(pyrenees):
    rows, cols = pyrenees.shape
    xmin, xmax, ymin, ymax = pyrenees.bounds
    assert pyrenees.heights.shape == (rows, cols)
    assert not pyrenees.heights.flags.writeable
    assert xmax - xmin == pytest.approx((cols - 1) * pyrenees.resolution)
    assert ymax - ymin == pytest.approx((rows - 1) * pyrenees.resolution)
    assert 60.0 < pyrenees.resolution < 100.0  # native 3 arc-seconds
    assert ymax - ymin > 200e3 and xmax - xmin > 75e3
    # Voids of SRTM v2.1 were filled: nothing near -32768 remains.
    assert pyrenees.void_cells_filled > 1000
    assert pyrenees.heights.min() > -100.0


def test_queries_vectorise_and_broadcast(pyrenees):
    xmin, xmax, ymin, ymax = pyrenees.bounds
    x = np.linspace(xmin, xmax, 12).reshape(3, 4)
    h = pyrenees.height(x, 0.0)
    assert h.shape == (3, 4)
    assert isinstance(pyrenees.height(0.0, 0.0), float)
    assert pyrenees.gradient(x, 0.0).shape == (3, 4, 2)
    assert pyrenees.normal(x, 0.0).shape == (3, 4, 3)
    np.testing.assert_allclose(h[1], [pyrenees.height(v, 0.0) for v in x[1]])


def test_gradient_normal_and_height_above_ground_agree(pyrenees):
    rng = np.random.default_rng(1)
    xmin, xmax, ymin, ymax = pyrenees.bounds
    # Points at cell centres, where the bilinear surface is smooth in both directions.
    res = pyrenees.resolution
    j = rng.integers(1, pyrenees.shape[1] - 2, 500)
    i = rng.integers(1, pyrenees.shape[0] - 2, 500)
    x, y = xmin + (j + 0.5) * res, ymin + (i + 0.5) * res
    eps = 1e-3
    g = pyrenees.gradient(x, y)
    fd_x = (pyrenees.height(x + eps, y) - pyrenees.height(x - eps, y)) / (2 * eps)
    fd_y = (pyrenees.height(x, y + eps) - pyrenees.height(x, y - eps)) / (2 * eps)
    np.testing.assert_allclose(g[:, 0], fd_x, atol=1e-5)
    np.testing.assert_allclose(g[:, 1], fd_y, atol=1e-5)
    n = pyrenees.normal(x, y)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    np.testing.assert_allclose(n[:, :2] / n[:, 2:], -g, atol=1e-9)
    pts = np.stack([x, y, np.full_like(x, 4000.0)], axis=1)
    np.testing.assert_allclose(pyrenees.height_above_ground(pts), 4000.0 - pyrenees.height(x, y))


def test_segment_clearance_is_never_above_dense_sampling(pyrenees):
    rng = np.random.default_rng(2)
    x0, y0 = pyrenees.to_xy(1.45, 42.6)  # high Pyrenees
    n = 200
    p0 = np.stack([x0 + rng.uniform(-15e3, 15e3, n), y0 + rng.uniform(-15e3, 15e3, n),
                   rng.uniform(1500, 3500, n)], axis=1)
    p1 = p0 + np.stack([rng.uniform(-5e3, 5e3, n), rng.uniform(-5e3, 5e3, n),
                        rng.uniform(-500, 500, n)], axis=1)
    exact, frac = pyrenees.clearance(p0, p1, return_fraction=True)
    s = np.linspace(0.0, 1.0, 4001)
    pts = p0[:, None, :] + (p1 - p0)[:, None, :] * s[None, :, None]
    dense = pyrenees.height_above_ground(pts).min(axis=1)
    assert np.all(exact <= dense + 1e-6)
    np.testing.assert_allclose(exact, dense, atol=1.0)
    at = p0 + (p1 - p0) * frac[:, None]
    np.testing.assert_allclose(pyrenees.height_above_ground(at), exact, atol=1e-6)


def test_crop_and_resample(pyrenees):
    xmin, xmax, ymin, ymax = pyrenees.bounds
    sub = pyrenees.crop((xmin + 10e3, xmin + 30e3, ymin + 50e3, ymin + 80e3))
    assert sub.resolution == pyrenees.resolution
    sx0, sx1, sy0, sy1 = sub.bounds
    assert xmin + 10e3 <= sx0 < xmin + 10e3 + sub.resolution
    px, py = sx0 + 5e3, sy0 + 7e3
    assert sub.height(px, py) == pytest.approx(pyrenees.height(px, py), abs=1e-6)
    # Same frame: lon/lat conversions agree.
    assert sub.to_lonlat(px, py) == pytest.approx(pyrenees.to_lonlat(px, py))
    box = pyrenees.crop(lonlat=(1.3, 1.5, 42.6, 42.7))
    lon, lat = box.to_lonlat(np.array(box.bounds[:2]), np.array(box.bounds[2:]))
    assert 1.3 <= lon.min() and lon.max() <= 1.5 and 42.6 <= lat.min() and lat.max() <= 42.7
    with pytest.raises(ValueError, match="not inside"):
        pyrenees.crop((xmin - 1e3, xmin + 5e3, ymin, ymin + 5e3))
    coarse = sub.resample(500.0)
    assert coarse.resolution == 500.0
    assert abs(coarse.heights.mean() - sub.heights.mean()) < 20.0
    with pytest.raises(ValueError, match="coarsens"):
        sub.resample(10.0)


def test_load_with_crop_and_resolution(data_dir, pyrenees):
    t = rfppo.Terrain.load(rfppo.terrain.default_map_path(), crop=(1.4, 1.6, 42.45, 42.6),
                           resolution=250.0)
    assert t.resolution == 250.0
    assert abs(height_at(t, *ANDORRA_LA_VELLA) - 1020.0) < 60.0
    with pytest.raises(ValueError, match="not inside"):
        rfppo.Terrain.load(rfppo.terrain.default_map_path(), crop=(2.5, 3.0, 42.0, 42.5))
    with pytest.raises(ValueError, match="lon_min"):
        rfppo.Terrain.load(rfppo.terrain.default_map_path(), crop=(1.5, 1.3, 42.0, 42.5))
    with pytest.raises(ValueError, match="crop"):
        rfppo.Terrain.load(rfppo.terrain.default_map_path(), crop=(1.5, 1.3))


def test_mosaic_of_tiles_sharing_an_edge_row(data_dir):
    north = data_dir / "srtm_n42e001_south_edge.tif"  # from N42E001, rows down to 42.0 N
    south = data_dir / "srtm_n41e001_north_edge.tif"  # from N41E001, rows up to 42.0 N
    both = rfppo.Terrain.load([north, south])
    n_only = rfppo.Terrain.load(north)
    s_only = rfppo.Terrain.load(south)
    lon0, lat0 = both.to_lonlat(np.mean(both.bounds[:2]), np.mean(both.bounds[2:]))
    assert lat0 == pytest.approx(42.0, abs=0.01)
    assert both.bounds[3] - both.bounds[2] > 1.9 * (n_only.bounds[3] - n_only.bounds[2])
    for t, lat in ((n_only, 42.05), (s_only, 41.95)):
        lon = np.linspace(1.28, 1.42, 15)
        ref = height_at(t, lon, np.full_like(lon, lat))
        got = height_at(both, lon, np.full_like(lon, lat))
        np.testing.assert_allclose(got, ref, atol=3.0)


def test_netcdf_gebco(data_dir):
    t = rfppo.Terrain.load(data_dir / "tianshan_issyk_kul_gebco.nc")
    assert abs(height_at(t, 77.3, 42.45) - 1600.0) < 15.0  # Issyk-Kul lake surface
    assert t.resolution == pytest.approx(343.0, abs=10.0)  # 15" east-west at 42.5 N


def test_save_load_round_trip(tmp_path, pyrenees):
    sub = pyrenees.crop(lonlat=(1.3, 1.4, 42.5, 42.6))
    path = tmp_path / "sub.tif"
    sub.save(path)
    back = rfppo.Terrain.load(path)
    assert back.shape == sub.shape
    np.testing.assert_array_equal(back.heights, sub.heights)
    assert back.bounds == pytest.approx(sub.bounds, abs=1e-6)
    assert back.to_xy(1.35, 42.55) == pytest.approx(sub.to_xy(1.35, 42.55), abs=1e-6)


# ---------------------------------------------------------------------- bad input


def write_hgt(path, values):
    np.asarray(values, dtype=">i2").tofile(path)


def test_missing_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.hgt"):
        rfppo.Terrain.load(tmp_path / "nowhere.hgt")
    with pytest.raises(ValueError, match="at least one"):
        rfppo.Terrain.load([])


def test_text_file(tmp_path):
    path = tmp_path / "readme.tif"
    path.write_text("not a raster\n")
    with pytest.raises(ValueError, match="readme.tif"):
        rfppo.Terrain.load(path)


def test_truncated_hgt(tmp_path):
    path = tmp_path / "N42E001.hgt"
    write_hgt(path, np.full(1201 * 600, 500))
    with pytest.raises(ValueError, match="N42E001.hgt"):
        rfppo.Terrain.load(path)


def test_all_void_and_mostly_void_hgt(tmp_path):
    path = tmp_path / "N42E001.hgt"
    write_hgt(path, np.full(1201 * 1201, -32768))
    with pytest.raises(ValueError, match="void"):
        rfppo.Terrain.load(path)
    h = np.full((1201, 1201), -32768)
    h[:300] = 1000
    write_hgt(path, h)
    with pytest.raises(ValueError, match="75.0 % void"):
        rfppo.Terrain.load(path)


def test_raster_without_georeferencing(tmp_path):
    path = tmp_path / "image.pgm"
    path.write_bytes(b"P5\n8 8\n255\n" + bytes(range(64)))
    with pytest.raises(ValueError, match="georeferencing"):
        rfppo.Terrain.load(path)


def test_nan_and_off_map_queries(pyrenees):
    with pytest.raises(ValueError, match="non-finite"):
        pyrenees.height(np.nan, 0.0)
    with pytest.raises(ValueError, match="point 2"):
        pyrenees.height([0.0, 0.0, 1e7], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="outside"):
        pyrenees.clearance([0, 0, 1000], [1e7, 0, 1000])
    with pytest.raises(ValueError, match="shape"):
        pyrenees.height_above_ground([1.0, 2.0])
    with pytest.raises(ValueError):
        pyrenees.to_xy(np.nan, 42.0)
    with pytest.raises(ValueError, match="broadcast"):
        pyrenees.height([1.0, 2.0], [1.0, 2.0, 3.0])


def test_array_terrain(tmp_path):
    h = np.add.outer(np.arange(5.0), np.arange(6.0)) * 10.0  # h = 10*(i + j)
    t = rfppo.Terrain.from_array(h, resolution=100.0, origin=(1000.0, 2000.0))
    assert t.shape == (5, 6)
    assert t.bounds == (1000.0, 1500.0, 2000.0, 2400.0)
    assert t.height(1150.0, 2250.0) == pytest.approx(10.0 * (1.5 + 2.5))
    with pytest.raises(ValueError, match="frame"):
        t.to_xy(1.0, 42.0)
    with pytest.raises(ValueError, match="frame"):
        t.save(tmp_path / "x.tif")
    with pytest.raises(ValueError, match="2 x 2"):
        rfppo.Terrain.from_array([[1.0, 2.0]], resolution=10.0)
    with pytest.raises(ValueError):
        rfppo.Terrain.from_array([[1.0, np.nan], [0.0, 0.0]], resolution=10.0)


# ---------------------------------------------------------------------- command line


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "rfppo.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_cli_summary_and_png(tmp_path, data_dir):
    png = tmp_path / "relief.png"
    out = run_cli(data_dir / "srtm_n42e001_south_edge.tif", "--png", png)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["shape"][0] > 10 and summary["height_m"]["max"] > summary["height_m"]["min"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_bad_input_is_one_line(tmp_path):
    out = run_cli(tmp_path / "missing.tif")
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "missing.tif" in out.stderr
    out = run_cli("--crop", "1,2,3")
    assert out.returncode == 2 and "LON_MIN" in out.stderr
