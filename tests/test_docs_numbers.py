"""Measured numbers in the docs come from results files: the generated tables match them."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_tpcap_tables_are_those_of_the_results_file():
    results = ROOT / "benchmarks" / "tpcap_results.json"
    page = ROOT / "docs" / "tpcap-results.md"
    if not results.exists():
        pytest.skip("no benchmark results yet (make bench-tpcap)")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from tpcap_report import render

    assert page.read_text() == render(json.loads(results.read_text()))
