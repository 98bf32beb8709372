"""Mirror symmetry of the symmetric default jaw: mirrored drive gives mirrored motion."""

from __future__ import annotations

import numpy as np
import pytest

from envelope.config import parse_config, read_toml
from envelope.model.jaw import JawModel

from conftest import DEFAULT_TOML


def _pattern(seed, n):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 1.0, n) * (rng.uniform(size=n) < 0.5)


def _mirrored_runs(jaw, perm, u, duration=0.3):
    out = []
    for uu in (u, u[perm]):
        s = jaw.rest_state()
        jaw.advance(s, uu, duration)
        out.append(jaw.sample(s))
    return out


def test_mirror_permutation_is_a_left_right_swap(jaw, mirror_perm):
    names = jaw.muscle_names
    assert sorted(mirror_perm) == list(range(jaw.n_muscles))
    assert np.all(mirror_perm[mirror_perm] == np.arange(jaw.n_muscles))
    for i, j in enumerate(mirror_perm):
        assert names[i].rsplit("_", 1)[0] == names[j].rsplit("_", 1)[0] and i != j


def test_default_config_geometry_is_mirror_symmetric(jaw, mirror_perm):
    k = jaw.kernel
    flip = np.array([1.0, -1.0, 1.0])
    # exact mirror images in the TOML (same decimal strings with the sign of y flipped)
    np.testing.assert_array_equal(k.muscle_origin[mirror_perm], k.muscle_origin * flip)
    np.testing.assert_array_equal(k.muscle_insertion[mirror_perm], k.muscle_insertion * flip)
    np.testing.assert_array_equal(k.muscle_max_force[mirror_perm], k.muscle_max_force)
    assert jaw.com_rest[1] == 0.0 and jaw.incisor_body[1] == 0.0


@pytest.mark.parametrize("seed", [1, 7])
def test_mirrored_excitation_gives_mirrored_motion(jaw, mirror_perm, seed):
    """Measured |x_a - x_b|, |y_a + y_b|, |z_a - z_b| up to ~3e-10 m (seed 1): the default
    inertia tensor has small I_xy = -1.122 and I_yz = 1.345 kg mm^2 products, which a
    mirror-symmetric body would not have; with them zeroed the motion mirrors exactly."""
    u = _pattern(seed, jaw.n_muscles)
    assert np.abs(u - u[mirror_perm]).max() > 0.1  # the pattern really is asymmetric
    a, b = _mirrored_runs(jaw, mirror_perm, u)
    assert abs(a.incisor[1]) > 0.5e-3  # asymmetric enough to move the chin sideways
    # 1e-9 m (1e-6 mm): far below any physical effect, above the inertia-product asymmetry
    assert abs(a.incisor[0] - b.incisor[0]) < 1e-9
    assert abs(a.incisor[1] + b.incisor[1]) < 1e-9
    assert abs(a.incisor[2] - b.incisor[2]) < 1e-9
    np.testing.assert_allclose(a.condyle_left * [1, -1, 1], b.condyle_right, rtol=0, atol=1e-9)
    # azimuth and roll flip sign, elevation equal (rad; 1e-7 rad x 0.1 m lever ~ 1e-8 m)
    np.testing.assert_allclose(np.array(a.angles) * [-1, 1, -1], b.angles, rtol=0, atol=1e-7)


def test_mirrored_motion_exact_with_symmetric_inertia(mirror_perm):
    raw = read_toml(DEFAULT_TOML)
    inertia = raw["mandible"]["inertia_kg_mm2"]
    inertia[0][1] = inertia[1][0] = inertia[1][2] = inertia[2][1] = 0.0
    jaw = JawModel(parse_config(raw, str(DEFAULT_TOML)))
    u = _pattern(1, jaw.n_muscles)
    a, b = _mirrored_runs(jaw, mirror_perm, u)
    # exactly mirrored arithmetic up to summation-order rounding over ~5000 steps: 1e-12 m
    assert abs(a.incisor[0] - b.incisor[0]) < 1e-12
    assert abs(a.incisor[1] + b.incisor[1]) < 1e-12
    assert abs(a.incisor[2] - b.incisor[2]) < 1e-12
