"""Another commit's ``virtualwheel``, importable beside the working tree's, for the
side-by-side benchmarks (ab_engine.py, ab_law.py).

Takes seconds (a git archive of src/ into a temporary folder).
"""

import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def module_of_commit(commit: str, module: str):
    """``virtualwheel.<module>`` as it is at ``commit``: the commit's package is
    extracted (git archive) into a temporary folder as the package ``vw_old``."""
    tmp = Path(tempfile.mkdtemp(prefix="vw-old-"))
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "src/virtualwheel"],
                          check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(blob)) as tar:
        tar.extractall(tmp, filter="data")
    (tmp / "src" / "virtualwheel").rename(tmp / "vw_old")
    sys.path.insert(0, str(tmp))
    return importlib.import_module(f"vw_old.{module}")
