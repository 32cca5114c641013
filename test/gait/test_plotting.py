"""The run plot's legend names the reference the run stepped on (gait.plotting)."""

from __future__ import annotations

from balance_estimators.gait import runner
from balance_estimators.gait.plotting import reference_label


def test_the_reference_label_names_the_stepping_reference() -> None:
    assert reference_label(runner.scenario(reference="fpe3d")) == "reference (filtered FPE3D)"
    assert reference_label(runner.scenario()) == "reference (filtered SFPE)"


def test_a_walking_run_names_the_walking_reference_when_it_differs() -> None:
    walk = ((0.5, 0.1, 0.0),)
    assert (
        reference_label(runner.scenario(cmd_vel=walk))
        == "reference (filtered SFPE; walking ICP)"  # the default walker
    )
    same = runner.scenario(cmd_vel=walk, gait={"walk_reference": "same"})
    assert reference_label(same) == "reference (filtered SFPE)"
    sfpe = runner.scenario(cmd_vel=walk, reference="icp", gait={"walk_reference": "sfpe"})
    assert reference_label(sfpe) == "reference (filtered ICP; walking SFPE)"
    stop_only = runner.scenario(cmd_vel=((0.5, 0.0, 0.0),))
    assert reference_label(stop_only) == "reference (filtered SFPE)"
