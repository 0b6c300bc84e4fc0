"""Reading files that may be hostile, within stated bounds, and the staging folder rfppo-eval
writes its outputs into.

Suite files, suite result files and scenario files come from anywhere (a colleague, a web page,
a benchmark archive), so reading one must neither exhaust the machine nor end in a traceback:

- a file is read whole only up to ``MAX_RAW_BYTES`` (its size is checked before reading, and the
  read itself stops one byte past the bound, for files whose size the file system does not know);
- a ``.gz`` file is decompressed as a stream and refused as soon as it passes
  ``MAX_DECOMPRESSED_BYTES`` (a gzip "bomb" of a few hundred kilobytes can expand to gigabytes);
  a truncated or corrupt one is one ValueError naming the file;
- JSON must be UTF-8, hold at most ``MAX_JSON_VALUES`` values (counted before it is parsed: the
  parsed objects, not the text, are what a hostile document makes expensive), be at most
  ``MAX_JSON_DEPTH`` arrays or objects deep, and (unless the reader allows them) be free of NaN
  and Infinity;
- a name that becomes part of a path (a suite's name, a terrain file of a suite) must be a plain
  file name: ``plain_name``.

Every refusal is a ValueError whose message names the file and the bound (a missing file stays
FileNotFoundError).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import socket
import stat
import tempfile
import zlib
from pathlib import Path
from typing import Any

# rfppo's own files are far below these: a 100-scenario suite is 0.76 MB and about 41 000 values
# (one of 500 km routes: 34 kB and 1 400 values per scenario), a result file 1 kB and 29 values per run.
MAX_RAW_BYTES = 32 * 2**20            # bytes read of one file (plain JSON, or the compressed bytes of a .gz)
MAX_DECOMPRESSED_BYTES = 32 * 2**20   # what one .gz file may decompress to
MAX_JSON_VALUES = 1_000_000           # values in one JSON document: what its parsed objects may cost
MAX_JSON_DEPTH = 64                   # nesting of JSON arrays and objects (rfppo's own files: at most 8)
MAX_NAME_LENGTH = 100                 # characters of a plain file name
_PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*\Z")
_GZIP_MAGIC = b"\x1f\x8b"
_CHUNK = 1 << 20


def _mib(n: int) -> str:
    return f"{n / 2**20:g} MiB"


def read_capped(path: str | os.PathLike, limit: int = MAX_RAW_BYTES) -> bytes:
    """The bytes of `path`, refused (ValueError) when there are more than `limit`."""
    with open(path, "rb") as fh:
        info = os.fstat(fh.fileno())
        if stat.S_ISDIR(info.st_mode):
            raise ValueError(f"'{path}' is a folder, not a file")
        if stat.S_ISREG(info.st_mode) and info.st_size > limit:
            raise ValueError(f"'{path}' is {info.st_size} bytes, more than the {_mib(limit)} rfppo reads of one file")
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"'{path}' holds more than the {_mib(limit)} rfppo reads of one file")
    return data


def gunzip_capped(data: bytes, source: str | os.PathLike, limit: int = MAX_DECOMPRESSED_BYTES) -> bytearray:
    """The decompressed bytes of gzip data (one or more members), decompressed as a stream in
    pieces of at most 1 MiB and refused as soon as they pass `limit`; truncated or corrupt data
    is a ValueError naming `source`."""
    if not data.startswith(_GZIP_MAGIC):
        raise ValueError(f"'{source}' is not a gzip file (it does not start with the gzip signature)")
    out, view, pos = bytearray(), memoryview(data), 0
    while pos < len(data):  # one gzip member per pass
        if data[pos:pos + 2] != _GZIP_MAGIC:
            if not data[pos:].strip(b"\0"):
                break  # zero padding after the last member, which gzip allows
            raise ValueError(f"'{source}' has {len(data) - pos} bytes of trailing data after its gzip stream")
        member = zlib.decompressobj(wbits=16 + zlib.MAX_WBITS)
        while not member.eof and pos < len(data):
            piece = view[pos:pos + _CHUNK]
            pos += len(piece)
            while True:
                try:
                    chunk = member.decompress(piece, _CHUNK)
                except zlib.error as err:
                    raise ValueError(f"'{source}' is a corrupt gzip file ({err})") from None
                out += chunk
                if len(out) > limit:
                    raise ValueError(f"'{source}' decompresses to more than the {_mib(limit)} rfppo reads of one "
                                     "file (a gzip bomb, or not a file rfppo wrote)")
                piece = member.unconsumed_tail
                if member.eof or (not piece and len(chunk) < _CHUNK):
                    break
        if not member.eof:
            raise ValueError(f"'{source}' is a truncated gzip file (its compressed data ends early)")
        pos -= len(member.unused_data)
    return out


def read_document(path: str | os.PathLike) -> bytes | bytearray:
    """The bytes of a file, decompressed when its name ends in .gz; both within the bounds."""
    raw = read_capped(path)
    return gunzip_capped(raw, path) if str(path).endswith(".gz") else raw


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _text(raw: bytes | bytearray | str, source: str | os.PathLike) -> str:
    if isinstance(raw, str):
        return raw
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ValueError(f"'{source}' is not UTF-8 text ({err.reason} at byte {err.start})") from None


def parse_json(raw: bytes | bytearray | str, source: str | os.PathLike, allow_nan: bool = False) -> Any:
    """JSON text (UTF-8 bytes or a str) parsed, as plain Python values; ValueError naming
    `source` when it is not UTF-8, holds more than about MAX_JSON_VALUES values (counted before
    parsing, by its ',', '[' and '{'), is not JSON, nests deeper than MAX_JSON_DEPTH or (unless
    `allow_nan`) holds NaN or Infinity."""
    text = _text(raw, source)
    del raw  # the caller may still hold the bytes; this function holds the text only
    values = text.count(",") + text.count("[") + text.count("{")
    if values > MAX_JSON_VALUES:
        raise ValueError(f"'{source}' holds about {values} JSON values, more than the {MAX_JSON_VALUES} rfppo "
                         "reads of one file")
    try:
        value = json.loads(text, parse_constant=None if allow_nan else _refuse_constant)
    except RecursionError:
        raise ValueError(f"'{source}' nests JSON arrays or objects deeper than the {MAX_JSON_DEPTH} levels rfppo "
                         "reads") from None
    except ValueError as err:  # JSONDecodeError, a refused constant, an integer of too many digits
        raise ValueError(f"'{source}' is not valid JSON ({err})") from None
    check_depth(value, f"'{source}'")
    return value


def load_json(path: str | os.PathLike, allow_nan: bool = False) -> tuple[Any, str]:
    """(the JSON value, the sha256 of its uncompressed bytes) of a .json or .json.gz file, in
    bounds; the bytes are let go before the text is parsed."""
    raw = read_document(path)
    digest = hashlib.sha256(raw).hexdigest()
    text = _text(raw, path)
    del raw
    return parse_json(text, path, allow_nan), digest


def check_depth(value: Any, what: str, limit: int = MAX_JSON_DEPTH) -> None:
    """ValueError ("`what` nests ...") when `value` nests lists, tuples or dicts deeper than
    `limit` (checked without recursion, so deep junk cannot exhaust the stack here)."""
    containers = (list, tuple, dict)
    stack = [(value, 1)] if isinstance(value, containers) else []
    while stack:
        item, depth = stack.pop()
        if depth > limit:
            raise ValueError(f"{what} nests arrays or objects deeper than the {limit} levels rfppo reads")
        children = item.values() if isinstance(item, dict) else item
        stack.extend((c, depth + 1) for c in children if isinstance(c, containers))


def is_plain_name(value: Any, max_length: int = MAX_NAME_LENGTH) -> bool:
    return isinstance(value, str) and len(value) <= max_length and bool(_PLAIN_NAME.match(value))


def plain_name(value: Any, what: str, source: str | os.PathLike, max_length: int = MAX_NAME_LENGTH) -> str:
    """`value` when it is a plain file name: a string of at most MAX_NAME_LENGTH letters, digits,
    '.', '_' and '-', starting with a letter or digit (so no folder separators, no '.' or '..',
    no hidden names, no NUL); else ValueError naming the value, what it is and the file."""
    if not isinstance(value, str):
        raise ValueError(f"'{source}': {what} must be a string, got {type(value).__name__} {value!r:.80}")
    if not is_plain_name(value, max_length):
        raise ValueError(f"'{source}': {what} {value!r:.120} is not a plain file name (at most {max_length} "
                         "letters, digits, '.', '_' or '-', starting with a letter or digit; no folders)")
    return value


def path_inside(folder: str | os.PathLike, name: str) -> Path:
    """folder/name, refused (ValueError) unless it resolves to an entry directly inside `folder`."""
    folder = Path(folder)
    path = folder / name
    if path.resolve().parent != folder.resolve():
        raise ValueError(f"'{name}' would be written outside '{folder}'")
    return path


# ---------------------------------------------------------------------- staging folders

INCOMPLETE_MARKER = "INCOMPLETE"  # in a staging folder until its contents are moved into place


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:60] or "host"


def _staging_pattern(out: Path) -> re.Pattern:
    return re.compile(rf"\.{re.escape(out.name)}\.incomplete\.([A-Za-z0-9-]+)\.(\d+)\.[^/]+\Z")


def make_staging_folder(out: Path) -> Path:
    """A new hidden folder beside `out`, ``.OUT.incomplete.HOST.PID.xxxxxxxx``, holding the file
    INCOMPLETE (never moved out of it): what it holds is recognisably unfinished, and a later run
    can tell whether its writer is gone (remove_stale_staging)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.incomplete.{_host()}.{os.getpid()}.", dir=out.parent))
    (tmp / INCOMPLETE_MARKER).write_text(f"rfppo-eval (pid {os.getpid()}) was writing into '{out}' from here; "
                                         "a folder that still holds this file is unfinished\n", encoding="utf-8")
    return tmp


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True  # another user's process (or a pid this system cannot have: kept, to be safe)
    return True


def remove_stale_staging(out: Path) -> list[Path]:
    """Removes the staging folders of `out` left by processes of this host that are gone (killed
    mid-write); returns them. Folders of live processes and of other hosts are left alone."""
    pattern, host, removed = _staging_pattern(out), _host(), []
    if not out.parent.is_dir():
        return removed
    for entry in out.parent.iterdir():
        match = pattern.match(entry.name)
        if not match or match.group(1) != host or entry.is_symlink() or not entry.is_dir():
            continue
        pid = int(match.group(2))
        if pid != os.getpid() and not _alive(pid):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed
