"""Tolerance studies end to end (jetcore.tolerance, ``jetcore tolerance``): a real Dask cluster of
two worker processes gives bit for bit what the in-process threads give, for any chunk size;
the statistics are those of the sample; Sobol' indices reproduce analytic cases (the Ishigami
function, and the gas chart's flow area and temperature, whose effects on the mass are known in
closed form); a failing chunk is retried once and reported; bad arguments are one-line errors."""

import json
import logging
import math

import numpy as np
import pytest

from jetcore import cli
from jetcore.models import registry
from jetcore.tolerance import ChunkFailed, Space, run_study, tolerance_study
from jetcore.tolerance import engine
from jetcore.tolerance.sampling import MonteCarloSampler

GAS_STUDY = dict(spreads={"a_fo_m2": 0.05, "g4": 0.1, "xi": 0.1}, from_ms=1.5, to_ms=3.5, step_ms=0.5)
RUN_FIELDS = ("scheduler", "chunk", "n_chunks", "seconds")


def same_numbers(a, b):
    """Two reports agree in everything but how they ran."""
    strip = lambda r: {k: v for k, v in r.items() if k not in RUN_FIELDS}  # noqa: E731
    return json.dumps(strip(a), sort_keys=True) == json.dumps(strip(b), sort_keys=True)


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster with two worker processes, reached by its tcp:// address."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR, env={"RAYON_NUM_THREADS": "1"}) as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def threads_report():
    return tolerance_study("gas", samples=300, seed=5, chunk=64, **GAS_STUDY)


def test_two_worker_processes_give_what_threads_give(cluster, threads_report):
    assert cluster.startswith("tcp://")
    on_cluster = tolerance_study("gas", samples=300, seed=5, chunk=37, scheduler=cluster, **GAS_STUDY)
    assert on_cluster["scheduler"] == cluster and on_cluster["n_chunks"] == 9
    assert same_numbers(on_cluster, threads_report)


@pytest.mark.parametrize("chunk", [1000, 7])
def test_the_chunk_size_does_not_change_a_number(threads_report, chunk):
    assert same_numbers(tolerance_study("gas", samples=300, seed=5, chunk=chunk, **GAS_STUDY), threads_report)


def test_the_seed_sets_the_sample(threads_report):
    again = tolerance_study("gas", samples=300, seed=5, **GAS_STUDY)
    other = tolerance_study("gas", samples=300, seed=6, **GAS_STUDY)
    assert same_numbers(again, threads_report) and not same_numbers(other, threads_report)


def test_the_statistics_are_the_samples(threads_report):
    """Mean, std and quantiles as numpy gives them from every run of the same sample."""
    kind = registry.kind("gas")
    model = kind.default_model()
    names = tuple(GAS_STUDY["spreads"])
    outputs = kind.tolerance_outputs(model, names, from_ms=1.5, to_ms=3.5, step_ms=0.5)
    p = threads_report["parameters"]
    space = Space(names, tuple(p[n]["nominal"] for n in names), tuple(p[n]["low"] for n in names),
                  tuple(p[n]["high"] for n in names))
    masses, errors = outputs.evaluate(MonteCarloSampler(space, 300, 5).rows(0, 300))
    assert errors == [None] * 300 and threads_report["failed_samples"] == 0
    assert threads_report["injection_time_ms"] == [1.5, 2.0, 2.5, 3.0, 3.5]
    np.testing.assert_allclose(threads_report["mean"], masses.mean(axis=0), rtol=1e-13)
    np.testing.assert_allclose(threads_report["std"], masses.std(axis=0, ddof=1), rtol=1e-9)
    assert threads_report["min"] == masses.min(axis=0).tolist()
    for q, got in threads_report["quantiles"].items():
        exact = np.quantile(masses, float(q), axis=0, method="inverted_cdf")
        np.testing.assert_allclose(got, exact, rtol=threads_report["quantile_rel_resolution"])
    # The spread is real: the flow area alone moves the 3.5 ms mass by +-5 %.
    assert 0.02 < threads_report["std"][-1] / threads_report["mean"][-1] < 0.2


def test_a_failed_chunk_is_retried_once_and_reported(cluster, threads_report):
    retried = tolerance_study("gas", samples=300, seed=5, chunk=64, scheduler=cluster, fail_chunks={2: 1},
                              **GAS_STUDY)
    assert retried["retried_chunks"] == [2]
    (record,) = retried["failed_chunks"]
    assert record["chunk"] == 2 and record["rows"] == [128, 192] and "injected failure" in record["error"]
    assert same_numbers({**retried, "failed_chunks": [], "retried_chunks": []}, threads_report)
    with pytest.raises(ChunkFailed, match="chunk 1 .rows 64..127. failed twice"):
        tolerance_study("gas", samples=300, seed=5, chunk=64, fail_chunks={1: 2}, **GAS_STUDY)


