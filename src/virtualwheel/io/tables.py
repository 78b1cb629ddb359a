"""Tables and JSON, written atomically."""

from __future__ import annotations

import csv
import json
import math
import os
from typing import Any, Mapping

import numpy as np

from .atomic import atomic_open

__all__ = ["write_csv", "write_json", "to_jsonable"]


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray], digits: int = 9) -> None:
    """One column per entry; all columns of equal length."""
    names = list(columns)
    arrays = [np.asarray(columns[k]) for k in names]
    n = {len(a) for a in arrays}
    if len(n) > 1:
        raise ValueError(f"columns of unequal length: {dict(zip(names, map(len, arrays)))}")
    with atomic_open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in zip(*arrays):
            w.writerow([f"{v:.{digits}g}" if isinstance(v, (float, np.floating)) else v for v in row])


def to_jsonable(obj: Any) -> Any:
    """Numbers, lists and dicts only; non-finite floats become None."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj


def write_json(path: str | os.PathLike, obj: Any) -> None:
    with atomic_open(path, "w", encoding="utf-8") as fh:
        json.dump(to_jsonable(obj), fh, indent=2)
        fh.write("\n")
