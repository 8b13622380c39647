"""``ropesway authority-budget`` (``ropesway_gym.experiments.authority_budget``; baselines/authority_budget.py): the
rope's own damping against the best passive damper, checked independently."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ropesway_gym.experiments import authority_budget as ab
from ropesway_gym.params import RopeParams
from ropesway_gym.physics.pde import hanging_rope_eigenvalue


def test_rope_damping_is_the_exact_eigenvalues() -> None:
    """c_p / (2 rho omega_1) against the exact hanging-rope eigenvalue with c_p and no damper (Bessel functions)."""
    p = RopeParams()
    omega, zeta = ab.rope_zeta(p)
    s = hanging_rope_eigenvalue(p, 0.0, 1j * omega)
    assert zeta == pytest.approx(-s.real / abs(s), rel=1e-9)
    assert zeta == pytest.approx(0.0153, abs=5e-5)  # physics notes: 1.53%
    assert ab.rope_zeta(RopeParams(c_p=0.0))[1] == 0.0


def test_budget_row_against_the_exact_solution() -> None:
    row = ab.budget(0.0315, 1.0, 100)
    conv = row["converged"]
    assert conv["zeta_1"] == pytest.approx(conv["zeta_1_exact"], rel=1e-3)  # 100 elements: 1e-4 measured
    assert 0.05 < conv["share"] < 0.15  # a tenth of the damping (physics notes, section 4)
    # the 2-mode artifact: its damper adds over 50 times what the converged rope's can (README: 154 x at c_p = 0)
    assert row["paper"]["zeta_1"] - row["zeta_rope"] > 50 * (conv["zeta_1"] - row["zeta_rope"])


def test_share_grows_with_the_post_and_is_all_without_rope_damping() -> None:
    rows = [ab.budget(0.0315, l_dp, 50) for l_dp in (1.0, 3.0)]
    assert rows[0]["converged"]["share"] < rows[1]["converged"]["share"]
    assert ab.budget(0.0, 1.0, 50)["converged"]["share"] == 1.0


def test_main_writes_the_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = ab.main(["--posts", "1", "--elements", "40", "--out", str(tmp_path)])
    text = (tmp_path / "authority_budget.md").read_text()
    assert len(rows) == 2 and text.count("\n| `") == 2 and "free_vibration" in text
    assert "c_p 0.0315, l_dp 1 m" in capsys.readouterr().out  # a line per row as it goes
    assert np.isfinite([r["converged"]["c_opt"] for r in rows]).all()
    with pytest.raises(SystemExit, match="--posts"):
        ab.main(["--posts", "500", "--out", str(tmp_path)])
