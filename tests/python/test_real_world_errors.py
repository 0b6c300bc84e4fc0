"""A planning DEM that is not the ground, navigation error, and rfppo-eval --perturb (docs/model.md
1.4, 5.2; rfppo.robustness): recipes round-trip through JSON, bad ones are clear errors, flights
are judged on the true ground."""

import numpy as np
import pytest

import rfppo
from rfppo import robustness


@pytest.fixture(scope="module")
def scenario(pyrenees):
    return rfppo.Scenario.paper(1_000_000, pyrenees)


def test_a_coarse_planning_dem_is_flown_and_judged_on_the_true_ground(scenario, pyrenees):
    coarse = scenario.with_dem_error("coarse:3")
    assert coarse.terrain.resolution == pytest.approx(3 * pyrenees.resolution)
    assert coarse.truth_terrain.resolution == pyrenees.resolution
    # the default margin: what the box mean cuts from a ridge of the planning DEM's own steepest slope
    heights = np.asarray(coarse.terrain.native.heights, dtype=float)
    gy, gx = np.gradient(heights, coarse.terrain.resolution)
    steepest = np.arctan(np.hypot(gx, gy).max())
    assert np.degrees(steepest) > 40.0  # the Pyrenees' crests, steeper than the 25 deg assumed before
    assert coarse.native.terrain_margin_m == pytest.approx(2 * pyrenees.resolution * 0.5 * np.tan(steepest))
    flight = rfppo.simulate(coarse, rfppo.PolicyController.load())
    assert flight.status == "reached_goal"
    # the record's heights are above the true ground
    true_ground = pyrenees.height(flight.positions[:, 0], flight.positions[:, 1])
    np.testing.assert_allclose(flight.heights_above_ground, flight.positions[:, 2] - true_ground, atol=1e-6)
    assert flight.metrics()["min_clearance_m"] == pytest.approx(
        float(np.min(pyrenees.clearance(flight.positions[:-1], flight.positions[1:]))), abs=1e-6)


def test_dem_and_navigation_errors_round_trip_through_json(scenario, pyrenees):
    s = scenario.with_dem_error("noise:16,2000,7", margin_m=40.0).with_nav_error(5.0, 15.0, 90.0)
    back = rfppo.Scenario.from_json(s.to_json(), pyrenees)
    assert back.to_dict()["dem_error"] == {"recipe": "noise:16,2000,7", "margin_m": 40.0}
    assert back.nav_error == {"horizontal_sigma_m": 5.0, "vertical_sigma_m": 15.0, "correlation_s": 90.0}
    a = rfppo.simulate(s, rfppo.IFDSController())
    b = rfppo.simulate(back, rfppo.IFDSController())
    np.testing.assert_array_equal(a.positions, b.positions)  # the same error field and navigation error


@pytest.mark.parametrize("recipe, word", [("coarse", "expected coarse:F"), ("coarse:0.5", "coarsening factor"),
                                          ("noise:-1,2000", "DEM error RMS"), ("mountains:3", "expected coarse:F")])
def test_a_bad_dem_error_is_a_clear_value_error(scenario, recipe, word):
    with pytest.raises(ValueError, match=word):
        scenario.with_dem_error(recipe)


def test_bad_navigation_errors_are_clear(scenario):
    with pytest.raises(ValueError, match="navigation error, horizontal RMS"):
        scenario.with_nav_error(-5.0, 15.0)
    with pytest.raises(ValueError, match="correlation time"):
        scenario.with_nav_error(5.0, 15.0, 0.0)


def test_a_perturbation_spec_parses_and_applies(scenario):
    spec = robustness.parse_perturbation("wind=15:270,gusts=moderate,dem=coarse:3,nav=gnss,margin=40")
    assert spec == {"wind": (15.0, 270.0), "gusts": "moderate", "dem": "coarse:3", "nav": (5.0, 15.0), "margin": 40.0}
    s = robustness.perturbed(scenario, spec)
    assert s.wind["east_m_s"] == pytest.approx(15.0) and s.wind["gust_sigma_m_s"] == 3.0
    assert s.native.terrain_error == "coarse:3" and s.native.terrain_margin_m == 40.0
    assert s.nav_error["vertical_sigma_m"] == 15.0
    assert "planning DEM coarse:3" in robustness.describe(spec)
    # the margin given is kept with a navigation error alone too (it was dropped when no DEM error came with it)
    nav_only = robustness.perturbed(scenario, robustness.parse_perturbation("nav=gnss,margin=70"))
    assert nav_only.native.terrain_margin_m == 70.0
    assert robustness.perturbed(scenario, robustness.parse_perturbation("nav=gnss")).native.terrain_margin_m == 45.0
    for bad in ("wind=fast", "dem=coarse", "nav=5", "gusts=violent", "speed=3", "wind=1,wind=2"):
        with pytest.raises(ValueError):
            robustness.parse_perturbation(bad)


def test_rfppo_eval_perturb_flies_every_scenario_perturbed(tmp_path):
    from rfppo.evaluation.cli import main

    assert main(["--scenarios", "2", "--planners", "rfppo,ifds", "--perturb", "wind=15,dem=coarse:3,nav=gnss",
                 "--out", str(tmp_path / "e"), "--no-html", "--quiet"]) == 0
    report = (tmp_path / "e" / "report.md").read_text()
    assert "planning DEM coarse:3, navigation error 5 m / 15 m" in report
    assert main(["--scenarios", "2", "--planners", "ifds", "--perturb", "dem=granite:2", "--out", str(tmp_path / "f"),
                 "--quiet"]) != 0


def test_a_second_dem_can_be_the_planning_dem(scenario, pyrenees):
    second = pyrenees.resample(3 * pyrenees.resolution)  # a stand-in for a second, coarser source
    s = scenario.with_planning_terrain(second, margin_m=50.0)
    assert s.terrain is second and s.truth_terrain.resolution == pyrenees.resolution and s.native.terrain_margin_m == 50.0
    flight = rfppo.simulate(s, rfppo.IFDSController())
    true_ground = pyrenees.height(flight.positions[:, 0], flight.positions[:, 1])
    np.testing.assert_allclose(flight.heights_above_ground, flight.positions[:, 2] - true_ground, atol=1e-6)
    with pytest.raises(TypeError):
        scenario.with_planning_terrain("srtm.tif")


def test_md_rrt_keeps_the_aircraft_minimum_and_the_margin(scenario, pyrenees):
    # MD-RRT* from Python keeps the aircraft's own minimum clearance (it kept 100 m for a 747 before)
    assert rfppo.MdRrtStar(pyrenees, rfppo.Aircraft.preset("large-transport")).params["min_clearance_m"] == 150.0
    assert rfppo.MdRrtStar(pyrenees, min_clearance_m=80.0).params["min_clearance_m"] == 80.0
    # the global RRT* baseline plans on the planning DEM with the minimum plus the margin for its error
    coarse = scenario.with_dem_error("coarse:3", margin_m=120.0)
    plan = rfppo.GlobalRRTController(time_limit=0.3).plan(coarse)
    assert plan.found
    lowest = float(np.min(coarse.terrain.clearance(plan.positions[:-1], plan.positions[1:])))
    assert lowest >= 100.0 + 120.0 - 1e-6
