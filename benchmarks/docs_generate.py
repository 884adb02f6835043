"""docs/generate.py as a module, for the benchmarks whose results file records the
fingerprint of the code that wrote it (docs/generate.py's module docstring)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def generate_module():
    """docs/generate.py loaded as a module (a script, not part of the package): its
    fingerprint rule is the one ``--check`` applies."""
    spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" /
                                                  "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
