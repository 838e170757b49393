"""``deafm fe ...`` commands and the convergence table."""

import json

import numpy as np
import pytest

from deafm_fe.convergence import h_study, study
from deafm.cli import main


def test_cli_commands_run_and_report(capsys, tmp_path):
    assert main(["fe", "modes", "--set", "n_elements=8", "--k", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["omega"]) == 2 and 41.0 < out["omega"][0] < 41.3  # omega0 ~ 41.12 (Section 5)
    assert main(["fe", "static", "--preset", "ref42", "--set", "n_elements=2", "--curve", "0.5e-9", "20e-9",
                 "--plot", str(tmp_path / "c.png")]) == 0
    assert "fold: Z* = 1.27717713e-09 m" in capsys.readouterr().out and (tmp_path / "c.png").exists()
    assert main(["fe", "simulate", "--set", "n_elements=4", "--t-end", "0.05", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == 0 and out["W"][0] == pytest.approx(1e-4, rel=1e-3)  # 4 elements: h^4 ~ 7e-5
    assert main(["fe", "critical-voltage", "--set", "n_elements=4", "--set", "formulation=variational"]) == 0
    assert "divergence" in capsys.readouterr().out
    assert main(["fe", "convergence", "--n-list", "2", "4", "8"]) == 0
    assert "GCI" in capsys.readouterr().out


def test_convergence_table_recovers_a_known_order_and_limit():
    # q(h) = 3 + 2 h^4: observed order 4, Richardson value 3 (exact for a pure power), GCI ~ error
    h = np.array([0.4, 0.2, 0.1])
    t = study(h, 3 + 2 * h**4)
    assert t.observed_order == pytest.approx(4.0, rel=1e-10)
    assert t.extrapolated == pytest.approx(3.0, rel=1e-12)
    assert t.safety_factor == 1.25 and t.gci == pytest.approx(1.25 * 2 * 0.1**4 / (3 + 2e-4), rel=1e-6)
    assert t.order[1:] == pytest.approx([4.0, 4.0], rel=1e-9)
    # non-constant refinement ratio (Celik et al. 2008 iteration)
    h = np.array([0.5, 0.3, 0.1])
    assert study(h, 1 + h**2).observed_order == pytest.approx(2.0, rel=1e-8)
    with pytest.raises(ValueError, match="decreasing"):
        study([0.1, 0.2], [1.0, 2.0])
    with pytest.raises(ValueError, match="n_elements_list"):
        h_study(lambda n: 1.0, [4, 2])
