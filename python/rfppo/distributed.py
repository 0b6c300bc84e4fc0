"""Ray as the engine of ``rfppo-eval --ray`` and ``rfppo-train --seeds A:B --ray``
(``pip install rfppo[ray]``; docs/distributed.md).

What goes over the wire: the terrain files' bytes and the policy file's bytes, each put into
Ray's object store once and fetched once per worker process (a worker keeps the loaded terrain
and controllers for every later batch of the same run), and the scenarios as their JSON dicts.
Nothing needs a shared file system. Each task flies a batch of scenarios with every planner and
returns one metrics row per flight; Ray retries a task whose worker died (up to
``MAX_RETRIES`` times), and the driver keeps exactly one result per batch, so a killed worker
neither loses nor doubles a scenario. A small actor counts every batch's attempts: the report
says how many batches were retried.
"""

from __future__ import annotations

import hashlib
import math
import os
import socket
import sys
import tempfile
from pathlib import Path
from typing import Any, Sequence

MAX_RETRIES = 3
# Test hook (fault injection): a batch index; the first attempt of that batch kills its own worker
# process (os._exit, as a SIGKILL would) after it started, so tests can check Ray's retry path.
FAULT_ENV = "RFPPO_RAY_KILL_FIRST_ATTEMPT_OF_BATCH"


def _ray():
    try:
        import ray
    except ImportError:
        raise RuntimeError("--ray needs Ray: pip install 'rfppo[ray]'") from None
    return ray


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """One TCP connection to host:port (ray://host:port too) before Ray's own, much longer, retries."""
    target = address.split("://", 1)[-1]
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise ValueError(f"Ray address must be HOST:PORT (or 'local'/'auto'), got {address!r}")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s):
            pass
    except OSError as err:
        raise ConnectionError(f"no Ray cluster reachable at {address} ({err})") from None


def connect(address: str | None = "local", num_cpus: int | None = None) -> str:
    """Starts a local Ray instance ('local' or None; num_cpus of this machine by default) or joins
    the cluster at `address` ('auto': the one `ray start` made on this machine). Returns what it
    joined. An unreachable address raises ConnectionError at once."""
    ray = _ray()
    if ray.is_initialized():
        return "already connected"
    kwargs = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
    if address in (None, "", "local"):
        ray.init(num_cpus=num_cpus, **kwargs)
        return f"a local Ray instance ({int(ray.cluster_resources().get('CPU', 0))} CPUs)"
    if address != "auto":
        _check_reachable(address)
    try:
        ray.init(address=address, **kwargs)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise ConnectionError(f"could not join the Ray cluster at {address} ({err})") from None
    return f"the Ray cluster at {address} ({int(ray.cluster_resources().get('CPU', 0))} CPUs)"


def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def shutdown() -> None:
    ray = _ray()
    if ray.is_initialized():
        ray.shutdown()


def _file_payload(paths: Sequence[str | os.PathLike]) -> list[tuple[str, bytes]]:
    return [(Path(p).name, Path(p).read_bytes()) for p in paths]


