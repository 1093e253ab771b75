"""The report edge: per-species HTML reports rendered with jinja2, and the figures they embed."""

from ..io.output import write_atomic
from .build import build_reports, species_context

__all__ = ["build_reports", "species_context", "write_atomic"]
