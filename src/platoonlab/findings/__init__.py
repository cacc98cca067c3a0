"""Every number the README quotes, regenerated: ``platoonlab findings`` (``make findings``).

:func:`collect` reruns the experiments behind the README's findings through the library
(the paper's claims over an ensemble, docs/model.md §12; Tables I and II, §9; the MuJoCo
runs, §10.5; the sweeps, the ablation, the bound check of docs/bounds.md and the string
stability of long platoons, §9.9) and returns one JSON document;
:func:`write_findings` writes it with its Markdown rendering (``docs/findings.json``,
``docs/findings.md``); :func:`update_readme` rewrites the README's generated blocks from it.
"""

from platoonlab.findings.collect import EXPERIMENTS, collect, read_findings, write_findings
from platoonlab.findings.render import BLOCKS, render_block, render_markdown, update_readme

__all__ = [
    "BLOCKS",
    "EXPERIMENTS",
    "collect",
    "read_findings",
    "render_block",
    "render_markdown",
    "update_readme",
    "write_findings",
]
