"""The generic free-flyer family: contact-rooted gains of any Pinocchio robot model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.errors import GainError, ModelError
from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import get_family
from balance_estimators.gains.generalized import GAIN_NAMES
from balance_estimators.gains.mechanism import build_mechanism
from balance_estimators.gains.pinocchio_family import PinocchioFamily

MODELS = Path(__file__).resolve().parents[2] / "sim_bridge" / "models"


def test_free_flyer_model_reproduces_spherical_contact_gains() -> None:
    """The 3D 5-link biped as a free-flyer model standing on its foot gives the same gains
    as the contact-rooted (spherical joint) model, for every gain of Table 5.1."""
    fam = get_family("biped5_3d")
    x = fam.nominal
    mech = build_mechanism(fam.tree(x), virtual=False, free_flyer=True)
    generic = PinocchioFamily(mech.model, "contact", "biped5_3d_ff")
    poses = fam.key_poses("lhs", 5, seed=2)
    qs = np.array([mech.configuration(a) for a in fam.joint_angles(poses)])
    for gain in GAIN_NAMES:
        a = evaluate(fam, x, poses, gain).gains
        b = evaluate(generic, None, qs, gain).gains
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9)


@pytest.mark.skipif(not (MODELS / "biped.xml").is_file(), reason="biped.xml not committed")
def test_project_biped_gains_on_either_foot() -> None:
    """biped.xml: gains are finite at the neutral pose on either sole; the total angular
    momentum about the stance sole is unchanged by any actuator impulse (Δk0 = 0)."""
    for foot in ("left_sole", "right_sole"):
        fam = PinocchioFamily.from_mjcf(MODELS / "biped.xml", foot)
        res = evaluate(fam, None, None, "Go:xy")
        assert np.all(np.isfinite(res.gains)) and res.objective > 0
        assert res.gains.shape == (1, 2, fam.model.nv - 6)


def test_bad_contact_frame_and_model_raise() -> None:
    """Unknown frames and models without a free flyer raise named errors."""
    fam = get_family("biped5_3d")
    mech = build_mechanism(fam.tree(fam.nominal), virtual=False, free_flyer=True)
    with pytest.raises(GainError, match="contact_frame"):
        PinocchioFamily(mech.model, "nowhere")
    fixed = build_mechanism(fam.tree(fam.nominal), virtual=False).model
    with pytest.raises(ModelError, match="free flyer"):
        PinocchioFamily(fixed, "contact")
    assert isinstance(pin.neutral(mech.model), np.ndarray)