def _digest(files: list[tuple[str, bytes]]) -> str:
    h = hashlib.sha256()
    for name, data in files:
        h.update(name.encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


# ---------------------------------------------------------------------- worker side

_WORKER_CACHE: dict[str, Any] = {}  # per worker process: terrains and controllers by content


def _materialise(digest: str, files: list[tuple[str, bytes]]) -> list[str]:
    folder = Path(tempfile.gettempdir()) / f"rfppo-ray-{digest[:16]}-{os.getpid()}"
    folder.mkdir(exist_ok=True)
    out = []
    for name, data in files:
        path = folder / name
        if not path.exists():
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_bytes(data)
            os.replace(tmp, path)
        out.append(str(path))
    return out


def _worker_terrain(digest: str, ref_box: list):
    key = "terrain:" + digest
    if key not in _WORKER_CACHE:
        import ray

        from rfppo.terrain import Terrain

        files = ray.get(ref_box[0])
        _WORKER_CACHE[key] = Terrain.load(_materialise(digest, files)) if files else Terrain.default()
    return _WORKER_CACHE[key]


def _worker_controllers(key: str, planners: list[str], policy_box: list, options: dict) -> dict:
    if ("controllers:" + key) not in _WORKER_CACHE:
        import ray

        from rfppo.planner_registry import make_controllers

        policy = None
        if policy_box:
            files = ray.get(policy_box[0])
            policy = _materialise(key, files)[0]
        _WORKER_CACHE["controllers:" + key] = make_controllers(planners, policy, options["rrt_time_limit"],
                                                               options["aircraft"])
    return _WORKER_CACHE["controllers:" + key]


def _fly_batch(batch: int, items: list[tuple[int, dict]], terrain_digest: str, terrain_box: list,
               planners: list[str], controllers_key: str, policy_box: list, options: dict, tracker) -> tuple:
    import ray

    from rfppo.flight import simulate
    from rfppo.scenario import Scenario

    attempt = ray.get(tracker.started.remote(batch, os.getpid()))
    if attempt == 1 and os.environ.get(FAULT_ENV) == str(batch):
        os._exit(137)  # die like a killed worker: no exception, no cleanup
    terrain = _worker_terrain(terrain_digest, terrain_box)
    controllers = _worker_controllers(controllers_key, planners, policy_box, options)
    rows: dict[str, list[dict]] = {name: [] for name in planners}
    for index, data in items:
        scenario = Scenario.from_dict(data, terrain)
        for name in planners:
            flight = simulate(scenario, controllers[name])
            rows[name].append({"index": index, "seed": scenario.seed, "status": flight.status, **flight.metrics()})
    return batch, rows


class _AttemptTracker:
    """Counts the attempts of every batch (and the worker pid of the last one)."""

    def __init__(self):
        self.attempts: dict[int, int] = {}
        self.pids: dict[int, int] = {}

    def started(self, batch: int, pid: int) -> int:
        self.attempts[batch] = self.attempts.get(batch, 0) + 1
        self.pids[batch] = pid
        return self.attempts[batch]

    def report(self) -> tuple[dict[int, int], dict[int, int]]:
        return dict(self.attempts), dict(self.pids)


# ---------------------------------------------------------------------- driver side


def default_batch_size(scenarios: int, cpus: int) -> int:
    """About four batches per CPU (load balance), at most 25 scenarios each (retry cost)."""
    return max(1, min(25, math.ceil(scenarios / max(4 * cpus, 1))))


def _payloads(scenarios: Sequence, planners: Sequence[str], policy: str | None, rrt_time_limit: float,
              aircraft: str | None) -> tuple[dict, str, list, str]:
    """What every task needs besides its scenarios: (the terrain's files, their digest, the policy
    file's box or [], the key the workers cache their controllers under)."""
    ray = _ray()
    from rfppo.planner_registry import flies_policy
    from rfppo.policy_file import resolve_policy_file

    terrain = scenarios[0].terrain
    if any(s.terrain is not terrain for s in scenarios):
        raise ValueError("the Ray engine flies scenarios of one terrain per run")
    sources = [p for p in terrain.sources if p]
    if not sources or not all(os.path.isfile(p) for p in sources):
        raise ValueError("the Ray engine sends terrain files; this terrain has none on disk "
                         "(save it with Terrain.save first)")
    terrain_files = _file_payload(sources)
    # the workers' controllers are cached under the planners, their settings and the policy's bytes
    policy_box, policy_digest = [], ""
    if flies_policy(planners):
        from rfppo.policy import shipped_policy_path

        path = resolve_policy_file(policy) if policy is not None else Path(shipped_policy_path(aircraft or "paper"))
        files = _file_payload([path])
        policy_digest = _digest(files)
        policy_box = [ray.put(files)]
    key = hashlib.sha256(repr((list(planners), rrt_time_limit, aircraft, policy_digest)).encode()).hexdigest()
    return terrain_files, _digest(terrain_files), policy_box, key


def _gather(pending: list, batches: list, total: int, progress: bool) -> dict[int, dict]:
    """{batch: rows} as the tasks finish (a progress bar over scenarios on stderr)."""
    ray = _ray()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, desc="scenarios (ray)", unit="scn", file=sys.stderr)
    results: dict[int, dict] = {}
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            batch, rows = ray.get(done[0])
            if batch in results:  # cannot happen (one result per task); never count twice
                continue
            results[batch] = rows
            if bar is not None:
                bar.update(len(batches[batch]))
    finally:
        if bar is not None:
            bar.close()
    return results


