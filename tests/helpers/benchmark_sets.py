"""The problem sets of ``benchmarks/`` that tests check behaviour on: each loaded from its
file, as the benchmarks (scripts run from the repository's root) import them beside themselves.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def benchmark_module(name: str) -> ModuleType:
    """The module ``benchmarks/<name>.py``, loaded once per test session."""
    key = f"benchmarks.{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, BENCHMARKS / f"{name}.py")
        assert spec is not None and spec.loader is not None, f"no benchmarks/{name}.py"
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        spec.loader.exec_module(module)
    return sys.modules[key]


#: The §3.3 set: bend the pelvis forward while lowering it, feet fixed.
local_minima_problems = benchmark_module("local_minima_problems")
