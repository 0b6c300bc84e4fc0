"""Named scenario suites, their result files and --compare, and the Ray engine of rfppo-eval and
rfppo-train (a local Ray instance on 2 CPUs): the same flights as one process, a killed worker's
batch retried and counted once, an unreachable address refused in one line."""

import json

import numpy as np
import pytest

import rfppo
from rfppo import evaluation, suites

ray = pytest.importorskip("ray", reason="the Ray engine needs rfppo[ray]")


def test_every_suite_loads_from_the_package_and_is_what_its_generator_drew():
    names = suites.suite_names()
    assert {"pyrenees", "maritime-alps", "atacama-coast", "tian-shan"} <= set(names)
    for name in names:
        suite = suites.load_suite(name)
        for path in suite.terrain_paths():  # inside the package: no ../shared needed
            assert path.is_file() and suites.DATA_DIR in path.parents
        terrain = suite.terrain()
        scenarios = suite.scenarios(terrain)
        assert len(scenarios) == len(suite.scenario_dicts) >= 20
        assert len({s.seed for s in scenarios}) == len(scenarios)
        gen = {k: v for k, v in suite.generator.items() if k not in ("kind", "seeds", "rfppo")}
        redrawn = rfppo.Scenario.paper(scenarios[0].seed, terrain, **gen)
        np.testing.assert_array_equal(redrawn.start, scenarios[0].start)
        assert [t.center.tolist() for t in redrawn.threats] == [t.center.tolist() for t in scenarios[0].threats]
    assert suites.load_suite("tian-shan").scenarios()[0].distance_km == pytest.approx(500.0, abs=1.0)
    with pytest.raises(ValueError, match="unknown suite 'nowhere'"):
        suites.load_suite("nowhere")


def _small_suite(tmp_path, count=8):
    terrain = rfppo.Terrain.default()
    path = tmp_path / "small.json.gz"
    suites.write_suite(path, "small", "8 test seeds on the bundled map", [], "bundled map",
                       [rfppo.Scenario.paper(1_000_000 + k, terrain) for k in range(count)], {"kind": "Scenario.paper"})
    return path


def _report(folder):
    return json.loads((folder / "report.json").read_text())


def test_a_suite_result_file_round_trips_and_compare_prints_it(tmp_path, capsys):
    path = _small_suite(tmp_path)
    out = tmp_path / "local"
    assert evaluation.main(["--suite", str(path), "--planners", "ifds", "--out", str(out), "--quiet", "--no-html"]) == 0
    result = suites.load_result(out / "small.ifds.json")
    assert result["format"] == suites.RESULT_FORMAT and result["planner"] == "ifds" and len(result["runs"]) == 8
    assert result["runs"] == _report(out)["planners"]["ifds"]["scenarios"]
    assert result["suite_sha256"] == suites.load_suite(str(path)).sha256
    assert evaluation.main(["--compare", str(out / "small.ifds.json"), str(out / "small.ifds.json")]) == 0
    text = capsys.readouterr().out
    assert "| small | ifds | 8 |" in text and "the same flights" in text
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert evaluation.main(["--compare", str(bad)]) != 0
    assert "not a rfppo-suite-result/1 file" in capsys.readouterr().err


def test_ray_gives_the_local_flights_and_a_killed_worker_loses_or_doubles_nothing(tmp_path, monkeypatch):
    path = _small_suite(tmp_path)
    common = ["--suite", str(path), "--planners", "rfppo-unfiltered,ifds", "--quiet", "--no-html"]
    assert evaluation.main(common + ["--out", str(tmp_path / "local")]) == 0
    local = _report(tmp_path / "local")["planners"]
    # batches of one scenario; the first attempt of batch 3 kills its worker process mid-run
    from rfppo import distributed

    monkeypatch.setenv(distributed.FAULT_ENV, "3")  # the workers inherit it from this process
    assert evaluation.main(common + ["--out", str(tmp_path / "ray"), "--ray", "--batch-size", "1"]) == 0
    report = _report(tmp_path / "ray")
    assert not ray.is_initialized()  # shut down after the run
    assert report["config"]["ray"]["retried_batches"] == 1
    assert report["config"]["ray"]["batches"] == 8
    for name in ("rfppo-unfiltered", "ifds"):
        rows = report["planners"][name]["scenarios"]
        assert [r["index"] for r in rows] == list(range(8))  # every scenario exactly once
        assert suites.same_flights(local[name]["scenarios"], rows) == []
    assert "1 batch(es) retried" in (tmp_path / "ray" / "report.md").read_text()


