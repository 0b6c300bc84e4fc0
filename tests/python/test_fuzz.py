"""Property-based fuzzing of every public entry point (hypothesis).

The only acceptable outcomes are a correct result or a documented exception with a message
(ValueError, TypeError, FileNotFoundError); a crash, a hang or a silent NaN in an output is a
bug. Bounded for CI; ``RFPPO_FUZZ=long`` runs many more cases (see docs/robustness.md).
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

import rfppo  # noqa: E402
from rfppo import train  # noqa: E402
from rfppo.envs import TFTAVectorEnv  # noqa: E402

LONG = os.environ.get("RFPPO_FUZZ") == "long"
settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.register_profile("long", max_examples=1000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.load_profile("long" if LONG else "ci")

DOCUMENTED = (ValueError, TypeError, FileNotFoundError)
DATA = pathlib.Path(__file__).resolve().parents[1] / "data"
SMALL_DEM = DATA / "srtm_n42e001_south_edge.tif"

floats_any = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e308, -1e308,
                                                                                       5e-324, 1e-9]))
vec3_any = st.lists(floats_any, min_size=0, max_size=5)


def assert_finite_tree(obj, where="output"):
    """No silent NaN or inf anywhere in a (nested) result."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            assert_finite_tree(v, f"{where}[{k!r}]")
    elif isinstance(obj, (list, tuple)):
        for k, v in enumerate(obj):
            assert_finite_tree(v, f"{where}[{k}]")
    elif isinstance(obj, np.ndarray) and obj.dtype.kind == "f":
        assert np.isfinite(obj).all(), f"non-finite values in {where}"
    elif isinstance(obj, float):
        assert math.isfinite(obj), f"{where} = {obj}"


@pytest.fixture(scope="module")
def flat():
    return rfppo.Terrain.from_array(np.zeros((60, 60)), 500.0)


# ---------------------------------------------------------------------- terrain


@given(heights=hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=3, max_side=6),
                          elements=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                                             st.sampled_from([1e30, -1e30, 0.0])),
                          fill=st.nothing()),
       resolution=floats_any)
def test_terrain_from_array(heights, resolution):
    try:
        t = rfppo.Terrain.from_array(heights, resolution)
    except DOCUMENTED as err:
        assert str(err)
        return
    h = np.asarray(t.heights)
    assert np.isfinite(h).all() and h.shape == heights.shape and t.resolution > 0
    xmin, xmax, ymin, ymax = t.bounds
    assert math.isfinite(t.height(0.5 * (xmin + xmax), 0.5 * (ymin + ymax)))


def load_or_documented_error(path):
    """Terrain.load: a terrain with finite heights, or a documented error with a message (None)."""
    try:
        t = rfppo.Terrain.load(path)
    except DOCUMENTED as err:
        assert str(err)
        return None
    assert np.isfinite(np.asarray(t.heights)).all()
    return t


def _ascii_grid(path, rows, cols, values, cell, nodata, georef: bool, header_rows=None):
    lines = [f"ncols {cols}", f"nrows {rows if header_rows is None else header_rows}",
             "xllcorner 1.0", "yllcorner 42.0", f"cellsize {cell}", f"NODATA_value {nodata}"]
    lines += [" ".join(repr(float(v)) for v in values[r * cols:(r + 1) * cols]) for r in range(rows)]
    path.write_text("\n".join(lines) + "\n")
    if georef:  # WGS84 lon/lat
        path.with_suffix(".prj").write_text(
            'GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],'
            'UNIT["degree",0.0174532925199433]]')


@given(rows=st.integers(0, 12), cols=st.integers(0, 12), cell=st.sampled_from([0.001, 0.01, 1e-9, 0.0, -0.01, 1e6]),
       fill=st.sampled_from(["random", "nan", "inf", "huge", "void", "mixed"]), georef=st.booleans(),
       header_rows=st.one_of(st.none(), st.integers(0, 20)), seed=st.integers(0, 2**31))
def test_terrain_load_generated_rasters(tmp_path_factory, rows, cols, cell, fill, georef, header_rows, seed):
    rng = np.random.default_rng(seed)
    n = rows * cols
    values = {"random": rng.uniform(0, 3000, n), "nan": np.full(n, np.nan), "inf": np.full(n, np.inf),
              "huge": np.full(n, 1e38), "void": np.full(n, -9999.0),
              "mixed": np.where(rng.random(n) < 0.3, -9999.0, rng.uniform(-500, 9000, n))}[fill]
    path = tmp_path_factory.mktemp("asc") / "grid.asc"
    _ascii_grid(path, rows, cols, values, cell, -9999, georef, header_rows)
    t = load_or_documented_error(path)
    if t is not None:
        assert_finite_tree(t.summary())


