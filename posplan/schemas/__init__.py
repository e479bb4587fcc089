"""The JSON Schemas of posplan's output files, shipped in the package (DESIGN.md §10).

``plan.schema.json`` describes ``plan.json``, schema ``posplan.plan/1``: the task, the
status, the chart of primitive motions and the goal tree of a plan (paper §3.1), its key
postures, or for a failure the explanation. :func:`plan_schema` loads it;
:mod:`posplan.pipeline.plan_document` builds and checks documents of it.

May import: nothing of posplan. The schemas are ground data, which every layer may import
(DESIGN.md §3); the standard library alone reads them.
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

__all__ = ["PLAN_SCHEMA_ID", "plan_schema"]

#: The value of a plan document's ``schema`` field.
PLAN_SCHEMA_ID = "posplan.plan/1"


def plan_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``posplan.plan/1``, a fresh dict on every call."""
    text = resources.files(__package__).joinpath("plan.schema.json").read_text(encoding="utf-8")
    return json.loads(text)
