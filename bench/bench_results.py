"""Keeps bench/RESULTS.md as one section per benchmark, each replaced in place when rerun."""
from __future__ import annotations

import re
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
HEADER = ("# Benchmark results\n\nEach section is written by the command it shows; rerun it "
          "to refresh. Machines are shared and noisy: compare ratios within one section.\n\n")


def update_section(title: str, body: str) -> None:
    """Replace the `## {title}...` section of RESULTS.md with `body` (or append it)."""
    text = RESULTS.read_text() if RESULTS.exists() else HEADER
    pattern = re.compile(rf"^## {re.escape(title)}.*?(?=^## |\Z)", re.S | re.M)
    body = body.rstrip() + "\n\n"
    text = pattern.sub(lambda _: body, text, count=1) if pattern.search(text) else text + body
    RESULTS.write_text(text)