@pytest.fixture(scope="module")
def real_tif(tmp_path_factory):
    path = tmp_path_factory.mktemp("tif") / "small.tif"
    rfppo.Terrain.load(SMALL_DEM).save(path)
    return path.read_bytes()


@given(cut=st.floats(0.0, 1.0), flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=20))
def test_terrain_load_corrupted_geotiff(tmp_path_factory, real_tif, cut, flips):
    data = bytearray(real_tif[: max(1, int(len(real_tif) * cut))] if cut < 1.0 else real_tif)
    for where, byte in flips:
        data[min(int(where * len(data)), len(data) - 1)] = byte
    path = tmp_path_factory.mktemp("bad") / "corrupt.tif"
    path.write_bytes(bytes(data))
    load_or_documented_error(path)


# ---------------------------------------------------------------------- threats and scenarios


motion_any = st.one_of(
    st.builds(lambda v: ("straight", v), vec3_any),
    st.builds(lambda c, r, w: ("circular", c, r, w), st.lists(floats_any, max_size=3), floats_any, floats_any),
    st.builds(lambda d, a, p, s: ("sine", d, a, p, s), st.lists(floats_any, max_size=3), floats_any, floats_any,
              floats_any),
    st.builds(lambda d, a, p, s, g: ("tangent", d, a, p, s, g), st.lists(floats_any, max_size=3), floats_any,
              floats_any, floats_any, floats_any),
    st.just(("static",)))


def make_motion(spec):
    kind, *args = spec
    return getattr(rfppo.Motion, kind)(*args)


@given(center=vec3_any, axes=vec3_any, exps=vec3_any, r_obs=st.one_of(st.none(), floats_any),
       r_threat=st.one_of(st.none(), floats_any), motion=motion_any, t=floats_any)
def test_threat(center, axes, exps, r_obs, r_threat, motion, t):
    try:
        th = rfppo.Threat(center, axes, exps, r_obs=r_obs, r_threat=r_threat, motion=make_motion(motion))
    except DOCUMENTED as err:
        assert str(err)
        return
    try:
        c = np.asarray(th.center_at(t))
    except DOCUMENTED as err:
        assert str(err)
        return
    assert np.isfinite(c).all()


@pytest.fixture(scope="module")
def base_dict(flat):
    th = rfppo.Threat([10000.0, 10000.0, 500.0], [3000.0] * 3, r_obs=1500.0,
                      motion=rfppo.Motion.sine([1.0, 0.0], 1000.0, 200.0, 5.0))
    return rfppo.Scenario(flat, [2000.0, 2000.0, 500.0], [25000.0, 25000.0, 500.0], [th]).to_dict()


def _paths(obj, prefix=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for k, v in enumerate(obj):
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))


hostile_value = st.one_of(floats_any, st.integers(-2**70, 2**70), st.text(max_size=5), st.none(), st.booleans(),
                          st.lists(floats_any, max_size=4), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
                          st.just(10**9), st.just([0.0] * 100_000))


@given(data=st.data())
def test_scenario_from_dict_mutated(flat, base_dict, data):
    d = json.loads(json.dumps(base_dict))
    paths = list(_paths(d))
    for _ in range(data.draw(st.integers(1, 4))):
        path = data.draw(st.sampled_from(paths))
        parent = d
        try:
            for key in path[:-1]:
                parent = parent[key]
            if data.draw(st.booleans()) and isinstance(parent, dict):
                parent.pop(path[-1], None)  # a missing key
            else:
                parent[path[-1]] = data.draw(hostile_value)  # a wrong type or value
        except (KeyError, IndexError, TypeError):
            continue
    try:
        s = rfppo.Scenario.from_dict(d, flat)
    except DOCUMENTED as err:
        assert str(err)
        return
    assert np.isfinite(s.start).all() and np.isfinite(s.goal).all()
    # a scenario that validates also flies (or fails with a documented error)
    flight = rfppo.simulate(s, rfppo.IFDSController(), max_steps=50)
    assert np.isfinite(flight.positions).all()


@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode("latin-1"))))
def test_scenario_from_json_garbage(flat, text):
    try:
        rfppo.Scenario.from_json(text, flat)
    except DOCUMENTED as err:
        assert str(err)


@given(n=st.sampled_from([10_001, 50_000]))
def test_absurd_threat_counts_are_refused(flat, n):
    th = rfppo.Threat([10000.0, 10000.0, 500.0], [3000.0] * 3)
    with pytest.raises(ValueError, match="limit"):
        rfppo.Scenario(flat, [2000.0, 2000.0, 500.0], [25000.0, 25000.0, 500.0], [th] * n)


