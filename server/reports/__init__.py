"""Reports and exports of a session's assessment (issue 19 item 5; docs/decisions/reports.md):
the printable HTML page, the CSV, the JSON (the assessment itself) and xAPI statements.

Pure: an assessment dict in, text out; it imports no project package (pyproject.toml's
import-linter contract), so the web layer decides where an assessment comes from.
"""

from .assessment import METRICS, ReportError, check_assessment, json_text
from .html import report_html
from .tables import report_csv
from .xapi import statements, statements_json

__all__ = [
    "METRICS",
    "ReportError",
    "check_assessment",
    "json_text",
    "report_csv",
    "report_html",
    "statements",
    "statements_json",
]
