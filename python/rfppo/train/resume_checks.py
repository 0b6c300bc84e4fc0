"""What ``rfppo-train --resume`` checks in a checkpoint before it goes on from it: the counters
agree with the settings, the run folder's config.yaml says what the checkpoint says (an edit is
refused, never overwritten silently), and whatever does not fit is one ValueError line naming
the checkpoint field."""

from __future__ import annotations

import contextlib
import dataclasses
import os
from pathlib import Path
from typing import Any


def one_line(err: BaseException) -> str:
    return " ".join(str(err).split())


@contextlib.contextmanager
def checkpoint_field(name: str):
    """Turns what reading checkpoint field `name` raises into one ValueError line naming it."""
    try:
        yield
    except KeyError as err:
        raise ValueError(f"the checkpoint's '{name}' lacks the key {err}") from None
    except (TypeError, ValueError, AttributeError, IndexError, RuntimeError, OverflowError) as err:
        raise ValueError(f"the checkpoint's '{name}' does not fit this run: {one_line(err)}") from None


def check_progress(payload: dict[str, Any], cfg, source: str | os.PathLike) -> None:
    """A checkpoint's counters agree with its settings: global_step is update x the batch size
    (every update adds one batch), or the file was edited or damaged."""
    step, update = payload["global_step"], payload["update"]
    if step != update * cfg.batch_size:
        raise ValueError(f"checkpoint '{source}': the field 'global_step' ({step}) is not the field 'update' "
                         f"({update}) x the batch size num_envs x num_steps ({cfg.batch_size}); the counters were "
                         "edited or the file is damaged")


def check_run_config(config_file: Path, cfg, source: str | os.PathLike,
                     total_steps: int | None) -> None:
    """--resume goes on with the checkpoint's settings and writes them to the run folder's
    config.yaml: refused (ValueError naming the file and the settings) when that file says
    otherwise, so that an edit is never overwritten silently. total_steps may differ when
    --total-steps is given (it decides, and the resume says so)."""
    import yaml

    if not config_file.is_file():
        return
    try:
        written = yaml.safe_load(config_file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ValueError(f"'{config_file}' is not readable YAML ({one_line(err)})") from None
    if not isinstance(written, dict):
        raise ValueError(f"'{config_file}' must hold a mapping of settings, got {type(written).__name__}")
    saved, missing = dataclasses.asdict(cfg), object()
    differ = [k for k in sorted(written, key=str) if written[k] != saved.get(k, missing)
              and not (k == "total_steps" and total_steps is not None)]
    if differ:
        shown = "; ".join(f"{k}: {written[k]!r:.60} there, {saved.get(k, 'no such setting')!r:.60} in the checkpoint"
                          for k in differ[:6]) + ("; ..." if len(differ) > 6 else "")
        raise ValueError(f"'{config_file}' differs from the checkpoint '{source}' ({shown}): --resume goes on with "
                         "the checkpoint's settings and would overwrite that file; undo the edit to resume (only "
                         "total_steps may change, with --total-steps), or start a new run with the new settings")


def check_setting_types(saved: dict[str, Any], config_class) -> None:
    """Each saved setting of the kind its dataclass default has (an int setting: an integer, or a
    float of integral value as a YAML file may give it; a float: a number; a bool: true or false;
    a setting that defaults to None: a string or None; a mapping: a mapping); ValueError naming
    the setting otherwise."""
    for f in dataclasses.fields(config_class):
        if f.name not in saved:
            continue
        value = saved[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if isinstance(default, bool):
            ok, kind = isinstance(value, bool), "true or false"
        elif isinstance(default, int):
            ok = not isinstance(value, bool) and (isinstance(value, int) or (isinstance(value, float)
                                                                            and value.is_integer()))
            kind = "an integer"
        elif isinstance(default, float):
            ok, kind = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
        elif default is None or isinstance(default, str):
            ok, kind = value is None or isinstance(value, str), "a string"
        else:
            ok, kind = isinstance(value, type(default)), f"a {type(default).__name__}"
        if not ok:
            raise ValueError(f"the setting '{f.name}' must be {kind}, got {type(value).__name__} {value!r:.60}")
