"""rfppo-eval: the report's schema, every figure, the paper-table set and clear errors."""

import json

import numpy as np
import pytest

import rfppo
from rfppo import evaluation, paper_figures


@pytest.fixture(scope="module")
def policy_path(tmp_path_factory):
    """A tiny policy trained here (the harness must not depend on the shipped one's quality)."""
    from rfppo import train

    out = tmp_path_factory.mktemp("policy")
    cfg = train.make_config("shaped", num_envs=4, num_steps=32, total_steps=4 * 32 * 2, key_points=False,
                            eval_every=1, eval_episodes=2, checkpoint_every=0, compile=False)
    train.Trainer(cfg, out).train(progress=False)
    return out


@pytest.fixture(scope="module")
def two_scenario_run(tmp_path_factory, policy_path):
    out = tmp_path_factory.mktemp("eval") / "run"
    code = evaluation.main(["--policy", str(policy_path), "--scenarios", "2", "--seed", "1000000", "--out", str(out),
                            "--training-log", f"tiny={policy_path}", "--rrt-time-limit", "0.3", "--quiet"])
    assert code == 0
    return out


def test_report_schema(two_scenario_run):
    report = json.loads((two_scenario_run / "report.json").read_text())
    assert set(report) >= {"config", "versions", "machine", "planners"}
    assert report["config"]["scenario_count"] == 2 and report["config"]["seeds"] == [1000000, 1000001]
    assert {"rfppo", "gdal", "ompl", "torch"} <= set(report["versions"])
    assert set(report["planners"]) == {"rfppo", "ifds", "rrt"}
    for name, p in report["planners"].items():
        assert len(p["scenarios"]) == 2
        for row in p["scenarios"]:
            assert {"reached_goal", "terrain_collision", "threat_collision", "path_length_km", "max_climb_deg",
                    "smoothness", "decision_ms_median", "status"} <= set(row)
        agg = p["aggregate"]
        for metric in ("path_length_km", "max_climb_deg", "smoothness", "min_threat_distance_m",
                       "clearance_in_band_frac", "decision_ms_median"):
            assert set(agg[metric]) == {"mean", "median", "std"}
        lengths = [r["path_length_km"] for r in p["scenarios"]]
        assert agg["path_length_km"]["mean"] == pytest.approx(np.mean(lengths))
        assert agg["success_rate"] == pytest.approx(np.mean([r["reached_goal"] for r in p["scenarios"]]))
        assert agg["terrain_collisions"] == sum(r["terrain_collision"] for r in p["scenarios"])
        assert agg["threat_collisions"] == sum(r["threat_collision"] for r in p["scenarios"])
    # the same flights again through the Python API: the report holds the real metrics
    scenario = rfppo.Scenario.paper(1000001)
    ifds = rfppo.simulate(scenario, rfppo.IFDSController(rho=0.6, sigma=0.8, theta=1.1)).metrics()
    assert report["planners"]["ifds"]["scenarios"][1]["path_length_km"] == pytest.approx(ifds["path_length_km"])
    md = (two_scenario_run / "report.md").read_text()
    assert "Table I" in md and "(paper)" in md and "108" in md  # the paper's numbers, labelled


