"""Hostile input, second round (issue 35), the Python side: suite names and terrain paths that
reach outside their folders, gzip bombs, documents of the wrong shape, misleading checkpoint
messages, counters and config.yaml edits that --resume would have trusted, and the staging
folders a killed rfppo-eval leaves. Every refusal is one line naming the file and the value."""

import dataclasses
import gzip
import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
import zlib
from pathlib import Path

import pytest

import rfppo
from rfppo import checkpoint, evaluation, paper_figures, safe_io, suites, train
from rfppo.envs import ENV_ID

SEEDS = (1_000_000, 1_000_001)


@pytest.fixture(scope="module")
def scenario_dicts(pyrenees):
    return [rfppo.Scenario.paper(s, pyrenees).to_dict() for s in SEEDS]


def suite_doc(scenario_dicts, **fields):
    doc = {"format": suites.SUITE_FORMAT, "name": "small", "description": "two test seeds",
           "terrain": {"files": [], "note": "the bundled map"}, "generator": {}, "scenarios": scenario_dicts}
    doc.update(fields)
    return doc


def write_json(path: Path, value) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = json.dumps(value).encode()
    path.write_bytes(gzip.compress(raw) if path.name.endswith(".gz") else raw)
    return path


def eval_fails(capsys, args, *words):
    """rfppo-eval refuses with one line 'rfppo-eval: error: ...' holding every word (no traceback)."""
    code = evaluation.main([*args, "--quiet", "--no-html"])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.startswith("rfppo-eval: error: ") and "\n" not in err, err
    for word in words:
        assert word in err, (word, err)
    return err


# ---------------------------------------------------------------------- item 3: paths


@pytest.mark.parametrize("name", ["ABS", "../escaped", "nodir/sub", ".", "..", "a\0b", "x" * 200, "", ".hidden",
                                  "semi;colon"])
def test_a_suite_name_that_is_not_a_plain_file_name_is_refused_before_flying(tmp_path, capsys, scenario_dicts, name):
    if name == "ABS":
        name = str(tmp_path / "escaped")
    path = write_json(tmp_path / "suites" / "s.json", suite_doc(scenario_dicts, name=name))
    out = tmp_path / "out"
    err = eval_fails(capsys, ["--suite", str(path), "--planners", "ifds", "--out", str(out)],
                     str(path), "not a plain file name")
    assert repr(name)[:40] in err
    assert not out.exists() and not list(tmp_path.glob("escaped*")) and not (tmp_path / "nodir").exists()
    with pytest.raises(ValueError, match="the suite name"):
        suites.load_suite(str(path))


def test_a_result_file_name_is_checked_to_stay_inside_out(tmp_path):
    suite = suites.Suite("../up", "", [], "", [{}], {}, "0" * 64, tmp_path)  # built around load_suite's check
    with pytest.raises(ValueError, match="not a plain file name"):
        suites.result_file_name(suite, "ifds")
    assert safe_io.path_inside(tmp_path, "small.ifds.json") == tmp_path / "small.ifds.json"
    with pytest.raises(ValueError, match="outside"):
        safe_io.path_inside(tmp_path, "../small.ifds.json")


