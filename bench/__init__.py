"""Benchmarks of platoonlab's embedded engine against python-control, scipy and MuJoCo.

Run ``python -m bench`` from the repository root (``--quick`` for a short pass,
``--json PATH`` to save the results); :mod:`bench.run` describes what is measured.
"""