def test_absurd_step_limits_are_refused(flat):
    with pytest.raises(ValueError, match="max_steps|step"):
        rfppo.Scenario(flat, [2000.0, 2000.0, 500.0], [25000.0, 25000.0, 500.0], max_steps=10**12)


# ---------------------------------------------------------------------- the environment


@pytest.fixture(scope="module")
def venv():
    return TFTAVectorEnv(3, key_points=False)


@given(actions=hnp.arrays(np.float64, st.sampled_from([(3, 4), (3, 3), (4, 4), (3,), (12,), (3, 4, 1)]),
                          elements=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                                             st.sampled_from([1e300, -1e300]))),
       steps=st.integers(1, 5))
def test_env_step_actions(venv, actions, steps):
    venv.reset(seed=1)
    for _ in range(steps):
        try:
            obs, reward, term, trunc, info = venv.step(actions)
        except DOCUMENTED as err:
            assert str(err)
            return
        assert np.isfinite(obs).all() and np.isfinite(reward).all()


env_key_values = st.dictionaries(
    st.sampled_from(["w_h", "chi", "progress_weight", "alpha", "k", "good_climb_deg", "goal_reward", "crash_reward",
                     "action_rho", "action_theta_span", "threat_slots", "threat_scale_m", "profile_ahead_m",
                     "key_distances_m", "sensor_range_m", "dropout", "goal_radius_m", "max_steps", "route_length_m",
                     "threat_groups", "min_threats_per_group", "max_threats_per_group", "num_threads",
                     "step_cost", "turn_weight", "no_such_key"]),
    hostile_value, max_size=3)


@given(cfg=env_key_values)
def test_env_configs(cfg):
    try:
        env = TFTAVectorEnv(2, key_points=False, **cfg)
        obs, _ = env.reset(seed=3)
        obs, reward, *_ = env.step(np.zeros((2, 4), np.float32))
    except DOCUMENTED as err:
        assert str(err)
        return
    assert np.isfinite(obs).all() and np.isfinite(reward).all()


# ---------------------------------------------------------------------- MD-RRT*


@pytest.fixture(scope="module")
def planner(flat):
    return rfppo.MdRrtStar(flat, seed=1)


point_any = st.one_of(vec3_any, st.tuples(st.floats(-1e5, 1e5), st.floats(-1e5, 1e5), st.floats(-1e4, 1e4)).map(list))


@given(start=point_any, goal=point_any, time_limit=st.one_of(floats_any, st.just(0.05)),
       iterations=st.integers(-5, 300))
def test_planner_plan_degenerate(planner, start, goal, time_limit, iterations):
    try:
        plan = planner.plan(start, goal, time_limit=time_limit, max_iterations=iterations)
    except DOCUMENTED as err:
        assert str(err)
        return
    assert np.isfinite(plan.positions).all()


@given(pos=point_any, goal=point_any, heading=floats_any, climb=floats_any, iterations=st.integers(-5, 300))
def test_planner_reachable_degenerate(planner, pos, goal, heading, climb, iterations):
    try:
        ok, fail_step = planner.reachable((pos, heading, climb), goal, max_iterations=iterations, time_limit=0.05)
    except DOCUMENTED as err:
        assert str(err)
        return
    assert isinstance(ok, bool) and math.isfinite(fail_step) and fail_step >= 0


# ---------------------------------------------------------------------- checkpoints


def corrupted(original: bytes, kind: str, where: float, junk: bytes) -> bytearray:
    """`original` truncated at `where`, overwritten there with `junk`, replaced by it, or emptied."""
    data = bytearray(original)
    if kind == "truncate":
        return data[: int(len(data) * where)]
    if kind == "flip":
        k = min(int(where * len(data)), len(data) - len(junk) - 1)
        data[k:k + len(junk)] = junk
        return data
    return bytearray(junk) if kind == "random" else bytearray()


@pytest.fixture(scope="module")
def checkpoint_bytes(tmp_path_factory):
    out = tmp_path_factory.mktemp("ckpt")
    cfg = train.make_config("pendulum", num_envs=2, num_steps=64, num_minibatches=2, total_steps=128)
    train.Trainer(cfg, out).train(progress=False)
    return (out / "checkpoint.safetensors").read_bytes()


@given(kind=st.sampled_from(["truncate", "flip", "random", "empty"]), where=st.floats(0.0, 1.0),
       junk=st.binary(min_size=0, max_size=64))