def test_terrain_files_are_plain_names_beside_the_suite_unless_outside_paths_are_allowed(tmp_path, capsys,
                                                                                         scenario_dicts):
    tif = suites.DATA_DIR / "srtm3_n43e007_maritime_alps.tif"
    (tmp_path / "elsewhere").mkdir()
    shutil.copy(tif, tmp_path / "elsewhere" / "alps.tif")
    (tmp_path / "suites").mkdir()
    shutil.copy(tif, tmp_path / "suites" / "beside.tif")
    beside = write_json(tmp_path / "suites" / "ok.json", suite_doc(scenario_dicts, terrain={"files": ["beside.tif"],
                                                                                            "note": ""}))
    assert suites.load_suite(str(beside)).terrain_paths() == [tmp_path / "suites" / "beside.tif"]
    for name in ("../elsewhere/alps.tif", str(tmp_path / "elsewhere" / "alps.tif"), "/etc/passwd"):
        path = write_json(tmp_path / "suites" / "s.json", suite_doc(scenario_dicts, terrain={"files": [name],
                                                                                            "note": ""}))
        eval_fails(capsys, ["--suite", str(path), "--planners", "ifds", "--out", str(tmp_path / "out")],
                   str(path), "terrain file 0", repr(name)[:60], "not a plain file name")
        if name != "/etc/passwd":
            allowed = suites.load_suite(str(path), allow_outside_paths=True)
            assert allowed.terrain_paths()[0].resolve() == (tmp_path / "elsewhere" / "alps.tif").resolve()
    # with the flag the path is taken (and the bundled map's scenarios are then off this terrain's map)
    path = write_json(tmp_path / "suites" / "s.json", suite_doc(scenario_dicts, terrain={"files": [
        "../elsewhere/alps.tif"], "note": ""}))
    err = eval_fails(capsys, ["--suite", str(path), "--allow-outside-paths", "--planners", "ifds",
                              "--out", str(tmp_path / "out")])
    assert "plain file name" not in err and not (tmp_path / "out").exists()


# ---------------------------------------------------------------------- item 4: bombs


def gzip_bomb(path: Path, filler: bytes, mib: int = 200) -> Path:
    """`mib` MiB of `filler` in one gzip member, a few hundred kilobytes on disk."""
    packer = zlib.compressobj(9, zlib.DEFLATED, 16 + zlib.MAX_WBITS)
    chunk = filler * (2**20 // len(filler))
    path.write_bytes(b"".join([packer.compress(chunk) for _ in range(mib)] + [packer.flush()]))
    return path


@pytest.mark.parametrize("filler", [b" ", b"["])
def test_a_gzip_bomb_is_refused_fast(tmp_path, filler):
    bomb = gzip_bomb(tmp_path / "bomb.json.gz", filler)
    assert bomb.stat().st_size < 2**20
    for load in (suites.load_suite, suites.load_result):
        t0 = time.perf_counter()
        with pytest.raises(ValueError, match=r"bomb.json.gz' decompresses to more than the 32 MiB"):
            load(str(bomb))
        assert time.perf_counter() - t0 < 5.0


PEAK_SCRIPT = textwrap.dedent("""
    import resource, sys, time
    from rfppo import evaluation, suites
    t0 = time.perf_counter()  # the refusal's own time (the imports before it are not the reader's)
    if sys.argv[1] == "suite":
        try:
            suites.load_suite(sys.argv[2])
        except ValueError as err:
            print("refused:", err)
    else:
        print("exit", evaluation.main(["--compare", sys.argv[2]]))
    print("seconds", time.perf_counter() - t0)
    try:  # this process's own peak (VmHWM): ru_maxrss keeps the parent's across fork and exec
        with open("/proc/self/status") as fh:
            print("peak_kib", next(int(l.split()[1]) for l in fh if l.startswith("VmHWM:")))
    except OSError:
        print("peak_kib", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
""")


@pytest.mark.parametrize("how", ["suite", "compare"])
def test_a_gzip_bomb_is_refused_in_little_memory(tmp_path, how):
    """Measured in a child process of its own, as its VmHWM: on Linux ru_maxrss (RUSAGE_SELF in
    the child, RUSAGE_CHILDREN here) carries the forking process's peak across exec, so after
    the training tests it would report this pytest process's size, not the child's."""
    bomb = gzip_bomb(tmp_path / "bomb.json.gz", b"\0")
    proc = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, how, str(bomb)], capture_output=True, text=True,
                          timeout=60, env=os.environ.copy())
    lines = proc.stdout.strip().splitlines()
    assert proc.returncode == 0 and lines, proc.stderr
    peak_mib = int(lines[-1].split()[1]) / 1024
    elapsed = float(lines[-2].split()[1])
    assert peak_mib < 300, (peak_mib, proc.stdout)
    assert elapsed < 5.0
    if how == "suite":
        assert lines[0].startswith("refused:") and "decompresses to more than" in lines[0]
    else:
        assert lines[0] == "exit 2"
        err = proc.stderr.strip()
        assert err.startswith("rfppo-eval: error: ") and "\n" not in err and str(bomb) in err
    print(f"{how}: peak {peak_mib:.0f} MiB, {elapsed:.2f} s (with the interpreter's start)")


