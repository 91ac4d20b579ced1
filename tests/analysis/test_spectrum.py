"""Response spectra (fem.spectrum) against an independent implementation (eqsig's Nigam-Jennings
solver), a closed form (RotD100 of two equal components), and the two traps: the free vibration
after a record's end, and a short-period peak between samples."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from fem.models.ground_motions import DATA, el_centro

from fem import spectrum
from fem.cli import main
from fem.groundmotion import GroundMotion

eqsig_sdof = pytest.importorskip("eqsig.sdof")

LONG = np.array([0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0])


def reference(values, dt, periods, upsample=1, pad=0.0):
    """eqsig's Sa of `values` followed by `pad` s of zeros, the record linearly interpolated
    to dt / upsample first (exact for a record linear between samples)."""
    a = np.concatenate([values, np.zeros(int(round(pad / dt)))])
    if upsample > 1:
        t = np.arange((len(a) - 1) * upsample + 1) / upsample
        a = np.interp(t, np.arange(len(a)), a)
    return eqsig_sdof.pseudo_response_spectra(a, dt / upsample, periods, 0.05)[2]


@pytest.mark.parametrize("component", ["180", "270"])
def test_el_centro_matches_eqsig_at_long_periods(component):
    gm = el_centro(component)
    ours = spectrum.pseudo_acceleration(gm, LONG)
    ref = reference(gm.values, gm.dt, LONG, upsample=10, pad=6.0)
    # the claim: 0.5 %; achieved: 2e-5 at 0.5 s and 4e-6 at 1 s, the reference's own
    # sampling error there (at T / 500 a sampled peak is up to 1 - cos(pi / 500) = 2e-5 low)
    assert np.max(np.abs(ours / ref - 1)) < 5e-5
    assert np.max(np.abs(ours[2:] / ref[2:] - 1)) < 1e-5


def test_nga_west2_record_matches_eqsig():
    from fem.groundmotion import read_at2

    gm = read_at2(DATA / "RSN249_MAMMOTH.L_L-FIS000.AT2")
    ours = spectrum.pseudo_acceleration(gm, LONG)
    ref = reference(gm.values, gm.dt, LONG, upsample=4, pad=6.0)
    assert np.max(np.abs(ours / ref - 1)) < 5e-5  # the reference: 3e-5 low at 0.5 s (T / 400)


def test_free_vibration_after_the_end_is_counted():
    """The first 3 s of El Centro 180: at 2-5 s the largest response comes after the end, so
    the record alone (no free vibration, as eqsig without padding) is well below."""
    gm = el_centro("180")
    short = GroundMotion(gm.values[:301], gm.dt, name="first 3 s")
    ours = spectrum.pseudo_acceleration(short, LONG)
    padded = reference(short.values, gm.dt, LONG, upsample=10, pad=6.0)
    record_only = reference(short.values, gm.dt, LONG, upsample=10)
    assert np.max(np.abs(ours / padded - 1)) < 5e-5  # the reference: 2e-5 low at 0.5 s (T / 500)
    assert np.min(ours[4:] / record_only[4:]) > 1.1  # >10 % missed without the free vibration


def test_short_period_peak_between_samples():
    """At 0.1 s on El Centro 180 (dt = 0.01 s, 10 samples a period) the sampled peak is 0.33 %
    low; the refined one agrees with the record solved at dt / 20."""
    gm = el_centro("180")
    T = np.array([0.1])
    ours = spectrum.pseudo_acceleration(gm, T)[0]
    sampled = reference(gm.values, gm.dt, T)[0]
    fine = reference(gm.values, gm.dt, T, upsample=20)[0]
    assert ours / sampled - 1 == pytest.approx(0.0033, abs=0.0002)
    assert ours / fine - 1 == pytest.approx(0.0, abs=3e-5)  # achieved -9e-6


def test_rotd100_of_equal_components_is_sqrt2_times_sa():
    """u_y = u_x: the resultant is sqrt(2) |u_x| at every instant (closed form)."""
    gm = el_centro("180")
    result = spectrum.spectra([gm, gm], LONG, names=["a", "b"])
    assert result.rotd100 == pytest.approx(math.sqrt(2) * result.psa["a"], rel=1e-12)
    assert result.srss == pytest.approx(math.sqrt(2) * result.psa["a"], rel=1e-12)


def test_rotd100_bounds_of_a_real_pair():
    x, y = el_centro("180"), el_centro("270")
    result = spectrum.spectra([x, y], LONG)
    sa_x, sa_y = result.psa.values()
    assert np.all(result.rotd100 >= np.maximum(sa_x, sa_y) * (1 - 1e-12))
    assert np.all(result.rotd100 <= result.srss * (1 + 1e-12))


def test_cli_json_layout_and_plot(tmp_path):
    plot = tmp_path / "spectra.png"
    out = CliRunner().invoke(main, ["spectrum", str(DATA / "I-ELC180.AT2"),
                                    str(DATA / "I-ELC270.AT2"), "--periods", "1,2",
                                    "--json", "--plot", str(plot)])
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)
    assert set(data) == {"periods_s", "damping", "psa_g", "rotd100_g", "srss_g"}
    assert data["periods_s"] == [1.0, 2.0] and data["damping"] == 0.05
    assert list(data["psa_g"]) == ["I-ELC180", "I-ELC270"]
    assert data["psa_g"]["I-ELC180"][1] == pytest.approx(0.18699, rel=1e-4)
    assert plot.stat().st_size > 1000


@pytest.mark.parametrize("args, message", [
    (["--periods", "1,x"], "--periods"),
    (["--periods", "0,1"], "periods must be positive"),
    (["--damping", "1.5"], "damping"),
])
def test_cli_bad_input_is_one_line(args, message):
    out = CliRunner().invoke(main, ["spectrum", str(DATA / "I-ELC180.AT2"), *args])
    assert out.exit_code == 1
    assert message in out.output and out.output.count("\n") == 1
