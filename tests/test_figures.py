"""``cowalk-figures``: each figure's numbers against eq. (6) and the collaboration targets."""

import json

from sim.figures import checks, lean_expected, main


def test_the_lean_expected_of_fig1a_is_eq_6():
    metrics = {"mass_kg": 39.0, "com_height_m": 0.72, "gravity": 9.81}
    assert abs(lean_expected("fig1a", metrics) - (-0.72 * 150.0 / (39.0 * 9.81))) < 1e-12
    assert abs(lean_expected("fig1b", metrics) - 90.0 / (39.0 * 9.81)) < 1e-12


def test_a_lean_off_by_more_than_5_percent_fails_its_check():
    base = {"mass_kg": 39.0, "com_height_m": 0.72, "gravity": 9.81, "fell": False}
    good = checks({"fig1a": {**base, "com_zmp_offset_m": [-0.28, 0.0]}})
    bad = checks({"fig1a": {**base, "com_zmp_offset_m": [-0.25, 0.0]}})
    assert [c.ok for c in good] == [True, True]
    assert [c.ok for c in bad] == [False, True]
    assert checks({"fig2_follower": {"error": "refused"}})[0].ok is False
    follower = checks({"fig2_follower": {"impedance_rms_rel": 0.2, "fell": False}})
    assert [(c.quantity, c.ok) for c in follower] == [("impedance_rms_rel", False), ("fell", True)]


def test_the_figures_command_runs_the_episodes_and_writes_the_table(tmp_path):
    status = main(
        ["--out", str(tmp_path), "--plant", "lipm", "--only", "fig1b", "fig3_leader", "fig3_leader_no_wrench"]
    )
    table = (tmp_path / "figures.md").read_text()
    assert status == 0, table
    assert "| fig1b | CoM - ZMP, x [m] |" in table and "| NO |" not in table
    assert "lateral sway / without the wrench" in table
    metrics = json.loads((tmp_path / "fig3_leader" / "metrics.json").read_text())
    assert metrics["formulation"] == "leader" and (tmp_path / "fig3_leader" / "plots").is_dir()
    assert (tmp_path / "figures.csv").read_text().startswith("figure,quantity,measured,expected,ok")