def test_a_plain_json_file_is_capped_before_it_is_read(tmp_path):
    big = tmp_path / "big.json"
    with open(big, "wb") as fh:
        fh.truncate(safe_io.MAX_RAW_BYTES + 1)  # sparse: nothing to write, but too big to be read
    t0 = time.perf_counter()
    for load in (suites.load_suite, suites.load_result):
        with pytest.raises(ValueError, match=r"big.json' is 33554433 bytes, more than the 32 MiB"):
            load(str(big))
    assert time.perf_counter() - t0 < 1.0


def test_a_document_of_too_many_values_is_refused_before_it_is_parsed(tmp_path):
    """Within the byte caps the parsed objects are what costs (half a million one-key objects,
    a million values, peak at about 200 MiB); more values than MAX_JSON_VALUES are refused unparsed."""
    many = tmp_path / "many.json.gz"
    many.write_bytes(gzip.compress(b'{"format": "rfppo-suite/1", "scenarios": [' + b",".join([b"{}"] * 600_000) + b"]}"))
    for load in (suites.load_suite, suites.load_result):
        with pytest.raises(ValueError, match=r"many.json.gz' holds about 1200002 JSON values, more than the 1000000"):
            load(str(many))


def test_a_truncated_gz_is_one_clear_error(tmp_path, capsys, scenario_dicts):
    good = write_json(tmp_path / "good.json.gz", suite_doc(scenario_dicts)).read_bytes()
    cut = tmp_path / "cut.json.gz"
    cut.write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match="cut.json.gz' is a truncated gzip file"):
        suites.load_suite(str(cut))
    eval_fails(capsys, ["--suite", str(cut), "--planners", "ifds", "--out", str(tmp_path / "o")], str(cut), "truncated")
    eval_fails(capsys, ["--compare", str(cut)], str(cut), "truncated")


# ---------------------------------------------------------------------- item 9: one line, not a traceback


@pytest.mark.parametrize("content, words", [
    ([1, 2], ["holds a JSON list, not an object"]),
    ("a suite", ["holds a JSON str, not an object"]),
    ({"terrain": {"files": [5], "note": ""}}, ["terrain file 0 must be a string, got int 5"]),
    ({"terrain": "flat"}, ["the field 'terrain' must be dict"]),
    ({"name": 7}, ["the field 'name' must be str"]),
    ({"scenarios": {"a": 1}}, ["the field 'scenarios' must be list"]),
    ({"scenarios": [3]}, ["scenario 0 is a int, not an object"]),
    ({"description": None}, ["the field 'description' must be str"]),
])
def test_a_suite_of_the_wrong_shape_is_one_line(tmp_path, capsys, scenario_dicts, content, words):
    value = suite_doc(scenario_dicts, **content) if isinstance(content, dict) else content
    path = write_json(tmp_path / "s.json.gz", value)
    eval_fails(capsys, ["--suite", str(path), "--planners", "ifds", "--out", str(tmp_path / "o")], str(path), *words)


def result_doc():
    row = {"index": 0, "seed": 1, "status": "reached_goal", "reached_goal": True, "terrain_collision": False,
           "threat_collision": False, **{k: 1.0 for k in evaluation.METRIC_KEYS}}
    return {"format": suites.RESULT_FORMAT, "suite": "small", "suite_sha256": "0" * 64, "planner": "ifds",
            "versions": {"rfppo": "0.1.0"}, "aggregate": evaluation.aggregate([row]), "runs": [row]}


def _edited(**changes):
    doc = result_doc()
    for key, value in changes.items():
        target = doc
        *parents, last = key.split(".")
        for p in parents:
            target = target[p]
        if value is KeyError:
            del target[last]
        else:
            target[last] = value
    return doc


