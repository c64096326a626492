from scenarios.apps.cli import main
from tools.verify_tuning import table, verify


def test_the_default_trial_verifies_to_the_shipped_default(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text('duration_s = 1.5\n[source]\ntype = "slalom"\n[algorithm]\ntype = "mpc"\n')
    assert main(["tune", str(scenario), "--trials", "1", "--workers", "1", "--study", str(tmp_path / "s")]) == 0
    rows = verify(str(tmp_path / "s"), 0, [str(scenario)], jobs=1)
    ((_, shipped, trial),) = rows
    assert shipped == trial  # trial 0 is the shipped default, and the runs are deterministic
    assert "| short | " in table(rows)