def test_filtered_and_unfiltered_planners(tmp_path, policy_path):
    out = tmp_path / "run"
    code = evaluation.main(["--policy", str(policy_path), "--scenarios", "1", "--seed", "28", "--out", str(out),
                            "--planners", "rfppo,rfppo-unfiltered,ifds,ifds-filtered", "--no-html", "--quiet"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    p = report["planners"]
    # seed 28: IFDS hits a threat, IFDS behind the safety filter does not
    assert p["ifds"]["aggregate"]["threat_collisions"] == 1 and p["ifds-filtered"]["aggregate"]["threat_collisions"] == 0
    assert p["ifds"]["scenarios"][0]["safety_filter_steps"] == 0 < p["ifds-filtered"]["scenarios"][0]["safety_filter_steps"]
    assert p["rfppo-unfiltered"]["scenarios"][0]["safety_filter_steps"] == 0
    md = (out / "report.md").read_text()
    assert "IFDS + safety filter" in md and "RFPPO (no safety filter)" in md and "filtered steps" in md


def test_every_figure_and_the_html_are_written(two_scenario_run):
    names = [n for n, _ in paper_figures.FIGURES] + ["fig8_training.png", "flight.html"]
    for name in names:
        path = two_scenario_run / name
        assert path.is_file() and path.stat().st_size > 5_000, name
        if name.endswith(".png"):
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = (two_scenario_run / "flight.html").read_text()
    assert "plotly" in html and "cdn.plot.ly" not in html.split("<body>")[0]  # self-contained, offline
    assert not list(two_scenario_run.parent.glob(".run.*"))  # no temporary folder left behind


def test_paper_table_set(pyrenees):
    scenarios = evaluation.paper_table_scenarios(pyrenees)
    assert len(scenarios) == 10
    for s in scenarios:
        assert len(s.threats) == 1 and s.threats[0].motion.kind == "sine"
        route = s.goal[:2] - s.start[:2]
        along = float(np.dot(np.asarray(s.threats[0].center)[:2] - s.start[:2], route / np.linalg.norm(route)))
        assert 5_000.0 < along < np.linalg.norm(route) - 10_000.0  # ahead on the route, before the goal
    again = evaluation.paper_table_scenarios(pyrenees)
    np.testing.assert_array_equal(again[3].threats[0].center, scenarios[3].threats[0].center)


@pytest.mark.parametrize("args, message", [
    (["--planners", "rfppo,astar"], "unknown planner(s) astar"),
    (["--policy", "/nonexistent/policy.pt"], "no policy or checkpoint"),
    (["--terrain", "/nonexistent/dem.tif"], "dem.tif"),
    (["--scenarios", "0"], "--scenarios must lie in"),
])
def test_bad_arguments_exit_non_zero_and_write_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    code = evaluation.main([*args, "--out", str(out), "--quiet", "--planners", "ifds"] if args[0] != "--planners"
                           and args[0] != "--policy" else [*args, "--out", str(out), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("rfppo-eval: error:") and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.iterdir())


def test_unreadable_dem_file(tmp_path, capsys):
    bad = tmp_path / "broken.tif"
    bad.write_bytes(b"not a raster at all")
    code = evaluation.main(["--terrain", str(bad), "--planners", "ifds", "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 2 and "broken.tif" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_fly_judges_every_flight_with_jsbsim(tmp_path):
    pytest.importorskip("jsbsim", reason="JSBSim is not installed (pip install 'rfppo[jsbsim]')")
    out = tmp_path / "fly"
    code = evaluation.main(["--planners", "ifds", "--aircraft", "large-transport", "--fly", "--scenarios", "2",
                            "--seed", "1000002", "--out", str(out), "--quiet", "--no-html"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["config"]["aircraft"] == "large-transport"
    judged = report["planners"]["ifds"]
    assert judged["jsbsim"]["flights"] == 2
    for row in judged["scenarios"]:
        verdict = row["jsbsim"]
        assert verdict["model"] == "B747" and verdict["cross_track_max_m"] >= verdict["cross_track_p95_m"] >= 0
        assert verdict["flyable"] == (verdict["reached_end"] and verdict["cross_track_max_m"] <= 200 and verdict["altitude_error_max_m"] <= 100
                                      and verdict["stall_s"] == 0 and verdict["overspeed_s"] == 0
                                      and verdict["min_height_above_terrain_m"] > 0)
    assert "## Flown by JSBSim (B747, large-transport)" in (out / "report.md").read_text()


def test_fly_needs_a_transport(tmp_path, capsys):
    code = evaluation.main(["--planners", "ifds", "--fly", "--out", str(tmp_path / "x"), "--quiet"])
    assert code == 2 and "--fly needs a transport --aircraft" in capsys.readouterr().err
