"""Every number the README quotes, regenerated.

:func:`collect` reruns the experiments behind the README's findings through the library
(the paper's claims over an ensemble, docs/model.md §12; Tables I and II, §9; the MuJoCo
runs, §10.5; the sweeps, the ablation, the bound check of docs/bounds.md and the string
stability of long platoons, §9.9) and returns one JSON document; :func:`write_findings`
writes it (``docs/findings.json``).
"""

from platoonlab.findings.collect import EXPERIMENTS, collect, read_findings, write_findings

__all__ = ["EXPERIMENTS", "collect", "read_findings", "write_findings"]