def test_an_unreachable_ray_address_is_one_clear_line(tmp_path, capsys):
    path = _small_suite(tmp_path, count=1)
    rc = evaluation.main(["--suite", str(path), "--planners", "ifds", "--out", str(tmp_path / "x"), "--quiet",
                          "--ray", "127.0.0.1:9"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0 and len(err) == 1 and "no Ray cluster reachable at 127.0.0.1:9" in err[0]
    assert not (tmp_path / "x").exists()


def test_training_seeds_on_ray_each_get_a_run_folder_and_a_summary(tmp_path, capsys):
    from rfppo import train

    out = tmp_path / "seeds"
    settings = ["--set", "num_envs=2", "--set", "num_steps=64", "--set", "num_minibatches=2", "--set",
                "eval_every=1", "--set", "eval_episodes=2", "--set", "compile=false", "--set", "checkpoint_every=0"]
    rc = train.main(["--seeds", "3:5", "--ray", "--total-steps", "256", "--no-key-points", "--out", str(out),
                     "--quiet"] + settings)
    assert rc == 0, capsys.readouterr().err
    printed = json.loads(capsys.readouterr().out)
    assert printed["seeds"] == [3, 4] and printed["retried_runs"] == 0
    summary = json.loads((out / "seeds_summary.json").read_text())
    assert summary["seeds"] == [3, 4]
    for seed in (3, 4):
        assert (out / f"seed-{seed}" / "progress.jsonl").is_file()
        assert (out / f"seed-{seed}" / "config.yaml").read_text().count(f"seed: {seed}") == 1
    curve = summary["curves"]["eval/success_rate"]
    assert len(curve["mean"]) == len(summary["steps"]) >= 1
    finals = [summary["final"]["eval/return_mean"][str(s)] for s in (3, 4)]
    assert summary["curves"]["eval/return_mean"]["mean"][-1] == pytest.approx(np.mean(finals))
    assert (out / "seeds_validation.png").stat().st_size > 1000
    assert train.main(["--seeds", "5:5", "--out", str(out)]) == 2
    assert "--seeds takes A:B" in capsys.readouterr().err


def test_a_seed_sweep_without_ray_and_a_rerun_continues_from_the_checkpoints(tmp_path, capsys):
    from rfppo import train

    out = tmp_path / "seeds"
    settings = ["--set", "num_envs=2", "--set", "num_steps=64", "--set", "num_minibatches=2", "--set",
                "eval_every=1", "--set", "eval_episodes=2", "--set", "compile=false"]
    args = ["--seeds", "0:1", "--total-steps", "128", "--no-key-points", "--out", str(out), "--quiet"] + settings
    assert train.main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["seeds"] == [0] and (out / "seeds_summary.json").is_file()
    # as after a worker died: the run folder holds a checkpoint, so the seed continues from it
    assert train.main(args) == 0
    capsys.readouterr()
    summary = json.loads((out / "seeds_summary.json").read_text())
    assert summary["runs"][0]["resumed"] is True and summary["runs"][0]["global_step"] == 128
    assert train.main(["--ray", "--out", str(out)]) == 2
    assert "--ray runs a seed sweep" in capsys.readouterr().err


def test_the_recorded_suite_results_belong_to_the_shipped_suites():
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "docs" / "suite_results"
    files = sorted(folder.glob("*.json.gz"))
    assert len(files) >= 8
    for path in files:
        result = suites.load_result(path)
        suite = suites.load_suite(result["suite"])
        assert result["suite_sha256"] == suite.sha256, f"{path.name} was flown on another version of the suite"
        assert [r["index"] for r in result["runs"]] == list(range(len(suite.scenario_dicts)))


@pytest.mark.parametrize("extra, words", [
    (["--ray", "--batch-size", "0"], "--batch-size must be >= 1"),
    (["--terrain", "x.tif"], "--suite brings its own terrain"),
    (["--ray", "--fly", "--aircraft", "large-transport"], "--fly (JSBSim) runs in this process"),
    (["--ray", "nohost"], "HOST:PORT"),
])
def test_bad_suite_and_ray_arguments_are_one_clear_line(tmp_path, capsys, extra, words):
    path = _small_suite(tmp_path, count=1)
    rc = evaluation.main(["--suite", str(path), "--planners", "ifds", "--out", str(tmp_path / "x"), "--quiet"] + extra)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0 and len(err) == 1 and words in err[0], err
