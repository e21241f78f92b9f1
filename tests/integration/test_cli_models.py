"""The model commands of the CLI (``jetcore chart``, ``jetcore jet``): JSON contracts, errors as
one line with exit code 2, figures written, and the chart analysis helpers."""

import json

import numpy as np
import pytest

from jetcore import cli
from jetcore.cli import demo, models
from jetcore.models.gas.chart import linear_from_ms, non_monotonic_zones_ms, pulse_grid_ms
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_the_commands_are_registered():
    assert models.add_chart in cli.COMMANDS and models.add_jet in cli.COMMANDS


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_chart_json_contract(capsys):
    code, out, err = run(capsys, "chart", "--pressure-bar", "9", "--from-ms", "1.5", "--to-ms", "3",
                         "--step-ms", "0.25", "--json")
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 1
    o = json.loads(lines[0])
    assert o["pressure_bar"] == 9.0
    assert o["injection_time_ms"] == [1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0]
    masses = o["injected_mass_mg"]
    assert len(masses) == len(o["injection_time_ms"])
    # The same numbers as the library call.
    expected = GasInjector.paper().chart(np.array(o["injection_time_ms"]), 9.0)
    np.testing.assert_allclose(masses, expected, rtol=1e-12)
    assert all(m > 0 for m in masses)
    for a, b in o["non_monotonic_zones_ms"]:
        assert 1.5 <= a < b <= 3.0
    assert o["seconds"] >= 0


def test_chart_zones_and_linear_zone_at_9_bar(capsys):
    code, out, err = run(capsys, "chart", "--json")
    assert code == 0, err
    o = json.loads(out)
    t, m = np.array(o["injection_time_ms"]), np.array(o["injected_mass_mg"])
    assert len(t) == 101 and t[0] == 1.0 and t[-1] == 6.0
    zones = o["non_monotonic_zones_ms"]
    assert zones, "the 9 bar chart is non-monotonic below ~4 ms (paper 001)"
    for a, b in zones:  # every shaded span is a run of falling intervals
        inside = (t >= a) & (t <= b)
        assert np.all(np.diff(m[inside]) < 0)
    lin = o["linear_from_ms"]
    assert lin is not None and lin > max(b for _, b in zones)
    slope = np.diff(m[t >= lin]) / 0.05
    np.testing.assert_allclose(slope, o["full_open_rate_mg_per_ms"], rtol=0.01)


def test_chart_text_is_a_table(capsys):
    code, out, err = run(capsys, "chart", "--from-ms", "2", "--to-ms", "2.5", "--step-ms", "0.1",
                         "--integrator", "euler")
    assert code == 0, err
    rows = [ln for ln in out.splitlines() if ln.strip()[:1].isdigit()]
    assert len(rows) == 6
    assert "euler" in out.splitlines()[0]


def test_jet_json_contract(capsys):
    code, out, err = run(capsys, "jet", "--voltage", "304", "--duration-ms", "25", "--json")
    assert code == 0, err
    o = json.loads(out)
    for key in ("steady_jet_speed_m_s", "peak_jet_speed_m_s", "peak_pressure_MPa", "delivered_volume_uL",
                "peak_current_A"):
        assert isinstance(o[key], float), key
    summary = JetInjector().simulate(voltage=304, duration_ms=25).summary()
    for key, value in summary.items():
        assert o[key] == pytest.approx(value, rel=1e-12), key
    assert o["peak_jet_speed_m_s"] >= o["steady_jet_speed_m_s"] > 0
    assert any(label == "pulse_end" for _, label in o["events"])


@pytest.mark.parametrize("argv", [
    ["chart", "--pressure-bar", "-1"],
    ["chart", "--pressure-bar", "0.5"],  # below ambient: no outflow
    ["chart", "--from-ms", "5", "--to-ms", "1"],
    ["chart", "--step-ms", "0"],
    ["chart", "--step-ms", "-0.1"],
    ["chart", "--from-ms", "nan"],
    ["chart", "--pressure-bar", "9", "--rtol", "2"],
    ["chart", "--pressure-bar", "abc"],
    ["jet", "--duration-ms", "-1"],
    ["jet", "--voltage", "1e9"],
    ["jet", "--friction", "sticky"],
])
def test_bad_arguments_are_one_line_and_exit_2(capsys, argv):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err


def test_plots_are_written(capsys, tmp_path):
    chart_png = tmp_path / "chart.png"
    code, out, err = run(capsys, "chart", "--from-ms", "1.5", "--to-ms", "2.5", "--step-ms", "0.1",
                         "--json", "--plot", str(chart_png))
    assert code == 0, err
    assert json.loads(out)["plot"] == str(chart_png)
    assert chart_png.read_bytes()[:8] == PNG_MAGIC
    jet_png = tmp_path / "jet.png"
    code, out, err = run(capsys, "jet", "--duration-ms", "5", "--plot", str(jet_png))
    assert code == 0, err
    assert jet_png.read_bytes()[:8] == PNG_MAGIC


def test_plot_into_a_missing_directory_is_a_usage_error(capsys, tmp_path):
    code, out, err = run(capsys, "jet", "--duration-ms", "2", "--plot", str(tmp_path / "no" / "x.png"))
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_pulse_grid_and_zone_helpers():
    np.testing.assert_array_equal(pulse_grid_ms(1.0, 1.2, 0.05), [1.0, 1.05, 1.1, 1.15, 1.2])
    np.testing.assert_array_equal(pulse_grid_ms(1.0, 1.22, 0.1), [1.0, 1.1, 1.2])
    np.testing.assert_array_equal(pulse_grid_ms(2.0, 2.0, 0.1), [2.0])
    with pytest.raises(ValueError):
        pulse_grid_ms(0.0, 1e9, 1e-6)  # too many points
    t = [0, 1, 2, 3, 4, 5, 6]
    m = [0, 2, 1, 0.5, 3, 2, 4]
    assert non_monotonic_zones_ms(t, m) == [(1.0, 3.0), (4.0, 5.0)]
    assert non_monotonic_zones_ms(t, sorted(m)) == []
    m_lin = [0, 0.5, 3, 5, 7, 9, 11]
    assert linear_from_ms(t, m_lin, 2.0) == 2.0
    assert linear_from_ms(t, m_lin, 3.0) is None


def test_demo_stages_write_their_figures(tmp_path, capsys):
    demo.charts_stage(str(tmp_path), show_progress=True)
    demo.jet_stage(str(tmp_path), show_progress=False)
    out, err = capsys.readouterr()
    for name in ("gas_charts.png", "gas_pulses.png", "jet_shot.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC, name
    assert "[jetcore demo]" in err and "wrote" in err
    assert "8 bar" in out and "10 bar" in out and "steady jet speed" in out


def test_demo_diagnosis_stage_writes_its_figures_and_its_report_page(tmp_path, capsys):
    demo.diagnosis_stage(str(tmp_path), show_progress=True)
    out, err = capsys.readouterr()
    for name in ("diagnosis_base_fit.png", "diagnosis_error_falls.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC, name
    page = (tmp_path / "diagnosis.html").read_text()
    assert "<!DOCTYPE html>" in page[:200] and "eddy_current_lag" in page
    assert f"wrote {tmp_path / 'diagnosis.html'}" in err
    assert "eddy_current_lag" in out