def test_corrupt_checkpoints(tmp_path_factory, checkpoint_bytes, kind, where, junk):
    data = corrupted(checkpoint_bytes, kind, where, junk)
    path = tmp_path_factory.mktemp("c") / "checkpoint.safetensors"
    path.write_bytes(bytes(data))
    try:
        payload = train.load_checkpoint(path)
        rfppo.PolicyController  # noqa: B018 - loading is what is fuzzed; a loadable file must also restore
        train.Trainer(train.saved_config(payload["config"]), path.parent / "resumed", resume=payload)
    except DOCUMENTED as err:
        assert str(err)


@given(kind=st.sampled_from(["truncate", "flip", "random", "empty"]), where=st.floats(0.0, 1.0),
       junk=st.binary(min_size=0, max_size=64))
def test_corrupt_policy_files(tmp_path_factory, kind, where, junk):
    """The C++ policy-file reader behind PolicyController and rfppo-plan, on damaged files."""
    from rfppo.policy import shipped_policy_path

    data = corrupted(pathlib.Path(shipped_policy_path()).read_bytes(), kind, where, junk)
    path = tmp_path_factory.mktemp("p") / "policy.safetensors"
    path.write_bytes(bytes(data))
    try:
        controller = rfppo.PolicyController.load(path)
        assert np.all(np.isfinite(controller.action(np.zeros(controller.policy.observation_size, np.float32))))
    except DOCUMENTED as err:
        assert str(err)


@given(version=st.sampled_from(["rfppo-checkpoint/2", "rfppo-checkpoint/4", None, 7]),
       drop=st.sampled_from([None, "actor", "optimizer", "obs_rms", "config"]))
def test_foreign_checkpoint_versions(tmp_path_factory, checkpoint_bytes, version, drop):
    import json

    from safetensors.numpy import load, save

    from rfppo import checkpoint

    source = tmp_path_factory.mktemp("s") / "checkpoint.safetensors"
    source.write_bytes(checkpoint_bytes)
    from safetensors import safe_open

    with safe_open(str(source), framework="numpy") as fh:
        metadata = dict(fh.metadata())
    document = json.loads(metadata["payload"])
    if drop:
        document.pop(drop)
    metadata["payload"] = json.dumps(document)
    if version is not None:
        metadata["format"] = str(version)
    path = tmp_path_factory.mktemp("v") / "checkpoint.safetensors"
    path.write_bytes(save(load(checkpoint_bytes), metadata=metadata))
    try:
        p = checkpoint.load_checkpoint(path)
        train.Trainer(train.saved_config(p["config"]), path.parent / "r", resume=p)
    except DOCUMENTED as err:
        assert str(err)
        return
    assert version is None and drop is None


# ---------------------------------------------------------------------- rfppo-plan's command line

PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")
FLAGS = ["--start", "--goal", "--metric", "--agl", "--threats", "--time-limit", "--seed", "--band",
         "--min-clearance", "--speed", "--resolution", "--out", "-h", "--bogus"]
VALUES = ["1.17,42.05,500", "1.15,42.2,500", "0,0,0", "nan,1,2", "1e999,0,0", "1,2", "", "-1", "0", "1e308",
          "abc", "0.05", "450,550", "550,450", "-5", "2147483648", "/nonexistent.json", "--"]


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
@settings(max_examples=1000 if LONG else 15)
@given(args=st.lists(st.one_of(st.sampled_from(FLAGS), st.sampled_from(VALUES), st.text(max_size=8)), max_size=10),
       dem=st.sampled_from(["good", "missing", "garbage", "none"]), threats=st.sampled_from([None, "bad", "nan"]))
def test_rfppo_plan_command_line(tmp_path_factory, args, dem, threats):
    tmp = tmp_path_factory.mktemp("plan")
    argv = [PLAN]
    if dem == "good":
        argv.append(str(SMALL_DEM))
    elif dem == "missing":
        argv.append(str(tmp / "missing.tif"))
    elif dem == "garbage":
        (tmp / "g.tif").write_bytes(b"\x00\x01garbage")
        argv.append(str(tmp / "g.tif"))
    if threats:
        path = tmp / "threats.json"
        path.write_text("[{" if threats == "bad" else json.dumps([{"center": [0, 0, 0], "semi_axes": [float("nan")] * 3}]).replace("NaN", "NaN"))
        argv += ["--threats", str(path)]
    argv += [a.replace("\x00", "") for a in args]
    argv += ["--time-limit", "0.05"] if "--time-limit" not in args else []
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=60, cwd=tmp)
    assert proc.returncode >= 0, f"rfppo-plan died by signal {-proc.returncode}: {argv}\n{proc.stderr}"
    if proc.returncode != 0:
        assert proc.stderr.strip(), f"no message for exit {proc.returncode}: {argv}"


