from importlib import resources

import numpy as np
import pytest

from auvtrack.learning.example import (
    load_munk_dataset,
    make_munk_dataset,
    munk_sound_speed,
    run_example,
    write_munk_csv,
)


def test_munk_relation_at_independent_points():
    # Hand-evaluated from c = 1500 (1 + 0.00737 (zt - 1 + exp(-zt))), zt = 2 (z - 1300) / 1300:
    # z = 0 gives zt = -2 and c = 1500 (1 + 0.00737 (e^2 - 3)).
    assert munk_sound_speed(0.0) == pytest.approx(1500.0 * (1.0 + 0.00737 * (np.e**2 - 3.0)))
    assert munk_sound_speed(1300.0) == pytest.approx(1500.0)  # channel axis, the minimum
    z = np.linspace(0.0, 5000.0, 2001)
    assert z[np.argmin(munk_sound_speed(z))] == pytest.approx(1300.0, abs=2.5)


def test_shipped_file_is_small_and_documents_its_provenance():
    path = resources.files("auvtrack").joinpath("data", "munk_sound_speed.csv")
    text = path.read_text()
    assert len(text.encode()) < 200_000
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert any("Munk" in line and "1974" in line for line in header)
    assert any("make_munk_dataset(n=400, noise_std=0.5" in line for line in header)


def test_shipped_file_regenerates_exactly(tmp_path):
    shipped = resources.files("auvtrack").joinpath("data", "munk_sound_speed.csv").read_text()
    assert write_munk_csv(tmp_path / "again.csv").read_text() == shipped


def test_shipped_data_follow_the_relation_with_the_stated_noise():
    data = load_munk_dataset()
    assert len(data) == 400
    np.testing.assert_allclose(data["munk_sound_speed_m_s"], munk_sound_speed(data["depth_m"]),
                               atol=1e-3)
    noise = data["sound_speed_m_s"] - data["munk_sound_speed_m_s"]
    assert abs(noise.mean()) < 0.1  # 4 standard errors of the mean for std 0.5 and n = 400
    assert 0.45 < noise.std() < 0.55
    assert make_munk_dataset(n=400).equals(make_munk_dataset(n=400))


def test_run_example_fits_prints_and_plots(tmp_path, capsys):
    result = run_example(tmp_path / "out")
    printed = capsys.readouterr().out
    assert "chosen C" in printed and "test RMSE" in printed
    # Noise std 0.5 m/s: the test RMSE against the measurements cannot be much below it,
    # and against the noise-free relation it must be well below it.
    assert 0.35 < result.test_rmse < 0.65
    assert result.test_rmse_vs_relation < 0.2
    assert (result.n_train, result.n_test) == (300, 100)
    assert result.figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert result.figure.stat().st_size > 10_000


def test_run_example_rejects_bad_split(tmp_path):
    with pytest.raises(ValueError, match="test_fraction=1.5"):
        run_example(tmp_path, test_fraction=1.5)
