"""The report edge: per-species HTML reports rendered with jinja2, and the figures they embed."""

from .build import build_reports, species_context, write_atomic

__all__ = ["build_reports", "species_context", "write_atomic"]