class Ishigami:
    """The Ishigami function, a = 7, b = 0.1, as study outputs (one column)."""

    axis = ("quantity", ["ishigami"])
    quantity = "value"
    chunk_hint = 1000

    def evaluate(self, rows):
        x1, x2, x3 = np.asarray(rows).T
        y = np.sin(x1) + 7.0 * np.sin(x2) ** 2 + 0.1 * x3 ** 4 * np.sin(x1)
        return y[:, None], [None] * len(y)


def test_sobol_indices_of_the_ishigami_function():
    a, b = 7.0, 0.1
    v1 = 0.5 * (1 + b * math.pi ** 4 / 5) ** 2
    v2 = a ** 2 / 8
    v13 = b ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    var = v1 + v2 + v13
    pi = (-math.pi, math.pi)
    space = Space(("x1", "x2", "x3"), (0.0, 0.0, 0.0), (pi[0],) * 3, (pi[1],) * 3)
    r = run_study(Ishigami(), space, 2 ** 12, seed=2, method="sobol", chunk=5000)
    assert r["n_samples"] == 2 ** 12 * 5 and r["base_samples"] == 2 ** 12
    first = {n: v[0] for n, v in r["sobol"]["first"].items()}
    total = {n: v[0] for n, v in r["sobol"]["total"].items()}
    assert first == pytest.approx({"x1": v1 / var, "x2": v2 / var, "x3": 0.0}, abs=0.05)
    assert total == pytest.approx({"x1": (v1 + v13) / var, "x2": v2 / var, "x3": v13 / var}, abs=0.05)
    np.testing.assert_allclose(r["mean"], [a / 2], atol=0.1)  # E[Y] = a / 2


def test_sobol_shares_of_flow_area_and_temperature_in_the_linear_zone():
    """The mass is A_FO T^-1/2 times what the needle does (eqs. 15-16): with A_FO and T uniform,
    Var E[Y|A] = Var(A) E[B]^2 and Var E[Y|T] = E[A]^2 Var(B), B = T^-1/2, in closed form."""
    r1, r2 = 0.1, 0.3
    model = registry.kind("gas").default_model()
    a0, t0 = model.value_of("a_fo_m2"), model.value_of("temperature_k")
    lo, hi = t0 * (1 - r2), t0 * (1 + r2)
    e_b = (math.sqrt(hi) - math.sqrt(lo)) / (t0 * r2)
    e_b2 = math.log(hi / lo) / (2 * t0 * r2)
    e_a2 = a0 ** 2 * (1 + r1 ** 2 / 3)
    var = e_a2 * e_b2 - a0 ** 2 * e_b ** 2
    s_area = (e_a2 - a0 ** 2) * e_b ** 2 / var
    s_temp = a0 ** 2 * (e_b2 - e_b ** 2) / var
    r = tolerance_study(model, {"a_fo_m2": r1, "temperature_k": r2}, 512, seed=1, method="sobol", from_ms=5.0,
                        to_ms=6.0, step_ms=0.5)
    assert 0.25 < s_area < 0.45 and 0.55 < s_temp < 0.75  # comparable shares, a small interaction
    for k in range(3):
        assert r["sobol"]["first"]["a_fo_m2"][k] == pytest.approx(s_area, abs=0.05)
        assert r["sobol"]["first"]["temperature_k"][k] == pytest.approx(s_temp, abs=0.05)
        assert r["sobol"]["total"]["a_fo_m2"][k] == pytest.approx(1 - s_temp, abs=0.05)
    # A_FO alone scales the mass: it explains all of the spread.
    alone = tolerance_study(model, {"a_fo_m2": r1}, 64, seed=1, method="sobol", from_ms=5.0, to_ms=6.0, step_ms=1.0)
    assert alone["sobol"]["first"]["a_fo_m2"] == pytest.approx([1.0, 1.0], abs=0.02)


# --- the command ------------------------------------------------------------------------------


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_contract_and_figure(capsys, tmp_path):
    png = tmp_path / "band"
    code, out, err = run(capsys, "tolerance", "--model", "gas", "--spread", "a_fo_m2=0.05", "--spread", "g4=0.1",
                         "--samples", "16", "--method", "sobol", "--from-ms", "2", "--to-ms", "3", "--step-ms", "0.5",
                         "--json", "--quiet", "--plot", str(png))
    assert code == 0, err
    o = json.loads(out)
    for key in ("n_samples", "parameters", "seconds", "injection_time_ms", "mean", "std", "quantiles", "sobol",
                "failed_chunks", "retried_chunks"):
        assert key in o, key
    assert o["n_samples"] == 16 * 4 and list(o["quantiles"]) == ["0.01", "0.05", "0.5", "0.95", "0.99"]
    assert set(o["sobol"]) >= {"first", "total"} and len(o["sobol"]["first"]["g4"]) == 3
    assert o["parameters"]["g4"]["spread"] == 0.1
    assert (tmp_path / "band.png").read_bytes()[:4] == b"\x89PNG" and o["plot"] == f"{png}.png" and err == ""


