"""``jetcore compare`` and ``jetcore fit``: JSON keys, files in and out, exit codes, one-line errors."""

import json

import numpy as np
import pytest

from jetcore import cli
from jetcore.cli import data as cli_data
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector
from jetcore.data.synthetic import table
from jetcore.models.jet.kind import PAPER_TIMES_MS as JET_PAPER_TIMES_MS

CHART_MS = np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10)
METRIC_KEYS = {"rms", "mae", "max_abs", "r2", "chi2_per_dof"}


def test_the_commands_are_registered():
    assert cli_data.add_compare in cli.COMMANDS and cli_data.add_fit in cli.COMMANDS


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli_data")
    truth = GasInjector.paper()
    table(truth, pressures_bar=9, injection_times_ms=CHART_MS, std=0.05, seed=1).write_csv(d / "p9.csv")
    table(truth, pressures_bar=[8, 10], injection_times_ms=CHART_MS, std=0.05, seed=2).write_csv(d / "p8_10.csv")
    table(JetInjector(), std=0.05, seed=3, times_ms=JET_PAPER_TIMES_MS).write_csv(d / "jet.csv")
    start = truth.with_params(g3=1.34, a_fo_m2=2.05e-6)
    (d / "start.json").write_text(json.dumps(start.to_dict()))
    (d / "bad.csv").write_text("model,experiment,pressure_bar,injection_time_ms,quantity,time_ms,value,std\n"
                               "gas_injector,e1,9,1.0,injected_mass,,1.9,0.05\n"
                               "gas_injector,e2,9,1.05,injected_mass,,2.1,-0.05\n")
    (d / "broken.json").write_text('{"model": "gas", "params": {')
    return d


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_compare_json(files, capsys):
    code, out, err = run(capsys, "compare", files / "p9.csv", "--params", files / "start.json", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert METRIC_KEYS <= set(d["metrics"])
    assert d["metrics"]["n"] == 101 and d["model"] == "gas_injector"
    labels = [r["label"] for r in d["regions"]]
    assert "injected_mass, 9 bar" in labels and any("bounce zone" in s for s in labels)


def test_compare_text_and_plot(files, capsys, tmp_path):
    png = tmp_path / "compare.png"
    code, out, _ = run(capsys, "compare", files / "jet.csv", "--plot", png)
    assert code == 0
    assert "overall: RMS" in out and "coil_position, 0-5 ms" in out
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_fit_json_keys_out_file_and_validation(files, capsys, tmp_path):
    out_json = tmp_path / "fitted.json"
    code, out, err = run(capsys, "fit", files / "p9.csv", "--params", files / "start.json", "--free", "g3",
                         "a_fo_m2", "--validate", files / "p8_10.csv", "--out", out_json, "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d["params"]) == {"g3", "a_fo_m2"} and set(d["stderr"]) == {"g3", "a_fo_m2"}
    for key in ("metrics_before", "metrics_after", "validation"):
        assert METRIC_KEYS <= set(d[key]), key
    assert d["metrics_after"]["chi2_per_dof"] < 0.2 * d["metrics_before"]["chi2_per_dof"]
    assert 0.7 < d["validation"]["chi2_per_dof"] < 1.4
    assert "fit: model call" in err  # progress on stderr, stdout is the one JSON object
    # the written model reads back through --params and reproduces the fitted errors
    fitted = json.loads(out_json.read_text())
    assert fitted["params"]["g3"] == d["params"]["g3"]
    code, out, _ = run(capsys, "compare", files / "p9.csv", "--params", out_json, "--json")
    assert code == 0
    assert json.loads(out)["metrics"]["rms"] == pytest.approx(d["metrics_after"]["rms"], rel=1e-12)


def test_fit_without_validation_and_quiet(files, capsys):
    code, out, err = run(capsys, "fit", files / "p9.csv", "--params", files / "start.json", "--free", "g3=1:2",
                         "--json", "--quiet")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert d["validation"] is None and d["free"] == [{"name": "g3", "lower": 1.0, "upper": 2.0, "scale": 1.3, "unit": "1"}]


def test_fit_text_default_free_set_and_plot(files, capsys, tmp_path):
    png = tmp_path / "fit.png"
    code, out, err = run(capsys, "fit", files / "jet.csv", "--plot", png, "--quiet")
    assert code == 0 and err == ""
    for name in ("preload_force_N", "coil_damping_N_s_m", "viscous_friction_N_s_m"):
        assert name in out
    assert "before: RMS" in out and "after:  RMS" in out
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_fit_nelder_mead(files, capsys):
    code, out, _ = run(capsys, "fit", files / "p9.csv", "--params", files / "start.json", "--free", "g3",
                       "--method", "nelder-mead", "--max-calls", "60", "--json", "--quiet")
    assert code == 0
    d = json.loads(out)
    assert d["method"] == "nelder-mead" and d["metrics_after"]["mae"] < d["metrics_before"]["mae"]


@pytest.mark.parametrize("command", ["compare", "fit"])
def test_bad_data_file_is_one_line_and_exit_2(files, capsys, command):
    code, out, err = run(capsys, command, files / "bad.csv", "--quiet" if command == "fit" else "--json")
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert err == f"jetcore: error: {files / 'bad.csv'}:3: column std: std = -0.05 is negative\n"


@pytest.mark.parametrize("args, message", [
    (["fit", "{d}/p9.csv", "--params", "{d}/broken.json"], "broken.json:1: not valid JSON"),
    (["compare", "{d}/p9.csv", "--params", "{d}/missing.json"], "No such file"),
    (["fit", "{d}/p9.csv", "--free", "bogus"], "no plausible range"),
    (["fit", "{d}/p9.csv", "--free", "g3=2:1"], "LO < HI"),
    (["fit", "{d}/p9.csv", "--validate", "{d}/jet.csv"], "holds jet_injector data"),
    (["compare", "{d}/jet.csv", "--params", "{d}/start.json"], "holds a 'gas_injector' model"),
])
def test_bad_arguments_are_one_line_and_exit_2(files, capsys, args, message):
    code, out, err = run(capsys, *[a.format(d=files) for a in args])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("jetcore: error: ") and message in err


def test_usage_errors_exit_2(files, capsys):
    code, _, err = run(capsys, "fit", files / "p9.csv", "--starts", "0")
    assert code == 2 and err.count("\n") == 1
    code, _, err = run(capsys, "fit", files / "p9.csv", "--method", "simplex")
    assert code == 2 and err.count("\n") == 1


def test_ctrl_c_reports_the_best_point_and_exits_130(files, capsys, monkeypatch):
    class Interrupting:
        def __init__(self):
            self.n = 0

        def __call__(self, calls, cost):
            self.n += 1
            if self.n == 4:
                raise KeyboardInterrupt

    monkeypatch.setattr(cli_data, "FitProgress", Interrupting)
    code, out, err = run(capsys, "fit", files / "p9.csv", "--params", files / "start.json", "--free", "g3",
                         "a_fo_m2", "--json")
    assert code == 130
    d = json.loads(out)
    assert d["interrupted"] is True and d["metrics_after"]["rms"] < d["metrics_before"]["rms"]
    assert err == "jetcore: interrupted: reported the best point so far\n"


GAS_ROW_HEADER = "model,experiment,pressure_bar,injection_time_ms,supply_voltage_V,temperature_K,quantity,time_ms,value,std\n"


@pytest.mark.parametrize("command", ["compare", "fit", "diagnose"])
@pytest.mark.parametrize("row, column, words", [
    ("0.5,2,13,293,injected_mass,", "pressure_bar", "pressure_bar = 0.5 bar is not above the model's ambient pressure 1 bar"),
    ("1e300,2,13,293,injected_mass,", "pressure_bar", "pressure_bar = 1e+300 bar of experiment e1 is outside"),
    ("9,1e6,13,293,injected_mass,", "injection_time_ms", "injection_time_ms = 1e+06 ms of experiment e1 is outside"),
    ("9,2,13,1e9,injected_mass,", "temperature_K", "temperature_K = 1e+09 K of experiment e1 is outside"),
    ("9,2,1e-9,293,injected_mass,", "supply_voltage_V", "supply_voltage_V = 1e-09 V of experiment e1 is outside"),
    ("9,2,13,293,current,-1", "time_ms", "time_ms = -1 ms of experiment e1 is outside"),
])
def test_a_row_the_model_cannot_run_is_exit_2_naming_file_line_and_experiment(tmp_path, capsys, command, row, column,
                                                                               words):
    path = tmp_path / "row.csv"
    path.write_text(GAS_ROW_HEADER + "gas_injector,e0,9,2,13,293,injected_mass,,5,0.05\n"
                    f"gas_injector,e1,{row},1.0,0.05\n")
    code, out, err = run(capsys, command, path, *(["--quiet"] if command != "compare" else []))
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith(f"jetcore: error: {path}:3: column {column}: ") and words in err, err
    assert "experiment e1" in err


@pytest.mark.parametrize("failure, what", [(RuntimeError("Zeno guard: 65 events within one instant"),
                                             "integration failed"), (ZeroDivisionError("division by zero"),
                                                                     "ZeroDivisionError")])
def test_an_internal_error_is_exit_1_one_line_asking_for_a_report(files, capsys, monkeypatch, failure, what):
    def broken(args):
        raise failure

    monkeypatch.setattr(cli_data, "_cmd_compare", broken)
    code, out, err = run(capsys, "compare", files / "p9.csv")
    assert code == 1 and out == "" and err.count("\n") == 1
    assert err.startswith(f"jetcore: internal error ({what}): {failure}; ") and "please report it" in err


def test_the_exit_codes_are_in_the_help(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and cli.EPILOG.split(";")[0] in " ".join(out.split())
