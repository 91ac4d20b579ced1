"""The Figure 5 look-alike: the loops are drawn (and the data behind them agree)."""

import numpy as np
from fem.models.figures import cyclic_loop, figure5
from fem.models.oracle import series_response
from matplotlib.image import imread


def test_figure5_draws_each_amplitude(tmp_path):
    path = tmp_path / "f5.png"
    figure5(path, amplitudes=(25.0, 75.0))
    image = imread(path)
    assert image.shape[1] > 1.8 * image.shape[0]  # two panels side by side
    assert image.std() > 0.05  # not blank


def test_cyclic_loop_data_follow_the_closed_form():
    u, f, series = cyclic_loop(75.0)
    assert np.max(np.abs(u)) == 75.0
    exact = series_response(series, u).F / series.W
    assert np.percentile(np.abs(f - exact), 90) < 0.001
