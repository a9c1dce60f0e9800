"""troupe-study's report page in a real headless Chromium: troupe-metrics' page with the study's sections.

Uses the DevTools client of troupe-metrics' own page test (one browser harness in the repository).
"""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.slow
HARNESS = "packages/metrics/tests/test_html_report.py"


def test_the_study_page_loads_with_its_sections_figures_and_run_links(load_script, tmp_path):
    from troupe_baselines.study import Study

    study = Study.preset("smoke", tasks=["lbf/8x8-2p-3f-v0"], seeds=[0])
    report = study.run(tmp_path / "study", workers=2)
    facts, events = load_script(HARNESS)._load(report / "index.html", tmp_path / "profile")
    headings = facts["headings"]
    for wanted in ("The study", "Table 3 beside the 2020 paper's values", "Failed runs (0)"):
        assert wanted in headings, headings
    assert facts["images"] and all(image["ok"] for image in facts["images"]), facts["images"]
    run_links = [link for link in facts["links"] if link.startswith("../runs/") and "/seed" in link]
    assert len(run_links) == 4 and all((report / link / "run.json").is_file() for link in run_links)
    assert "(paper 0.93 ± 0.03" in facts["text"]  # IA2C on 8x8-2p-3f in the 2020 Table 3
    errors = [e for e in events if e["method"] in ("Runtime.exceptionThrown", "Network.loadingFailed")]
    assert not errors, errors
