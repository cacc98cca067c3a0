"""Answers with their spread: sensitivity probe, ensembles, intervals, claims (docs/model.md §12).

- :mod:`~platoonlab.ensemble.replicas`: the replicas and the probe's twins of a world;
- :mod:`~platoonlab.ensemble.run`: running them (one batch on the embedded engine);
- :mod:`~platoonlab.ensemble.sensitivity`: how far a δ change of the start moves a run;
- :mod:`~platoonlab.ensemble.stats`: means, t intervals, paired verdicts;
- :mod:`~platoonlab.ensemble.claims`: the paper's claims as paired comparisons;
- :mod:`~platoonlab.ensemble.study`: all of it around an experiment's nominal runs.
"""
