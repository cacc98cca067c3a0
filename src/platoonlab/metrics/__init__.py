"""Metrics: RMS tracking and gap errors, split by zone and bump, effort, chattering."""

from platoonlab.metrics.tracking import acc_from_log, summarize

__all__ = ["acc_from_log", "summarize"]
