"""The report edge: per-species HTML reports rendered with jinja2, and the figures they embed."""

from ..io.output import write_atomic
from .build import build_reports

__all__ = ["build_reports", "write_atomic"]