@pytest.mark.parametrize("doc, words", [
    ([result_doc()], ["holds a JSON list, not an object"]),
    (_edited(aggregate=KeyError), ["lacks the field 'aggregate'"]),
    (_edited(runs=5), ["the field 'runs' must be list, got int"]),
    (_edited(runs=[5]), ["run 0 is a int"]),
    (_edited(**{"aggregate.success_rate": "all"}), ["'aggregate.success_rate' must be int or float"]),
    (_edited(**{"aggregate.smoothness": KeyError}), ["lacks the field 'aggregate.smoothness'"]),
    (_edited(**{"aggregate.smoothness.mean": [1]}), ["'aggregate.smoothness.mean' must be int or float"]),
    (_edited(**{"aggregate.threat_collisions": 1.5}), ["'aggregate.threat_collisions' must be int"]),
    (_edited(suite_sha256=None), ["'suite_sha256' must be str"]),
    (_edited(planner="a|b\n"), ["the planner", "not a plain file name"]),
    (_edited(versions=[]), ["'versions' must be dict"]),
    (_edited(**{"versions.rfppo": "1 | x"}), ["'versions.rfppo' is not a version"]),
])
def test_compare_refuses_a_result_of_the_wrong_shape_in_one_line(tmp_path, capsys, doc, words):
    good = write_json(tmp_path / "good.json", result_doc())
    assert evaluation.main(["--compare", str(good)]) == 0
    assert "| small | ifds | 1 |" in capsys.readouterr().out
    bad = write_json(tmp_path / "bad.json", doc)
    eval_fails(capsys, ["--compare", str(good), str(bad)], str(bad), *words)


def test_deeply_nested_scenarios_are_a_value_error(pyrenees):
    for text in ("[" * 100_000, '{"a": ' * 100_000, '{"start": ' + "[" * 500 + "]" * 500 + "}"):
        with pytest.raises(ValueError, match="nests arrays or objects deeper"):
            rfppo.Scenario.from_json(text, pyrenees)
    deep: list = []
    for _ in range(100_000):
        deep = [deep]
    base = rfppo.Scenario.paper(SEEDS[0], pyrenees).to_dict()
    for junk in ({**base, "threats": [deep]}, {**base, "start": deep}, {**base, "field": {"x": deep}}):
        with pytest.raises(ValueError, match="the scenario nests arrays or objects deeper"):
            rfppo.Scenario.from_dict(junk, pyrenees)
    with pytest.raises(ValueError, match="bad value"):  # an overflow, not a traceback
        rfppo.Scenario.from_dict({**base, "max_steps": float("inf")}, pyrenees)


# ---------------------------------------------------------------------- item 10: messages that mislead


def _safetensors_bytes(header: bytes, length: int | None = None) -> bytes:
    return (len(header) if length is None else length).to_bytes(8, "little") + header


@pytest.mark.parametrize("content, words", [
    (_safetensors_bytes(b"[" + b" " * 126 + b"]"), ["corrupt safetensors file", "does not start with '{'"]),
    (_safetensors_bytes(b"[" + b" " * 638 + b"]"), ["corrupt safetensors file", "does not start with '{'"]),
    (_safetensors_bytes(b'{"a": ' + b" " * 200, ), ["corrupt safetensors file", "header is not a valid JSON object"]),
    (_safetensors_bytes(b"{}", length=10_000), ["header length field says 10000 bytes but 2 follow"]),
    (_safetensors_bytes(b'{"t": {"dtype": "F32", "shape": [1000], "data_offsets": [0, 4000]}}'),
     ["corrupt safetensors file", "tensors do not fit"]),
    (b"hello", ["5 bytes, too short for a safetensors file"]),
])
def test_a_corrupt_checkpoint_says_what_is_wrong_and_only_a_pickle_is_called_one(tmp_path, content, words):
    path = tmp_path / "checkpoint.safetensors"
    path.write_bytes(content)
    with pytest.raises(ValueError) as err:
        checkpoint.load_checkpoint(path)
    message = str(err.value)
    assert "pickle" not in message and str(path) in message and "not a readable checkpoint" in message, message
    for word in words:
        assert word in message, message
    for pickle_like in (b"\x80\x04\x95" + bytes(20), b"PK\x03\x04" + bytes(20)):
        path.write_bytes(pickle_like)
        with pytest.raises(ValueError, match="old pickle format"):
            checkpoint.load_checkpoint(path)


