"""Leave-one-out residuals (Rippa's closed form) and the automatic smoothing choice."""

import numpy as np
import pytest

from workbench.core.rbf import rbf_fit
from workbench.fit.smoothing import choose_smoothing, loo_residuals


@pytest.mark.parametrize("kernel, smoothing", [("linear", 0.0), ("linear", 7.0), ("thin_plate", 0.0), ("gaussian", 0.01)])
def test_closed_form_equals_brute_force(kernel, smoothing):
    rng = np.random.default_rng(0)
    P = rng.normal(size=(15, 3)) * 40
    Q = P + rng.normal(size=P.shape) * 3
    w = rng.uniform(0.5, 2.0, len(P))
    e = loo_residuals(P, Q, kernel, 0.02 if kernel == "gaussian" else None, smoothing, w)
    for k in range(len(P)):
        keep = np.arange(len(P)) != k
        f = rbf_fit(P[keep], Q[keep], kernel, 0.02 if kernel == "gaussian" else None, smoothing, w[keep])
        np.testing.assert_allclose(e[k], Q[k] - f(P[k : k + 1])[0], atol=1e-8 * np.abs(Q).max())


def test_noisy_samples_of_a_smooth_map_get_smoothed():
    rng = np.random.default_rng(1)
    P = rng.uniform(-60, 60, size=(80, 3))
    smooth = P + 3 * np.sin(P / 30)
    lam_clean, _ = choose_smoothing(P, smooth)
    lam_noisy, table = choose_smoothing(P, smooth + rng.normal(size=P.shape) * 2.0)
    assert lam_noisy > lam_clean and lam_noisy > 0
    assert min(table["loo_rms"]) < table["loo_rms"][0]  # better than exact interpolation