# ---------------------------------------------------------------------- limits that protect the machine


def test_a_dem_too_large_for_memory_is_refused_up_front(tmp_path):
    # A header claiming 300 000 x 300 000 cells (about 0.8 TB to read): refused before reading.
    path = tmp_path / "huge.asc"
    path.write_text("ncols 300000\nnrows 300000\nxllcorner 1.0\nyllcorner 42.0\ncellsize 0.00001\n"
                    "NODATA_value -9999\n1 2 3\n")
    path.with_suffix(".prj").write_text('GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],'
                                        'PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]]')
    with pytest.raises(ValueError, match="MiB, more than half of this machine's memory"):
        rfppo.Terrain.load(path)


def test_time_limits_of_zero_are_refused(flat):
    planner = rfppo.MdRrtStar(flat)
    with pytest.raises(ValueError, match="time_limit > 0"):
        planner.plan([2000.0, 2000.0, 500.0], [25000.0, 25000.0, 500.0], time_limit=0.0)
    with pytest.raises(ValueError, match="time_limit"):
        rfppo.GlobalRRTController(time_limit=0.0)
    with pytest.raises(ValueError, match="max_iterations"):
        planner.reachable(([2000.0, 2000.0, 500.0], 0.0, 0.0), [25000.0, 25000.0, 500.0], max_iterations=0,
                          time_limit=0.0)
    if PLAN is not None:
        proc = subprocess.run([PLAN, str(SMALL_DEM), "--start", "1.17,42.01,500", "--goal", "1.5,42.05,500",
                               "--time-limit", "0"], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2 and "--time-limit must lie in" in proc.stderr


# ---------------------------------------------------------------------- bugs the long runs found (regressions)


def test_found_denormal_resolution():
    with pytest.raises(ValueError, match="resolution must lie in"):
        rfppo.Terrain.from_array(np.zeros((2, 2)), 5e-324)


def test_found_reward_weight_that_overflows_float32():
    with pytest.raises(ValueError, match="env config .w_h. must lie in"):
        TFTAVectorEnv(2, key_points=False, w_h=3.407935252609121e38)


def test_found_start_equal_to_goal(planner):
    with pytest.raises(ValueError, match="within the goal radius"):
        planner.plan([5000.0, 5000.0, 500.0], [5000.0, 5000.0, 500.0], time_limit=0.05)
    assert planner.reachable(([5000.0, 5000.0, 500.0], 0.0, 0.0), [5000.0, 5000.0, 500.0]) == (True, 0.0)


def test_found_goal_above_the_ceiling(planner):
    with pytest.raises(ValueError, match="ceiling"):
        planner.reachable(([0.0, 0.0, 0.0], 0.0, 0.0), [0.0, 0.0, 1.3407807929942597e154], max_iterations=1,
                          time_limit=0.05)


def test_found_absurd_cruise_speed(flat):
    with pytest.raises(ValueError, match="cruise speed"):
        rfppo.Aircraft(cruise_speed_m_s=1.3407807929942597e154)


# ---------------------------------------------------------------------- suite and result files


def _suite_bytes() -> bytes:
    from rfppo import suites

    return (suites.DATA_DIR / "pyrenees-medium-transport.json.gz").read_bytes()


@given(edits=st.lists(st.tuples(st.integers(0, 10**9), st.integers(0, 255), st.sampled_from(["set", "cut", "dup"])),
                      min_size=1, max_size=6),
       layer=st.sampled_from(["compressed", "json"]))
def test_suite_and_result_readers_load_or_refuse_any_corruption(tmp_path_factory, edits, layer):
    """A suite (or a result file: the same bounded reader) with bytes changed, cut or repeated,
    in the gzip stream or in its JSON: it loads, or is refused with a ValueError naming the file."""
    import gzip

    from rfppo import suites

    raw = _suite_bytes() if layer == "compressed" else bytearray(gzip.decompress(_suite_bytes()))
    data = bytearray(raw)
    for at, value, how in edits:
        k = at % max(len(data), 1)
        if how == "set" and data:
            data[k] = value
        elif how == "cut":
            del data[k:k + 1 + value]
        else:
            data[k:k] = data[k:k + 1 + value]
    folder = tmp_path_factory.mktemp("suite")
    path = folder / "corrupt.json.gz"
    path.write_bytes(bytes(data) if layer == "compressed" else gzip.compress(bytes(data)))
    for reader in (suites.load_suite, suites.load_result):
        try:
            reader(str(path))
        except ValueError as err:
            assert "corrupt.json.gz" in str(err), err