@pytest.mark.parametrize("payload, words", [
    ({"config": []}, ["the field 'config' is a list"]),
    ({"config": {"env_id": ENV_ID}}, ["the policy lacks the field 'obs_rms'"]),
    ({"config": {"env_id": ENV_ID}, "obs_rms": {"mean": [0.0], "var": [1.0]}, "actor": {"body.x.weight": 1}},
     ["the policy's fields do not fit"]),
    ({"config": {"env_id": ENV_ID, "env_config": {"bogus": 1}}, "obs_rms": {}, "actor": {}}, ["bogus"]),
])
def test_a_checkpoint_whose_policy_does_not_fit_is_one_value_error(payload, words):
    from rfppo.policy_file import policy_from_checkpoint

    with pytest.raises(ValueError) as err:
        policy_from_checkpoint(payload, "some.safetensors")
    assert "'some.safetensors'" in str(err.value) and "\n" not in str(err.value)
    for word in words:
        assert word in str(err.value)


def test_no_scenarios_is_said_as_such(tmp_path, capsys, scenario_dicts):
    suite = write_json(tmp_path / "empty.json", suite_doc(scenario_dicts, scenarios=[]))
    eval_fails(capsys, ["--suite", str(suite), "--planners", "ifds", "--out", str(tmp_path / "o")], str(suite),
               "holds no scenarios")
    listed = write_json(tmp_path / "none.json", [])
    err = eval_fails(capsys, ["--scenario-file", str(listed), "--planners", "ifds", "--out", str(tmp_path / "o")],
                     str(listed), "holds no scenarios")
    assert "--figure-scenario" not in err


# ---------------------------------------------------------------------- resume: counters, config.yaml, messages


def tiny_run(folder: Path) -> tuple[train.TrainConfig, dict]:
    """A run folder as rfppo-train leaves it before its first update: config.yaml and checkpoint."""
    cfg = train.make_config("pendulum", total_steps=2 * 2 * 64, num_envs=2, num_steps=64, num_minibatches=2,
                            checkpoint_every=1)
    payload = train.Trainer(cfg, folder).payload()
    checkpoint.save_checkpoint(folder / train.CHECKPOINT_FILE, payload)
    train.write_config(cfg, folder)
    return cfg, payload


