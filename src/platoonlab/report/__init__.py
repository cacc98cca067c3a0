"""Reports: the paper's tables, figures and a self-contained HTML page."""
