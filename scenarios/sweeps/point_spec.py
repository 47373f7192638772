"""One point of a sweep: a file-safe key and a JSON payload (shared by engine and executors)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

__all__ = ["PointSpec"]

_KEY = re.compile(r"[A-Za-z0-9._=+-]+")
_MAX_KEY = 200


@dataclass(frozen=True)
class PointSpec:
    """One point of a sweep.

    Attributes
    ----------
    key : str
        File-safe unique id (``[A-Za-z0-9._=+-]+``, at most 200 characters), the file name.
    payload : dict
        JSON-able input of the task.
    """

    key: str
    payload: dict

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not _KEY.fullmatch(self.key) \
                or len(self.key) > _MAX_KEY or set(self.key) == {"."}:
            raise ValueError(f"PointSpec.key: {self.key!r} is not a file-safe key "
                             f"([A-Za-z0-9._=+-]+, at most {_MAX_KEY} characters)")
        if not isinstance(self.payload, dict):
            raise ValueError(f"PointSpec.payload of {self.key!r}: must be a dict, "
                             f"got {type(self.payload).__name__}")
        try:
            json.dumps(self.payload)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"PointSpec.payload of {self.key!r}: not JSON-able ({exc})") from None
