"""A Monte Carlo case: the noisy three-neighbour rule's mean against the exact mean recursion,
errors shrinking as 1/sqrt(N), and the q-model's single-grain loads against the mean-field law."""

import numpy as np
import pytest

import forcelattice as fl
from conftest import SCENARIOS

NOISY = SCENARIOS / "noisy_three_neighbour.json"


@pytest.fixture(scope="module")
def ensembles():
    return {n: fl.run(NOISY, set={"samples": n}, threads=2) for n in (200, 800)}


def test_the_mean_agrees_with_the_exact_recursion_within_its_errors(ensembles):
    r = ensembles[800]
    m = r.mean_response
    # ray speeds measured from the Monte Carlo mean against the exact mean recursion's
    for meas, exact in zip(m.measured_rays, m.exact_rays):
        assert abs(meas.speed - exact.speed) < 5 * meas.speed_stderr + 1e-12
        assert abs(meas.diffusion - exact.diffusion) < 5 * meas.diffusion_stderr + 1e-12
    # the Monte Carlo mean against the exact mean recursion, site by site, at every depth
    b, exact = r.base, r.exact_mean.base
    assert b.force_z.sum() == pytest.approx(1.0, rel=1e-12)
    assert np.array_equal(b.x, exact.x)
    live = b.sigma_zz_stderr > 0  # sites the rays reach
    z = (b.sigma_zz - exact.sigma_zz)[live] / b.sigma_zz_stderr[live]
    assert live.sum() > 100 and np.abs(z).max() < 6
    assert np.mean(z**2) == pytest.approx(1.0, abs=0.3)  # errors of the right size (1.03 here)
    for p, q in zip(r.profiles, r.exact_mean.profiles):
        assert p.layer == q.layer
        live = p.sigma_zz_stderr > 0
        assert np.abs((p.sigma_zz - q.sigma_zz)[live] / p.sigma_zz_stderr[live]).max() < 6
    # the heat map of the exact mean (response.svg's data)
    assert r.response.source == "exact ensemble mean"
    assert r.response.sigma_zz.shape == (len(r.response.z), len(r.response.x))


def test_standard_errors_shrink_as_one_over_sqrt_n(ensembles):
    e200, e800 = (ensembles[n].base.sigma_zz_stderr for n in (200, 800))
    live = e800 > 0
    ratio = np.median(e200[live] / e800[live])
    assert ratio == pytest.approx(2.0, rel=0.2)


def test_q_model_loads_follow_the_mean_field_law():
    r = fl.run(SCENARIOS / "q_model_simplex.json", set={"samples": 60}, threads=2)
    h = r.force_histogram
    assert h.theory_name and h.counts.sum() + h.overflow + h.negative == h.total
    width = h.edges[1] - h.edges[0]
    # the density integrates to one and lies close to P(v) = 27 v^2 exp(-3v) / 2
    assert (h.density.sum() * width) == pytest.approx(1.0, abs=0.01)
    law = 27 * h.v**2 * np.exp(-3 * h.v) / 2
    assert np.allclose(h.theory, law, rtol=1e-12)
    l1 = np.abs(h.density - h.theory).sum() * width
    assert l1 < 0.1
