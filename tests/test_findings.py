"""``platoonlab findings``: the README's numbers come from one regenerated file.

- the renderer writes a findings JSON's numbers into tables and sentences;
- the README's generated blocks and docs/findings.md are what the renderer makes from the
  committed docs/findings.json (a number edited by hand, or a JSON regenerated without
  the README, fails here);
- a quick run of two experiments through the library, end to end.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import cli_exit

from platoonlab.errors import ScenarioError
from platoonlab.findings import (
    collect,
    read_findings,
    render_block,
    render_markdown,
    update_readme,
    write_findings,
)
from platoonlab.findings.phrases import where_grid
from platoonlab.findings.render import BLOCKS, readme_blocks
from platoonlab.findings.words import pct, rng, sig

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "findings.json"


def _interval(mean: float, half: float) -> dict[str, float]:
    return {"mean": mean, "half_width": half, "low": mean - half, "high": mean + half}


def _claim(
    text: str,
    window: str,
    verdict: str,
    std: tuple[float, float],
    prop: tuple[float, float],
    diff: tuple[float, float, float],
    ratio: float,
) -> dict[str, Any]:
    return {
        "claim": "tracking",
        "text": text,
        "window": window,
        "unit": "m",
        "n": 32,
        "verdict": verdict,
        "note": "",
        "ratio": ratio,
        "standard": _interval(*std),
        "proposed": _interval(*prop),
        "difference": {
            "mean": diff[0],
            "low": diff[1],
            "high": diff[2],
            "half_width": (diff[2] - diff[1]) / 2,
        },
    }


def _row(
    key: dict[str, str],
    std: float,
    prop: float,
    std_s: float,
    prop_s: float,
    paper: tuple[float, float] | None,
) -> dict[str, Any]:
    row: dict[str, Any] = {
        **key,
        "standard": std,
        "proposed": prop,
        "proposed/standard": prop / std,
        "standard steady": std_s,
        "proposed steady": prop_s,
        "proposed/standard steady": prop_s / std_s,
    }
    if paper:
        row.update(
            {
                "paper standard": paper[0],
                "paper proposed": paper[1],
                "paper proposed/standard": paper[1] / paper[0],
            }
        )
    return row


def small_doc() -> dict[str, Any]:
    """A findings document with the paper section only: values of the full run."""
    table1 = [
        _row({"robot": "robot1", "position": "x"}, 0.011716, 0.009034, 0.007815, 0.005697, (0.081, 0.076)),
        _row({"robot": "robot2", "position": "x"}, 0.027998, 0.021878, 0.014354, 0.015519, (0.079, 0.076)),
    ]
    table2 = [
        _row({"pair": "robot1-robot2"}, 0.063788, 0.050225, 0.021859, 0.022195, (0.026, 0.014)),
        _row({"pair": "robot2-robot3"}, 0.101643, 0.079655, 0.045300, 0.053460, (0.050, 0.036)),
        {
            "pair": "robot2-robot3 / robot1-robot2",
            "standard": 1.5934,
            "proposed": 1.5860,
            "proposed/standard": 0.99535,
            "standard steady": 2.0724,
            "proposed steady": 2.4087,
            "proposed/standard steady": 1.1623,
            "paper standard": 1.9231,
            "paper proposed": 2.5714,
            "paper proposed/standard": 1.3371,
        },
    ]
    paper = {
        "command": "platoonlab paper --ensemble 32",
        "scenario": "paper",
        "overrides": {},
        "duration_s": 75.0,
        "ensemble": {
            "size": 32,
            "start_offset_m": 0.005,
            "confidence": 0.95,
            "diverged": {"standard": 0, "proposed": 0},
        },
        "claims": [
            _claim(
                "better tracking (Table I)",
                "whole",
                "holds",
                (0.074437, 8.84e-5),
                (0.058033, 1.33e-5),
                (-0.016404, -0.016481, -0.016327),
                0.77963,
            ),
            _claim(
                "better tracking (Table I)",
                "steady",
                "does not hold",
                (0.030140, 7.1e-6),
                (0.034036, 4.1e-6),
                (0.0038961, 0.0038851, 0.0039071),
                1.12927,
            ),
        ],
        "sensitivity": {
            "standard": {"max_relative_change": 1.49e-9, "sensitive": False},
            "proposed": {"max_relative_change": 1.42e-9, "sensitive": False},
        },
        "table1": table1,
        "table2": table2,
        "wall_s": 60.0,
    }
    return {
        "generated_by": "platoonlab findings",
        "platoonlab": "0",
        "date": "today",
        "quick": False,
        "runtime_s": 60.0,
        "sections": {"paper": paper},
    }


def test_renderer_writes_the_tables_and_the_claims_of_a_small_json() -> None:
    doc = small_doc()
    tables = render_block("paper-tables", doc)
    assert "| robot1 | x | 0.0117 | 0.0090 | 0.77 | 0.0078 | 0.0057 | 0.73 | 0.081 | 0.076 | 0.94 |" in tables
    # the proposed law worse in steady state: bold, as the README has always shown it
    assert (
        "| robot2 | x | 0.0280 | 0.0219 | 0.78 | 0.0144 | 0.0155 | **1.08** | 0.079 | 0.076 | 0.96 |"
        in tables
    )
    assert "| 1–2 | 0.0638 | 0.0502 | 0.79 | 0.0219 | 0.0222 | **1.02** | 0.026 | 0.014 | 0.54 |" in tables
    assert "| 2–3 / 1–2 | 1.59 | 1.59 | 0.995 | 2.07 | 2.41 | 1.16 | 1.92 | 2.57 | 1.34 |" in tables
    claims = render_block("claims", doc)
    assert (
        "| better tracking (Table I) | whole | **holds** | 32 | 0.0744 ± 9e-5 | 0.0580 ± 1e-5 | "
        "-0.0164 [-0.0165, -0.0163] | 0.780 | m |"
    ) in claims
    assert "| better tracking (Table I) | steady | **does not hold** | 32 | 0.0301 ± 7e-6 |" in claims
    assert "32 replicas of the paper's experiment (75 s) whose robots start 5 mm from" in claims
    assert "by at most 1e-9 relative; neither law is sensitive" in claims


def test_number_words() -> None:
    assert [pct(v) for v in (0.0, 0.0003, 0.0087, 0.0106, 0.1035, 0.9989, 0.99999, 1.0)] == [
        "0 %",
        "0.03 %",
        "0.9 %",
        "1.1 %",
        "10 %",
        "99.8 %",
        "99.9 %",
        "100 %",
    ]
    assert rng([0.7294, 0.8709, None, 0.7355], "num", 2) == "0.73–0.87"
    assert rng([1.5934, 1.5860]) == "1.6" and rng([0.05, 0.35], "g") == "0.05–0.35"
    assert sig(406.099, 3) == "406" and sig(0.0504, 1) == "0.05" and sig(1.49e-9, 2) == "1.5e-9"
    diverged = [(mu, p) for mu in (0.05, 0.1, 0.15, 0.2) for p in (0.1, 0.2, 0.3, 0.4)]
    diverged += [(mu, p) for mu in (0.25, 0.3, 0.35) for p in (0.0, 0.1, 0.2, 0.3, 0.4)]
    mus, pays = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35], [0.0, 0.1, 0.2, 0.3, 0.4]
    assert where_grid(diverged, mus, pays, "μ", "payload", "kg") == (
        "at every μ with a payload of 0.1–0.4 kg and at μ ≥ 0.25 without payload"
    )


def committed() -> dict[str, Any]:
    return read_findings(DOC)


def test_sentences_follow_the_json() -> None:
    doc = committed()
    q = doc["sections"]["sweep_q3_payload"]
    n = q["counts"]["proposed"]
    assert f"diverges in **{n['diverged']} of {n['runs']} runs**" in render_block("beyond", doc)
    planted = copy.deepcopy(doc)
    pq = planted["sections"]["sweep_q3_payload"]
    pq["counts"]["proposed"]["diverged"] = 1
    pq["diverged"]["proposed"] = [[0.35, 0.4]]
    text = render_block("beyond", planted)
    assert "diverges in **1 of 35 runs** — at μ ≥ 0.35 with a payload of 0.4 kg —" in text
    mj = planted["sections"]["mujoco"]["controllers"]["standard"]
    mj.update(robot="robot2", time_s=12.34)
    assert "the standard ASMC loses robot 2 at 12 s" in render_block("contact-physics", planted)


def test_readme_blocks_and_findings_md_are_the_committed_json() -> None:
    doc = committed()
    assert not doc["quick"], "docs/findings.json holds a --quick run"
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = readme_blocks(text)
    assert set(blocks) == {n for n, b in BLOCKS.items() if b.readme}
    stale = [n for n, body in blocks.items() if body != render_block(n, doc)]
    assert not stale, (
        f"README blocks {stale} differ from docs/findings.json: rerun `make findings`, "
        "or `platoonlab findings --render-only --readme README.md` after editing a "
        "template"
    )
    assert (ROOT / "docs" / "findings.md").read_text(encoding="utf-8") == render_markdown(doc)
    # every section names the command that reproduces it
    assert all(s["command"].startswith("platoonlab ") for s in doc["sections"].values())


def test_update_readme_rewrites_between_markers_only() -> None:
    doc = small_doc()
    text = "# x\nkept\n<!-- findings:claims -->\nold numbers\n<!-- /findings:claims -->\nalso kept\n"
    new, names = update_readme(text, doc)
    assert names == ["claims"] and new.startswith("# x\nkept\n<!-- findings:claims -->\n`platoonlab paper")
    assert new.endswith("<!-- /findings:claims -->\nalso kept\n") and "old numbers" not in new
    assert update_readme(new, doc)[0] == new
    with pytest.raises(ScenarioError, match="--readme: <!-- findings:claims --> has no"):
        update_readme("<!-- findings:claims -->\nno end\n", doc)
    with pytest.raises(ScenarioError, match="--readme: unknown block findings:nope"):
        update_readme("<!-- findings:nope -->\n<!-- /findings:nope -->\n", doc)
    with pytest.raises(ScenarioError, match="no section 'paper_target'"):
        render_block("paper-claims", doc)


def test_bad_input_exits_2_naming_the_option(tmp_path, capsys) -> None:
    assert cli_exit("findings", "--quick", "--readme", str(ROOT / "README.md")) == 2
    assert "--readme" in capsys.readouterr().err
    assert cli_exit("findings", "--render-only", "--out", str(tmp_path)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --out:") and "does not exist" in err[0]
    assert cli_exit("findings", "--readme", str(tmp_path / "missing.md")) == 2
    assert "--readme" in capsys.readouterr().err
    (tmp_path / "findings.json").write_text("[1, 2]")
    assert cli_exit("findings", "--render-only", "--out", str(tmp_path)) == 2
    assert "is not a findings JSON file" in capsys.readouterr().err


def test_quick_run_of_two_experiments(tmp_path) -> None:
    t0 = time.perf_counter()
    doc = collect(["ablation", "paper_target"], quick=True, work=tmp_path)
    took = time.perf_counter() - t0
    assert doc["quick"] and doc["generated_by"] == "platoonlab findings --quick"
    assert list(doc["sections"]) == ["paper_target", "ablation"]  # the registry's order
    pt = doc["sections"]["paper_target"]
    assert pt["command"] == "platoonlab run paper-target" and pt["duration_s"] == 6.0
    for c in ("standard", "proposed"):
        gaps = [p["rms_gap"] for p in pt["controllers"][c]["pairs"]]
        assert pt["controllers"][c]["status"] == "completed"
        assert len(gaps) == 2 and all(0 < g < 1 for g in gaps)
    ab = doc["sections"]["ablation"]
    assert len(ab["rows"]) == 15 and ab["rows"][0]["factor"] == "baseline"
    assert all(r["chattering"] > 0 for r in ab["rows"])
    js, md = write_findings(doc, tmp_path)
    assert json.loads(js.read_text()) == doc
    text = md.read_text()
    assert "smoke test, not the findings" in text and "## The ablation of the proposed ASMC" in text
    assert "## Tables I and II" not in text  # no paper section: its blocks are left out
    assert took < 120, f"{took:.0f} s"
