"""ISA 1976 against the published table (physics notes: US Standard Atmosphere 1976)."""

import numpy as np
import pytest

from aether_fdm.physics.atmosphere import density_kgpm3, density_scalar, pressure_pa, temperature_k


@pytest.mark.parametrize(
    "altitude_m, t_k, p_pa, rho",
    [
        (0.0, 288.15, 101325.0, 1.2250),
        (18000.0, 216.65, 7565.0, 0.12165),
        (20000.0, 216.65, 5529.0, 0.08891),
        (21000.0, 217.58, 4729.0, 0.07571),
        (22000.0, 218.57, 4047.0, 0.06451),
    ],
)
def test_us76_table(altitude_m, t_k, p_pa, rho):
    assert temperature_k(altitude_m) == pytest.approx(t_k, abs=0.01)
    assert pressure_pa(altitude_m) == pytest.approx(p_pa, rel=2e-4)
    assert density_kgpm3(altitude_m) == pytest.approx(rho, rel=2e-4)


def test_array_call_matches_scalar_call():
    h = np.linspace(-1000.0, 40000.0, 36).reshape(3, 12, 1)
    batched = density_kgpm3(h)
    assert batched.shape == h.shape
    assert np.array_equal(batched.ravel(), [density_scalar(v) for v in h.ravel()])


def test_density_falls_monotonically_through_the_stratosphere():
    rho = density_kgpm3(np.linspace(0.0, 80000.0, 801))
    assert np.all(np.diff(rho) < 0)
