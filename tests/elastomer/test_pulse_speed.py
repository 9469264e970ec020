"""The pulse-speed measure: synthetic travelling profiles of known speed, and the pulse scene."""

import numpy as np
import pytest

from analysis.pattern_class import pattern_features
from stchaos.elastomer.pulse_speed import PULSE_SPEED_MEASURE, measure_pulse_speed, pulse_speed
from stchaos.errors import InputError
from stchaos.models.targets import resolve_target


def _travelling(speed, length=10.0, n=128, t_end=4.0, frames=81):
    """An asymmetric pulse (steep front, long tail) moving rigidly at ``speed``, periodic on ``length``."""
    x = (np.arange(n) + 0.5) * length / n
    t = np.linspace(0.0, t_end, frames)
    rho, eps = [], []
    for ti in t:
        s = (x - 2.0 - speed * ti + length / 2) % length - length / 2  # distance to the pulse, periodic
        rho.append(0.2 + 8.0 * np.exp(-s ** 2 / 0.08) + 2.0 * np.exp(-(s + 0.4) ** 2 / 0.5))
        eps.append(-2.0 * np.exp(-(s - 0.1) ** 2 / 0.2) + 0.3 * np.sin(2 * np.pi * s / length))
    return np.array(rho), np.array(eps), t, length


@pytest.mark.parametrize("speed", [3.3, -5.62, 0.0])
def test_known_speed_by_three_measures(speed):
    rho, eps, t, L = _travelling(speed)
    r = pulse_speed(rho, t, L, eps=eps)
    # the pulse crosses the periodic boundary several times: every track is unwrapped
    for v in (r.speed, r.speed_centre, r.speed_correlation):
        assert v == pytest.approx(speed, abs=2e-3 * max(1.0, abs(speed)))
    assert r.position_rms < 0.1 * r.dx
    assert r.profile["rho"].max() == pytest.approx(rho.max(), rel=0.02)
    assert r.eps_min == pytest.approx(eps.min(), abs=0.05)
    assert 0.1 < r.width < 1.0


def test_profile_is_the_shape_in_the_comoving_frame():
    rho, eps, t, L = _travelling(2.5)
    r = pulse_speed(rho, t, L, eps=eps)
    assert r.profile["rho_spread"] < 0.02 * rho.max()  # a rigid pulse: every aligned frame is the mean
    assert abs(r.profile["xi"][np.argmax(r.profile["rho"])]) <= r.dx


def test_bad_frames_are_input_errors():
    rho, eps, t, L = _travelling(1.0)
    with pytest.raises(InputError, match="at least 3 frames"):
        pulse_speed(rho[:2], t[:2], L)
    bad = rho.copy()
    bad[3, 4] = np.nan
    with pytest.raises(InputError, match="NaN"):
        pulse_speed(bad, t, L)
    with pytest.raises(InputError, match="shape of rho"):
        pulse_speed(rho, t, L, eps=eps[:, :10])


def test_measure_options_are_checked():
    target = resolve_target("pulse")
    with pytest.raises(InputError, match="not an option of the pulse-speed measure"):
        PULSE_SPEED_MEASURE.check(target, {"exponents": 3})
    with pytest.raises(InputError, match="longer than the run"):
        PULSE_SPEED_MEASURE.check(target, {"t_total": 5.0, "t_window": 10.0})
    with pytest.raises(InputError, match="needs eps and rho"):
        PULSE_SPEED_MEASURE.check(resolve_target("lorenz63"), {})


def test_pulse_scene_speed_against_the_shift_measure():
    """The pulse scene (n = 256, fourth order, dt 5e-4) from its seed: one pulse by t = 16."""
    run = measure_pulse_speed("pulse", t_total=20.0, t_window=4.0, save_every=0.05)
    assert run.failure is None
    p = run.pulse
    f = run.simulation.fields()
    feats = pattern_features([f["rho"], f["eps"]], np.asarray(run.simulation.times), 10.0)
    # independent: the best rigid shifts of both fields (analysis.pattern_class)
    assert p.speed == pytest.approx(feats.speed, rel=2e-3)
    assert p.agreement < 2e-3 and p.position_rms < 0.2 * p.dx
    # the scene's speed documented in docs/phase-diagrams.md (windows 16-20 and 90-100): 5.621, 5.622
    assert abs(p.speed) == pytest.approx(5.621, abs=0.01)
    assert p.rho_max > 10 and p.eps_min < -1


def test_two_identical_pulses_are_tracked_on_half_the_period():
    """Two copies L/2 apart (what noise on L = 10 often gives): on the full period the maximum and the
    correlation peak would jump between them; tracked on L/2 all three measures recover the speed."""
    rho, eps, t, L = _travelling(-4.1)
    half = rho.shape[1] // 2
    rho2 = 0.5 * (rho + np.roll(rho, half, axis=1))
    eps2 = 0.5 * (eps + np.roll(eps, half, axis=1))
    r = pulse_speed(rho2, t, L, eps=eps2)
    assert r.copies == 2
    for v in (r.speed, r.speed_centre, r.speed_correlation):
        assert v == pytest.approx(-4.1, abs=1e-2)
    assert r.position_rms < 0.1 * r.dx
    one = pulse_speed(rho, t, L)
    assert one.copies == 1 and r.width == pytest.approx(one.width, abs=one.dx)