def fly_rows(scenarios: Sequence, planners: Sequence[str], policy: str | None = None, rrt_time_limit: float = 1.0,
             aircraft: str | None = None, batch_size: int | None = None, progress: bool = True) -> tuple[dict, dict]:
    """Flies every scenario with every planner on the connected Ray instance: ({planner: rows in
    scenario order}, {"batches", "retried_batches", "batch_size", "workers"}). Rows are what
    build_report takes (index, seed, status and Flight.metrics())."""
    ray = _ray()
    if not ray.is_initialized():
        raise RuntimeError("connect() to Ray first")
    if not scenarios:
        raise ValueError("no scenarios to fly")
    terrain_files, terrain_digest, policy_box, key = _payloads(scenarios, planners, policy, rrt_time_limit, aircraft)
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    size = batch_size or default_batch_size(len(scenarios), cpus)
    items = [(k, s.to_dict()) for k, s in enumerate(scenarios)]
    batches = [items[i:i + size] for i in range(0, len(items), size)]
    tracker = ray.remote(num_cpus=0)(_AttemptTracker).remote()
    task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(_fly_batch)
    terrain_box = [ray.put(terrain_files)]
    options = {"rrt_time_limit": rrt_time_limit, "aircraft": aircraft}
    pending = [task.remote(b, batch, terrain_digest, terrain_box, list(planners), key, policy_box, options, tracker)
               for b, batch in enumerate(batches)]
    results = _gather(pending, batches, len(scenarios), progress)
    attempts, pids = ray.get(tracker.report.remote())
    ray.kill(tracker)
    out: dict[str, list[dict]] = {name: [] for name in planners}
    for b in range(len(batches)):
        for name in planners:
            out[name].extend(results[b][name])
    for name in planners:
        if [r["index"] for r in out[name]] != list(range(len(scenarios))):
            raise RuntimeError(f"Ray returned the scenarios of {name} incompletely or twice")
    info = {"batches": len(batches), "batch_size": size, "retried_batches": sum(n - 1 for n in attempts.values()),
            "attempts": sum(attempts.values()), "workers": len(set(pids.values())), "cpus": cpus}
    return out, info


# ---------------------------------------------------------------------- training seeds


def _train_seed(run_seed, seed: int, out_dir: str, preset: str, overrides: dict, tracker) -> dict:
    import ray

    ray.get(tracker.started.remote(seed, os.getpid()))
    return run_seed(seed, out_dir, preset, {**overrides, "torch_threads": 1})


def train_seeds(run_seed, seeds: Sequence[int], out_root: str | os.PathLike, preset: str, overrides: dict,
                progress: bool = True) -> tuple[list[dict], dict]:
    """One training run per seed as a Ray task (1 CPU each, torch on one thread), each into
    out_root/seed-N by run_seed(seed, out_dir, preset, settings) (rfppo.train.train_one_seed,
    which continues from the folder's checkpoint when a retried task finds one). Returns the
    finished runs and {"retried_runs"}."""
    ray = _ray()
    if not ray.is_initialized():
        raise RuntimeError("connect() to Ray first")
    tracker = ray.remote(num_cpus=0)(_AttemptTracker).remote()
    task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(_train_seed)
    root = Path(out_root)
    pending = [task.remote(run_seed, int(s), str(root / f"seed-{int(s)}"), preset, overrides, tracker) for s in seeds]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(pending), desc="training seeds (ray)", unit="run", file=sys.stderr)
    finished = []
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            finished.append(ray.get(done[0]))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    attempts, _ = ray.get(tracker.report.remote())
    ray.kill(tracker)
    return sorted(finished, key=lambda r: r["seed"]), {"retried_runs": sum(n - 1 for n in attempts.values())}
