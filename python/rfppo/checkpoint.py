"""Training checkpoints and policy files, in a format that cannot run code when it is read.

A checkpoint is one safetensors file (https://github.com/huggingface/safetensors): every array
of the run (weights, optimiser moments, observation statistics, random generator states, the
episodes in progress) is a named tensor, and everything else (settings, counters, the curve) is
one JSON document in the file's metadata. Reading it parses a JSON header and copies raw bytes;
nothing is unpickled, so a shared policy file can only be wrong, never hostile. The C++ side can
read the same file with a JSON parser and no Python.

The payload written and read is a plain nested dict; its arrays are stored as tensors named by
their path in the dict (``actor/body.0.weight``; a '/' in a key is written %2F), tuples come back as lists, and non-finite
floats in the JSON part are kept (as ``{"__float__": "nan"}``).

Checkpoints of the old pickle format (``rfppo-checkpoint/1`` and ``/2``, ``.pt`` files written
with ``torch.save``) are refused with the command that converts them: ``rfppo-convert-checkpoint
OLD.pt`` reads them with ``torch.load(weights_only=True)`` and an allow-list of numpy's array
reconstruction only, so the conversion cannot run code either.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from rfppo.safe_io import check_depth

CHECKPOINT_FORMAT = "rfppo-checkpoint/3"  # /3: safetensors + JSON; /2: the flat Adam state in a pickle
LEGACY_FORMATS = ("rfppo-checkpoint/1", "rfppo-checkpoint/2")
SUFFIX = ".safetensors"
REQUIRED_FIELDS = ("config", "actor", "critic", "obs_rms", "obs_dim", "act_dim", "global_step", "update")
_MAX_HEADER_BYTES = 100_000_000  # safetensors' own limit on the JSON header
_TENSOR, _FLOAT = "__tensor__", "__float__"


# ---------------------------------------------------------------------- the payload <-> file split


def _split(value: Any, path: str, tensors: dict[str, np.ndarray]) -> Any:
    """The JSON part of `value`; its arrays go into `tensors` under their path."""
    if hasattr(value, "detach") and hasattr(value, "numpy"):  # a torch tensor
        value = value.detach().cpu().numpy()
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            raise ValueError(f"checkpoint field '{path}' is an object array; only numeric arrays can be saved")
        tensors[path] = np.ascontiguousarray(value)
        return {_TENSOR: path}
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise ValueError(f"checkpoint field '{path}' has the key {key!r}; keys must be strings")
            name = key.replace("%", "%25").replace("/", "%2F")  # tensor names stay unique
            out[key] = _split(item, f"{path}/{name}" if path else name, tensors)
        return out
    if isinstance(value, (list, tuple)):
        return [_split(item, f"{path}/{k}", tensors) for k, item in enumerate(value)]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else {_FLOAT: repr(value)}
    if value is None or isinstance(value, str):
        return value
    raise ValueError(f"checkpoint field '{path}' holds a {type(value).__name__}, which a checkpoint cannot store")


def _join(value: Any, tensors: dict[str, np.ndarray], source: str) -> Any:
    """Inverse of _split: the payload with its tensors back in place."""
    if isinstance(value, dict):
        if set(value) == {_TENSOR}:
            name = value[_TENSOR]
            if name not in tensors:
                raise ValueError(f"'{source}' names the tensor '{name}', which the file does not hold")
            return tensors[name]
        if set(value) == {_FLOAT}:
            return float(value[_FLOAT])
        return {k: _join(v, tensors, source) for k, v in value.items()}
    if isinstance(value, list):
        return [_join(v, tensors, source) for v in value]
    return value


# ---------------------------------------------------------------------- writing and reading


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> None:
    """Atomic: written to a temporary file in the same folder, synced, then renamed over the target."""
    from safetensors.numpy import save

    tensors: dict[str, np.ndarray] = {}
    document = _split(payload, "", tensors)
    atomic_write_bytes(path, save(tensors, metadata={"format": CHECKPOINT_FORMAT,
                                                     "payload": json.dumps(document, allow_nan=False)}))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Writes to a temporary file in the same folder, syncs it, then renames it over `path`: a
    reader sees the old file or the new one, never a torn one."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def resolve_checkpoint_path(path: str | os.PathLike, name: str = "checkpoint") -> Path:
    """A file as given; a run folder: its ``<name>.safetensors`` (or the old ``<name>.pt``)."""
    path = Path(path)
    if path.is_dir():
        for candidate in (path / f"{name}{SUFFIX}", path / f"{name}.pt"):
            if candidate.exists():
                return candidate
        return path / f"{name}{SUFFIX}"
    return path


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """Reads and validates a checkpoint (a file, or a run folder's latest checkpoint). A missing
    file raises FileNotFoundError; a corrupt, foreign or old-format file ValueError naming the
    path and the problem (for the old format: the command that converts it). Never runs code."""
    path = resolve_checkpoint_path(path)
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint at '{path}'")
    problem = _header_problem(path)
    if problem is not None:
        raise ValueError(f"'{path}' {problem}")
    try:
        from safetensors import safe_open

        with safe_open(str(path), framework="numpy") as fh:
            metadata = fh.metadata() or {}
            tensors = {name: fh.get_tensor(name) for name in fh.keys()}
    except Exception as err:  # noqa: BLE001 - safetensors raises several kinds for a corrupt file
        raise ValueError(f"'{path}' is not a readable checkpoint: a corrupt safetensors file, its header is JSON but "
                         f"its tensors do not fit it ({type(err).__name__}: {err})") from None
    fmt = metadata.get("format")
    try:
        document = json.loads(metadata["payload"]) if "payload" in metadata else None
    except (ValueError, RecursionError) as err:
        raise ValueError(f"'{path}' is not a readable checkpoint: its metadata field 'payload' is not valid JSON "
                         f"({type(err).__name__}: {err})") from None
    if fmt != CHECKPOINT_FORMAT or not isinstance(document, dict):
        raise ValueError(f"'{path}' is not an rfppo checkpoint (format {fmt!r:.80}, expected {CHECKPOINT_FORMAT!r})")
    check_depth(document, f"checkpoint '{path}'")
    payload = _join(document, tensors, str(path))
    payload["format"] = CHECKPOINT_FORMAT
    for key in REQUIRED_FIELDS:
        if key not in payload:
            raise ValueError(f"checkpoint '{path}' lacks the field '{key}'")
    check_counters(payload, path)
    return payload


def check_counters(payload: dict[str, Any], source: str | os.PathLike) -> None:
    """The counters and sizes a run goes on from: integers, >= 0 (obs_dim and act_dim >= 1)."""
    for key, low in (("global_step", 0), ("update", 0), ("episodes", 0), ("obs_dim", 1), ("act_dim", 1)):
        if key not in payload:
            continue  # required ones were checked; episodes is optional
        value = payload[key]
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"checkpoint '{source}': the field '{key}' must be an integer >= {low}, "
                             f"got {value!r:.80}")


def _looks_like_pickle(head: bytes) -> bool:
    """torch.save's zip archive, or a pickle of protocol 2 to 5 (b'\\x80', the protocol, an opcode)."""
    if head.startswith(b"PK\x03\x04"):
        return True
    return len(head) >= 3 and head[0] == 0x80 and 2 <= head[1] <= 5 and head[2] != 0


def _header_problem(path: Path) -> str | None:
    """What is wrong with the start of a file that should be safetensors (an 8-byte little-endian
    header length, then that many bytes of a JSON object), or None when it looks right."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(8)
        if size >= 9 and fh.read(1) == b"{":
            n = int.from_bytes(head, "little")
            if n <= size - 8 and n <= _MAX_HEADER_BYTES:
                fh.seek(8)
                header = fh.read(n)
                return None if _json_object(header) else ("is not a readable checkpoint: a corrupt safetensors file, "
                                                          f"its {n}-byte header is not a valid JSON object")
    if _looks_like_pickle(head):
        return (f"is a checkpoint of the old pickle format, which can run code when it is read, so rfppo no longer "
                f"reads it. Convert it once with: rfppo-convert-checkpoint '{path}' (the converter reads tensors and "
                "plain values only)")
    if size < 9:
        return f"is not a readable checkpoint: {size} bytes, too short for a safetensors file"
    n = int.from_bytes(head, "little")
    if n > size - 8:
        return (f"is not a readable checkpoint: a corrupt safetensors file, its header length field says {n} bytes "
                f"but {size - 8} follow")
    if n > _MAX_HEADER_BYTES:
        return f"is not a readable checkpoint: its safetensors header length {n} is past the format's limit"
    return ("is not a readable checkpoint: a corrupt safetensors file, its header does not start with '{' "
            "(a safetensors header is a JSON object)")


def _json_object(raw: bytes) -> bool:
    try:
        return isinstance(json.loads(raw.decode("utf-8")), dict)
    except (ValueError, RecursionError):
        return False


# ---------------------------------------------------------------------- the old format


def _legacy_payload(path: Path) -> dict[str, Any]:
    """An old (pickle) checkpoint read without running code: torch's weights-only unpickler,
    which builds tensors, containers and numbers only, plus numpy's array reconstruction (the
    numpy random state) on an explicit allow-list."""
    import torch

    allowed = [np.ndarray, np.dtype, np.dtypes.UInt32DType, np.dtypes.Float64DType, np.dtypes.Int64DType]
    core = getattr(np, "_core", None) or np.core
    allowed.append(core.multiarray._reconstruct)
    try:
        with torch.serialization.safe_globals(allowed):
            payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - an unpickling error names what the file tried to load
        raise ValueError(f"'{path}' cannot be converted: its pickle holds more than tensors and plain values "
                         f"({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''})") from None
    if not isinstance(payload, dict) or payload.get("format") not in LEGACY_FORMATS:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise ValueError(f"'{path}' is not an old rfppo checkpoint (format {found!r}, expected one of {LEGACY_FORMATS})")
    payload = dict(payload)
    payload["format"] = CHECKPOINT_FORMAT
    rms = payload.get("obs_rms")
    if isinstance(rms, dict):
        payload["obs_rms"] = {"mean": np.asarray(rms["mean"], np.float64), "var": np.asarray(rms["var"], np.float64),
                              "count": float(rms["count"])}
    for key in REQUIRED_FIELDS:
        if key not in payload:
            raise ValueError(f"checkpoint '{path}' lacks the field '{key}'")
    return payload


def convert_legacy_checkpoint(source: str | os.PathLike, target: str | os.PathLike | None = None) -> Path:
    """Converts an old pickle checkpoint to this format (next to it by default); returns the new path."""
    source = Path(source)
    if not source.exists():
        raise FileNotFoundError(f"no checkpoint at '{source}'")
    target = Path(target) if target is not None else source.with_suffix(SUFFIX)
    if target.resolve() == source.resolve():
        raise ValueError(f"the converted checkpoint would overwrite '{source}'; give another target")
    save_checkpoint(target, _legacy_payload(source))
    load_checkpoint(target)  # what was written reads back
    return target


def convert_main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rfppo-convert-checkpoint",
                                     description="Convert old rfppo checkpoints (pickle .pt files) to the safe "
                                                 "safetensors format, without running code from them.")
    parser.add_argument("checkpoints", nargs="+", metavar="OLD.pt")
    parser.add_argument("--out", metavar="NEW", help="target file (one checkpoint only; default: OLD.safetensors)")
    args = parser.parse_args(argv)
    if args.out and len(args.checkpoints) != 1:
        print("rfppo-convert-checkpoint: error: --out takes one checkpoint", file=sys.stderr)
        return 2
    status = 0
    for source in args.checkpoints:
        try:
            print(convert_legacy_checkpoint(source, args.out))
        except (OSError, ValueError) as err:
            print(f"rfppo-convert-checkpoint: error: {err}", file=sys.stderr)
            status = 2
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(convert_main())
