"""The noise-path diagnosis report (``eha_validation.noise_paths``) rendered from eha-robustness's
data: the committed robustness fixture stands in for one setting's run, the others are not run."""

import shutil
from pathlib import Path

from eha_validation import noise_paths as npth

FIXTURE = Path(__file__).parent / "data" / "robustness"


def test_renders_a_row_per_run_and_rate_and_marks_the_settings_not_run(tmp_path):
    (tmp_path / "all").mkdir()
    shutil.copy(FIXTURE / "corners.csv", tmp_path / "all" / "corners.csv")
    assert npth.main(["--render", "--dir", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    lines = text.splitlines()
    assert lines[0] == "# Where the valve noise enters (issue 19, item 2)"
    rows = [line for line in lines if line.startswith("| all |")]
    # The fixture's corners: nominal and two corners, per controller and case (every row is shown).
    assert rows and all(line.count(" | ") == 9 for line in rows)
    assert any("| 0.703 | 0.069 | 5.88 | 0.61 | 0.000 / 0.000 | 0.000 / 0.000 |" in line for line in rows)
    assert sum(line.endswith("| not run |" + " |" * 7) for line in lines) == len(npth.SETTINGS) - 1
    # Every row can be repeated: the base arguments and each setting's own.
    cmd = npth.command("eha-robustness", tmp_path / "x", ["--noise", "y1"])
    assert cmd[-2:] == ["--noise", "y1"] and "--only" in cmd and "nominal" in cmd