def resume_fails(capsys, folder: Path, *words):
    code = train.main(["--resume", str(folder), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.startswith("rfppo-train: error: ") and "\n" not in err, err
    for word in words:
        assert word in err, (word, err)


@pytest.mark.parametrize("field, value", [("update", -5), ("global_step", -128), ("update", 1.5), ("update", True),
                                          ("episodes", -1), ("obs_dim", 0)])
def test_checkpoint_counters_are_checked_on_load(tmp_path, capsys, field, value):
    _, payload = tiny_run(tmp_path)
    checkpoint.save_checkpoint(tmp_path / train.CHECKPOINT_FILE, {**payload, field: value})
    with pytest.raises(ValueError, match=f"the field '{field}' must be an integer >= "):
        checkpoint.load_checkpoint(tmp_path)
    resume_fails(capsys, tmp_path, str(tmp_path / train.CHECKPOINT_FILE), f"'{field}'")


def test_counters_that_disagree_with_the_batch_size_are_refused(tmp_path, capsys):
    _, payload = tiny_run(tmp_path)
    checkpoint.save_checkpoint(tmp_path / train.CHECKPOINT_FILE, {**payload, "update": 3, "global_step": 5})
    resume_fails(capsys, tmp_path, str(tmp_path / train.CHECKPOINT_FILE), "'global_step' (5)", "'update' (3)")
    assert not (tmp_path / "progress.jsonl").exists()  # nothing trained


def test_resume_refuses_an_edited_config_yaml_instead_of_overwriting_it(tmp_path, capsys):
    tiny_run(tmp_path)
    config = tmp_path / "config.yaml"
    edited = config.read_text().replace("lr_actor: 0.001", "lr_actor: 0.5").replace("seed: 0", "seed: 9")
    assert edited != config.read_text()
    config.write_text(edited)
    resume_fails(capsys, tmp_path, str(config), str(tmp_path / train.CHECKPOINT_FILE), "lr_actor: 0.5 there, 0.001",
                 "seed: 9 there, 0")
    assert config.read_text() == edited  # not rewritten
    config.write_text(edited.replace("lr_actor: 0.5", "lr_actor: 0.001").replace("seed: 9", "seed: 0")
                      .replace("total_steps: 256", "total_steps: 999"))
    resume_fails(capsys, tmp_path, "total_steps: 999 there, 256", "--total-steps")


@pytest.mark.parametrize("change, words", [
    (lambda p: {**p, "config": {**p["config"], "bogus": 1}}, ["this rfppo does not know: bogus"]),
    (lambda p: {**p, "config": {**p["config"], "num_envs": "many"}}, ["'num_envs' must be an integer"]),
    (lambda p: {**p, "obs_rms": {**p["obs_rms"], "mean": p["obs_rms"]["mean"][:1]}}, ["'obs_rms'", "shape"]),
    (lambda p: {**p, "obs_rms": {"var": p["obs_rms"]["var"]}}, ["'obs_rms' lacks the key 'mean'"]),
    (lambda p: {**p, "rng": {"numpy": 3}}, ["'rng'"]),
    (lambda p: {**p, "history": [1, 2]}, ["'history'"]),
    (lambda p: {**p, "env_state": {"kind": "rfppo"}}, ["'env_state'"]),
    (lambda p: {**p, "actor": {}}, ["actor, critic, optimizer do not fit"]),
])
def test_resume_errors_name_the_file_and_the_setting(tmp_path, capsys, change, words):
    _, payload = tiny_run(tmp_path)
    checkpoint.save_checkpoint(tmp_path / train.CHECKPOINT_FILE, change(payload))
    resume_fails(capsys, tmp_path, str(tmp_path / train.CHECKPOINT_FILE), *words)


# ---------------------------------------------------------------------- item 11a: staging folders


def test_a_killed_runs_staging_folder_is_marked_incomplete_and_the_next_run_removes_it(tmp_path, monkeypatch):
    out = tmp_path / "out"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = safe_io._host()
    stale = tmp_path / f".out.incomplete.{host}.{dead.pid}.abcd1234"
    live = tmp_path / f".out.incomplete.{host}.{os.getppid()}.efgh5678"
    foreign = tmp_path / f".out.incomplete.otherhost.{dead.pid}.ijkl9012"
    for folder in (stale, live, foreign):
        folder.mkdir()
        (folder / "report.json").write_text("{}")
    seen = {}

    def write_all(folder, *args, **kwargs):  # what a kill while the figures are drawn would leave
        seen["name"], seen["files"] = folder.name, sorted(p.name for p in folder.iterdir())
        return []

    monkeypatch.setattr(paper_figures, "write_all", write_all)
    assert evaluation.main(["--planners", "ifds", "--scenarios", "1", "--out", str(out), "--quiet", "--no-html"]) == 0
    assert not stale.exists() and live.exists() and foreign.exists()
    assert seen["name"].startswith(f".out.incomplete.{host}.{os.getpid()}.")
    assert safe_io.INCOMPLETE_MARKER in seen["files"] and "report.json" not in seen["files"]
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "report.md"]  # the marker stays behind
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, foreign.name, "out"])


def test_an_unedited_run_folder_passes_the_config_yaml_check(tmp_path):
    """An unedited run folder passes the config.yaml check (the check compares values, not text)."""
    cfg, payload = tiny_run(tmp_path)
    from rfppo.train.resume_checks import check_run_config

    check_run_config(tmp_path / "config.yaml", train.saved_config(payload["config"]), "x", None)
    bigger = dataclasses.replace(cfg, total_steps=512)
    check_run_config(tmp_path / "config.yaml", bigger, "x", 512)
