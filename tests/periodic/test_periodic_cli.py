"""The periodic subcommands: deafm rom frc --method hb, rom/fe stability-chart, fe frc, fe backbone."""

import csv
import json

from deafm.cli import main


def _run(capsys, argv):
    assert main(argv) == 0
    return capsys.readouterr()


def test_rom_frc_hb_json_csv(capsys, tmp_path):
    f = tmp_path / "frc.csv"
    out = _run(capsys, ["rom", "frc", "--method", "hb", "--set", "c=0.1", "--set", "phi_ac=20",
                        "--harmonics", "3", "--max-points", "20", "--json", "--csv", str(f)])
    d = json.loads(out.out)
    assert d["branches"][0]["end_reason"] in ("range done", "point limit")
    lines = f.read_text().splitlines()
    assert lines[0].startswith("# params: ")  # the replayable parameters (deafm.cli_common.emit)
    assert json.loads(lines[0][len("# params: "):])["phi_ac"] == 20.0
    rows = list(csv.reader(lines[1:]))
    assert rows[0] == ["branch", "subharmonic", "Omega", "amplitude_m", "stable"] and len(rows) > 5


def test_rom_frc_default_is_still_eq46(capsys):
    d = json.loads(_run(capsys, ["rom", "frc", "--set", "phi_ac=20", "--set", "c=0.1", "--json",
                                 "--n", "20"]).out)
    assert "kappa" in d and "branches" not in d


def test_stability_charts_and_fe_commands(capsys, tmp_path):
    f = tmp_path / "chart.csv"
    out = _run(capsys, ["rom", "stability-chart", "--set", "c=0.1", "--n-omega", "8", "--n-phi", "3",
                        "--omega-min", "81.8", "--omega-max", "82.8", "--phi-min", "10",
                        "--phi-max", "30", "--csv", str(f), "--quiet"])
    assert "period-doubling" in out.out
    assert len(list(csv.reader(f.read_text().splitlines()[1:]))) == 1 + 8 * 3  # after the params line
    out = _run(capsys, ["fe", "stability-chart", "--set", "n_elements=4", "--set", "c=0.1", "--n-omega", "6",
                        "--n-phi", "2", "--omega-min", "81.5", "--omega-max", "83.5", "--quiet", "--json"])
    assert json.loads(out.out)["n_elements"] == 4
    out = _run(capsys, ["fe", "backbone", "--set", "n_elements=4", "--n", "2", "--json"])
    d = json.loads(out.out)
    assert d["omega"][1] < d["omega"][0]  # paper BC: softening
    out = _run(capsys, ["fe", "frc", "--set", "n_elements=4", "--set", "c=0.1", "--set", "phi_ac=20",
                        "--harmonics", "2", "--max-points", "5", "--quiet"])
    assert "branch 0" in out.out


def test_rom_frc_shooting_agrees_with_hb(capsys, tmp_path):
    """The stepped shooting sweep against the HB continuation on the same model (trivial response
    near the primary resonance, where both are single-valued)."""
    import numpy as np

    f = tmp_path / "sh.csv"
    common = ["rom", "frc", "--set", "c=0.1", "--set", "phi_ac=20", "--omega-min", "40.5",
              "--omega-max", "41.5", "--json", "--quiet"]
    sh = json.loads(_run(capsys, common + ["--method", "shooting", "--n", "4", "--csv", str(f)]).out)
    assert sh["end_reason"] == "range done" and all(sh["stable"]) and len(sh["Omega"]) == 4
    hb = json.loads(_run(capsys, common + ["--method", "hb", "--harmonics", "5", "--no-switch"]).out)
    b = hb["branches"][0]
    ref = np.interp(sh["Omega"], b["Omega"], b["amplitude_m"])
    assert np.max(np.abs(np.array(sh["amplitude_m"]) / ref - 1)) < 1e-3  # HB points interpolated
    assert len(list(csv.reader(f.read_text().splitlines()[1:]))) == 5  # header + 4 rows after the params line


def test_frequency_shift_commands(capsys, tmp_path):
    """deafm rom|fe frequency-shift: text, JSON with the grid, CSV one row per (Z, amplitude), plot."""
    f, png = tmp_path / "fm.csv", tmp_path / "fm.png"
    d = json.loads(_run(capsys, ["rom", "frequency-shift", "--n-z", "3", "--amplitude", "4e-9", "8e-9",
                                 "--json", "--csv", str(f), "--plot", str(png)]).out)
    assert len(d["Z"]) == 3 and len(d["amplitude"]) == 2 and d["params"]["c"] == 0.0
    assert all(v < 0 for row in d["delta_f_hz"] for v in row)
    rows = list(csv.DictReader(f.read_text().splitlines()[1:]))
    assert len(rows) == 6 and float(rows[0]["Z_m"]) == d["Z"][0] and png.stat().st_size > 0
    out = _run(capsys, ["fe", "frequency-shift", "--set", "n_elements=4", "--n-z", "2", "--amplitude", "5e-9",
                        "--z-min", "8e-9", "--z-max", "30e-9"])
    assert "first-order formula error" in out.out and "Z =        8 nm" in out.out
    assert main(["rom", "frequency-shift", "--z-min", "3e-8", "--z-max", "2e-8"]) != 0
    assert "--z-min" in capsys.readouterr().err