def test_cli_jet_study_on_local_processes(capsys):
    code, out, err = run(capsys, "tolerance", "--model", "jet", "--spread", "force_constant_N_A=0.1", "--samples", "8",
                         "--scheduler", "processes", "--workers", "2", "--chunk", "3", "--quiet")
    assert code == 0, err
    assert "steady_jet_speed_m_s" in out and "delivered_volume_uL" in out and "8 runs" in out


@pytest.mark.parametrize("argv, message", [
    (["--spread", "nope=0.1"], "unknown parameter 'nope' in a spread; the gas_injector's parameters: g1_minus"),
    (["--spread", "g4=1"], r"spread of g4 = 1 is outside \(0, 1\)"),
    (["--spread", "g4=0"], r"spread of g4 = 0 is outside \(0, 1\)"),
    (["--spread", "g4=five"], "'five' is not a number"),
    (["--spread", "g4"], "expected NAME=REL"),
    (["--spread", "g4=0.1", "--spread", "g4=0.2"], "names g4 twice"),
    (["--spread", "g4=0.1", "--voltage", "300"], "voltage is not a condition of a gas_injector tolerance study"),
    (["--spread", "g4=0.1", "--method", "sobol", "--samples", "100"], "power of two"),
    (["--spread", "g4=0.1", "--scheduler", "mpi"], "allowed: threads, processes or tcp://HOST:PORT"),
    (["--spread", "g4=0.1", "--scheduler", "tcp://127.0.0.1:1"], "cannot connect to the Dask scheduler"),
    ([], "the following arguments are required: --spread"),
])
def test_cli_bad_arguments_are_one_line_exit_2(capsys, monkeypatch, argv, message):
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 1.0)
    code, out, err = run(capsys, "tolerance", "--model", "gas", "--samples", "4", "--quiet", *argv)
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert __import__("re").search(message, err), err


def test_cli_a_chunk_failing_twice_is_exit_1(capsys, monkeypatch):
    def broken(*args, **kw):
        raise RuntimeError("worker lost")

    monkeypatch.setattr(engine, "run_chunk", broken)
    code, out, err = run(capsys, "tolerance", "--model", "gas", "--spread", "g4=0.1", "--samples", "4", "--to-ms", "2",
                         "--quiet")
    assert code == 1 and out == ""
    assert err == "jetcore: error: the tolerance study stopped, no result: chunk 0 (rows 0..3) failed twice: worker lost\n"


# ---- the study as a reader sees it (summary, tables, notebook, HTML report) ----

def test_a_sobol_study_shows_its_numbers_in_its_tables_and_its_report(tmp_path):
    import html
    import re

    study = tolerance_study("gas", {"a_fo_m2": 0.05, "g4": 0.05}, samples=32, method="sobol", to_ms=2.0, step_ms=0.5)
    o = study.to_dict()
    assert isinstance(study, dict) and study.summary().startswith("Tolerance study of the gas_injector (sobol)")
    outputs = study.to_frame()
    assert list(outputs.index) == o["injection_time_ms"] and list(outputs["unit"]) == ["mg"] * 3
    assert outputs["std"].tolist() == o["std"] and outputs["q0.99"].tolist() == o["quantiles"]["0.99"]
    params = study.to_frame("parameters")
    assert params.loc["a_fo_m2", "unit"] == "m^2" and params.loc["g4", "spread"] == 0.05
    sobol = study.to_frame("sobol")
    assert len(sobol) == 2 * 3 and sobol.loc[("g4", 2.0), "total"] == o["sobol"]["total"]["g4"][2]
    page = open(study.report(tmp_path / "t"), encoding="utf-8").read()
    text = " ".join(html.unescape(re.sub(r"<[^>]+>", " ", page)).split())
    widest = max(range(3), key=lambda k: o["std"][k] / o["nominal"][k] if o["nominal"][k] else -1)
    assert f"the widest relative spread is at {o['injection_time_ms'][widest]:g} ms" in text
    assert "Sobol' indices" in text and "Parameters varied" in text and "Flagged cells" not in text
    assert page.count("data:image/svg+xml;base64,") == 1 and "Sobol" in study._repr_html_()


def test_a_jet_study_reports_each_output_in_its_unit_and_no_sobol_section(tmp_path):
    study = tolerance_study("jet", {"coil_resistance_ohm": 0.05}, samples=8)
    outputs = study.to_frame("outputs")
    assert dict(zip(outputs.index, outputs["unit"])) == {"peak_jet_speed_m_s": "m/s", "steady_jet_speed_m_s": "m/s",
                                                          "delivered_volume_uL": "uL"}
    assert study.to_frame("sobol").empty
    page = open(study.report(tmp_path / "j.html"), encoding="utf-8").read()
    assert "Sobol&#39; indices</h2>" not in page and "Outputs</h2>" in page and "peak_jet_speed_m_s" in page
    with pytest.raises(ValueError, match="tables 'outputs', 'parameters', 'sobol'"):
        study.to_frame("ranking")
