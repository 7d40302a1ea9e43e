"""Campaigns: the engine behind suspd --campaign, the same outputs, rows as arrays."""
import os

import numpy as np
import pytest

import suspftc

SPEC = """\
name: python-api-test
base:
  scenario: {base}
  set:
    duration_s: 0.6
window_s: [0.3, end]
grid:
  sensors: [heave, force_fr]
  kinds:
    breakdown: {{}}
    offset:
      value: [0.01]
  onsets_s: [0.3]
  ftc: [off, on]
"""


@pytest.fixture
def spec(tmp_path):
    p = tmp_path / "spec.yaml"
    p.write_text(SPEC.format(base=suspftc.scenarios.path("paper/active")))
    return str(p)


def test_campaign_is_suspd_campaign(spec, tmp_path, suspd):
    c = suspftc.Campaign(spec)
    assert c.name == "python-api-test" and c.fault_runs == 8 and c.runs == 10
    res = c.run(jobs=2, out=tmp_path / "py")
    assert res.report["complete"] and res.report["rows"] == 10 and res.report["failed"] == 0
    p = suspd("--campaign", spec, "--out", str(tmp_path / "cli"), "--jobs", "2", "--no-plot")
    assert p.returncode == 0, p.stderr
    for name in ("runs.csv", "summary.md", "criticality.csv"):
        with open(tmp_path / "py" / name) as a, open(tmp_path / "cli" / name) as b:
            # summary.md names the code version each was built from (the same in a build).
            ours = [l for l in a.read().splitlines(True) if not l.startswith("- code:")]
            theirs = [l for l in b.read().splitlines(True) if not l.startswith("- code:")]
            assert ours == theirs, name
    assert isinstance(res.rows["zdd_rms_m_s2"], np.ndarray)
    assert res.rows["zdd_rms_m_s2"].dtype == np.float64 and len(res.rows["zdd_rms_m_s2"]) == 10
    pytest.importorskip("pandas")
    df = res.to_pandas()
    assert len(df) == 10 and "sensor" in df.columns


def test_bad_spec_is_the_loaders_message(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nbase: {scenario: nowhere.yaml}\ngrid: {sensors: [hieve]}\n")
    with pytest.raises(ValueError):
        suspftc.Campaign(str(p))
