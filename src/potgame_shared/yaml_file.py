"""Reading a YAML file with one-line reasons (scenarios, presets, benchmarks).

Every loader of a user's YAML file fails the same ways (unreadable, not
UTF-8, not YAML, nested too deeply); :func:`read_yaml` names them once and
each loader wraps :class:`YamlFileError` in its own error class.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class YamlFileError(Exception):
    """Why a YAML file could not be read: ``what`` (e.g. ``not valid YAML at
    line 3``) and ``detail`` (the reader's reason), both one line."""

    def __init__(self, what: str, detail: str):
        super().__init__(f"{what}: {detail}")
        self.what, self.detail = what, detail


def read_yaml(path) -> Any:
    """The parsed content of the YAML file ``path`` (``yaml.safe_load``).

    Raises
    ------
    YamlFileError
        The file cannot be read, is not UTF-8 text, or is not valid YAML.
    """
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise YamlFileError("cannot read", str(e.strerror or e)) from None
    except UnicodeDecodeError as e:
        raise YamlFileError("cannot read",
                            f"not UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise YamlFileError(f"not valid YAML{where}",
                            str(getattr(e, "problem", None) or e)) from None
    except RecursionError:
        raise YamlFileError("not valid YAML", "nested too deeply") from None
