"""The HTML report (``--report FILE.html``, ``jetcore.report.write``, ``.report()``) and the
notebook views (``_repr_html_``, ``summary()``, ``to_frame()``): one self-contained file that
says the verdict, where the model fails, the ranking, before / after per region and the fitted
parameters with units and flags; every command writes it from a bundled dataset's name; a path
that cannot be written is one line and exit 2 with nothing written; and the page renders in
headless Chromium on a narrow screen (skipped, saying so, where Chromium is not installed)."""

import base64
import html
import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import jetcore.report
import jetcore.report.file
import jetcore.report.views
from jetcore import cli, load
from jetcore.diagnose import add_effect, diagnose
from jetcore.fit.calibrate import calibrate_model
from jetcore.fit.compare import compare
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector

#: A bundled set with a hidden effect that one candidate explains (a diagnosis of ~1 s).
DATA = "jet_tip_stiffening"
EFFECT = "nonlinear_tip_stiffness"


@pytest.fixture(scope="module")
def results():
    data = load(DATA)
    model = JetInjector()
    d = diagnose(model, data, candidates=[EFFECT])
    return {"comparison": compare(model, data), "calibration": calibrate_model(model, data),
            "diagnosis": d, "improvement": add_effect(model, data, EFFECT, base_fit=d.base_fit)}


@pytest.fixture(scope="module")
def pages(results, tmp_path_factory):
    out = {}
    for kind, result in results.items():
        folder = tmp_path_factory.mktemp(kind)
        path = result.report(folder / "report")  # ".html" added
        out[kind] = (folder, path, (folder / "report.html").read_text(encoding="utf-8"))
    return out


def text_of(page: str) -> str:
    """The page's text as a reader sees it (tags out, entities decoded, spaces collapsed)."""
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", page)).split())


def rows_of(page: str) -> list:
    """Every table row as a list of its cells' texts."""
    return [[text_of(c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row, re.S)]
            for row in re.findall(r"<tr>(.*?)</tr>", page, re.S)]


def svgs_of(page: str) -> list:
    return [base64.b64decode(s).decode("utf-8")
            for s in re.findall(r'src="data:image/svg\+xml;base64,([A-Za-z0-9+/=]+)"', page)]


# ---- one self-contained file ----

@pytest.mark.parametrize("kind", ["comparison", "calibration", "diagnosis", "improvement"])
def test_a_report_is_one_self_contained_file(pages, kind):
    folder, path, page = pages[kind]
    assert os.listdir(folder) == ["report.html"] and path == str(folder / "report.html")
    assert page.startswith("<!DOCTYPE html>") and "<style>" in page
    # Nothing to fetch: no network address, no script, no stylesheet or image by reference.
    assert not re.search(r"https?://", page)
    assert "<script" not in page and "<link" not in page and "@import" not in page
    assert all(src.startswith("data:image/svg+xml;base64,") for src in re.findall(r'src="([^"]*)"', page))
    figures = svgs_of(page)
    assert len(figures) == 1 and figures[0].lstrip().startswith("<?xml") and "<svg" in figures[0]
    # Inside the SVG only its own ids are referenced (namespace names are not addresses).
    assert all(h.startswith("#") for h in re.findall(r'href="([^"]*)"', figures[0]))
    # Narrow screens: the viewport is the device's, tables scroll sideways within the page.
    assert '<meta name="viewport" content="width=device-width, initial-scale=1">' in page
    assert "overflow-x: auto" in page and "@media (max-width: 600px)" in page


# ---- what it says ----

def test_the_diagnosis_report_says_the_verdict_regions_ranking_and_experiment(results, pages):
    d, page = results["diagnosis"], pages["diagnosis"][2]
    o, text = d.to_dict(), text_of(page)
    assert d.verdict["missing_effect"] == EFFECT and d.verdict["message"] in text
    assert 'class="verdict found"' in page
    for region in o["baseline"]["regions"]:
        assert region["description"] in text
    ranked = [r for r in rows_of(page) if len(r) == 9 and r[0] == "1"]
    assert ranked and ranked[0][1] == EFFECT and "N/m^3" in ranked[0][7]
    # Not ambiguous: the report says why there is no discriminating experiment.
    assert "The experiment that would tell the rivals apart" in text and "the verdict is not ambiguous" in text
    assert f"RMS with {EFFECT}" in text


def test_an_ambiguous_diagnosis_report_gives_the_experiment_that_separates_the_rivals():
    # A widening orifice and a softer fluid move one step's traces alike (test_diagnose.py).
    from diagnosis_cases import reference_case, reference_table

    from jetcore.models import registry

    jet = registry.kind("jet_injector")
    data = reference_table(reference_case(jet, 4, 0.02, "orifice_distension", 1.0))
    d = diagnose(jet.default_model(), data, candidates=["orifice_distension", "release:bulk_modulus_Pa"])
    v, page = d.verdict, jetcore.report.html(d)
    exp = v["discriminating_experiment"]
    assert v["ambiguous"] and exp is not None, v["message"]
    text = text_of(page)
    assert 'class="verdict ambiguous"' in page and v["message"] in text
    assert f"Measure {exp['description']}" in text and f"{exp['separation_sigma']:.1f} sigma" in text
    predicted = {r[0]: r[1] for r in rows_of(page) if len(r) == 2}
    for name, value in exp["predictions"].items():
        assert predicted[name] == f"{value:.4g} {exp['unit']}"
    assert {e["name"] for e in v["ambiguous"]} <= {r[0] for r in rows_of(page) if len(r) == 4}


def _parameter_rows(page: str) -> dict:
    return {r[0]: r for r in rows_of(page) if len(r) >= 6 and r[5].startswith(("yes", "no:"))}


@pytest.mark.parametrize("kind", ["calibration", "diagnosis", "improvement"])
def test_fitted_parameters_have_units_uncertainties_and_flags(results, pages, kind):
    o = results[kind].to_dict()
    if kind == "diagnosis":
        o = o["baseline"]
    rows = _parameter_rows(pages[kind][2])
    assert set(rows) == set(o["params"])
    for name, value in o["params"].items():
        cells = rows[name]
        assert float(cells[1].rstrip(" !")) == pytest.approx(value, rel=1e-5)
        assert cells[3] == o["units"][name]
        se = o["stderr"][name]
        assert cells[2] == "not identifiable" if se is None else float(cells[2]) == pytest.approx(se, rel=0.051)
        flag = o["unidentifiable"].get(name)
        assert cells[5] == ("yes" if flag is None else f"no: {flag} !")


def test_an_unidentified_parameter_is_flagged_in_the_report(results, pages):
    # Freed with the effect on these data, the preload is not pinned (relative stderr > 1).
    flags = results["improvement"].to_dict()["unidentifiable"]
    assert flags, "the case no longer has an unidentified parameter: pick another"
    page = pages["improvement"][2]
    for name, why in flags.items():
        assert f'title="{html.escape(why)}"' in page and f"Not identified by these data ({len(flags)})" in text_of(page)


def test_before_and_after_per_region_are_the_improvements_numbers(results, pages):
    imp, page = results["improvement"], pages["improvement"][2]
    rows = {r[0]: r for r in rows_of(page) if len(r) == 8 and r[0] != "region"}
    for b, a in zip(imp.metrics_before, imp.metrics_after):
        cells = rows[b["label"]]
        assert float(cells[3]) == pytest.approx(b["rms"], rel=1e-3) and float(cells[4]) == pytest.approx(a["rms"], rel=1e-3)
    assert imp.diagnosis_after["adequate"] and "with it the model is consistent with the noise" in text_of(page)


def test_comparison_and_fit_reports_give_a_verdict_in_words(results, pages):
    c = results["comparison"].to_dict()
    text = text_of(pages["comparison"][2])
    assert "beyond the noise" in text and f"chi²/dof {c['metrics']['chi2_per_dof']:.3g}" in text
    assert "Worst regions of the model" in text
    fit = results["calibration"].to_dict()
    text = text_of(pages["calibration"][2])
    assert f"Fitted {len(fit['params'])} parameters to {DATA}.csv" in text and "Before and after, per region" in text


# ---- notebook views ----

@pytest.mark.parametrize("kind", ["comparison", "calibration", "diagnosis", "improvement"])
def test_notebook_views(results, kind):
    from jetcore.report.frames import TABLES

    r = results[kind]
    cell = r._repr_html_()
    assert cell.startswith('<div class="jc jetcore-view">') and "<html" not in cell and "<img" not in cell
    assert 'class="verdict' in cell
    assert r.summary() == jetcore.report.views.text_of(r) and "\n" in r.summary()
    for table in TABLES[kind]:
        assert len(r.to_frame(table)) > 0
    assert r.to_frame().equals(r.to_frame(next(iter(TABLES[kind]))))
    with pytest.raises(ValueError, match="has the tables"):
        r.to_frame("nonsense")


def test_the_frames_hold_the_results_numbers(results):
    d = results["diagnosis"]
    ranking = d.to_frame("ranking")
    assert list(ranking.index) == [r["candidate"] for r in d.ranking]
    assert ranking.loc[EFFECT, "delta_aic"] == d.ranking[0]["refit"]["delta_aic"]
    params = results["calibration"].to_frame("parameters")
    fit = results["calibration"].to_dict()
    assert params["value"].to_dict() == fit["params"] and params["unit"].to_dict() == fit["units"]
    assert set(params.index[~params["identified"]]) == set(fit["unidentifiable"])
    metrics = results["improvement"].to_frame("metrics")
    assert metrics["chi2_per_dof"].tolist() == [results["improvement"].diagnosis_before["chi2_per_dof"],
                                                results["improvement"].diagnosis_after["chi2_per_dof"]]


@pytest.mark.parametrize("model", [GasInjector.paper().with_params(tau_eddy_ms=0.1), JetInjector()],
                         ids=["gas", "jet"])
def test_model_views_list_every_parameter_with_its_unit(model):
    table = model.parameter_table()
    names = [r["name"] for r in table]
    assert set(model.params) <= set(names) and len(names) == len(set(names))
    frame = model.to_frame()
    assert list(frame.index) == names and frame.loc[names[0], "value"] == table[0]["value"]
    cell = model._repr_html_()
    rows = {r[0]: r for r in rows_of(cell) if r and r[0] in names}
    assert set(rows) == set(names)
    for r in table:
        assert rows[r["name"]][3] == r["unit"]
    text = model.summary()
    changed = [line for line in text.splitlines() if " * " in line]
    assert [line.split()[0] for line in changed] == [r["name"] for r in table if r["value"] != r["default"]]


# ---- the CLI ----

def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


COMMANDS = {
    "compare": ["compare", "gas_eddy_lag"],
    "fit": ["fit", DATA],
    "diagnose": ["diagnose", DATA, "--candidates", EFFECT],
    "improve": ["improve", DATA, "--add", EFFECT],
    "tolerance": ["tolerance", "--model", "gas", "--spread", "a_fo_m2=0.05", "--samples", "16", "--to-ms", "2",
                  "--step-ms", "0.5"],
}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_writes_its_report_from_a_bundled_dataset(command, capsys, tmp_path):
    target = tmp_path / "r"
    code, out, err = run(capsys, *COMMANDS[command], "--report", target, "--json")
    assert code == 0, err
    path = str(tmp_path / "r.html")
    assert f"wrote {path}\n" in err and json.loads(out)["report"] == path
    assert os.listdir(tmp_path) == ["r.html"]
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and 'class="verdict' in page and len(svgs_of(page)) == 1


def _one_line_exit_2(code, err):
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("jetcore: error: cannot write the report ") and "Traceback" not in err


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_report_path_that_cannot_be_written_fails_first_in_one_line(command, capsys, tmp_path, monkeypatch):
    import jetcore.data

    def must_not_run(*a, **k):
        raise AssertionError("the data were loaded before the report path was checked")

    monkeypatch.setattr(jetcore.data, "load", must_not_run)
    code, out, err = run(capsys, *COMMANDS[command], "--report", tmp_path / "no" / "such" / "folder" / "r.html")
    _one_line_exit_2(code, err)
    assert "no folder" in err and out == "" and os.listdir(tmp_path) == []
    code, out, err = run(capsys, *COMMANDS[command], "--report", tmp_path)  # a folder
    _one_line_exit_2(code, err)
    assert "it is a directory" in err


def test_a_failed_write_leaves_nothing_half_written(capsys, tmp_path, monkeypatch):
    old = tmp_path / "r.html"
    old.write_text("the previous report", encoding="utf-8")

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(jetcore.report.file.os, "replace", full_disk)
    code, out, err = run(capsys, "compare", "gas_eddy_lag", "--report", old)
    _one_line_exit_2(code, err)
    assert "No space left on device" in err
    assert os.listdir(tmp_path) == ["r.html"] and old.read_text(encoding="utf-8") == "the previous report"


# ---- rendered by a browser ----

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def chromium(tmp_path, *args) -> subprocess.CompletedProcess:
    # A profile of its own (other runs may share the machine); no sandbox (CI runs as root).
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                           f"--user-data-dir={tmp_path / 'profile'}", *args], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian package chromium; .ci/run "
                                             "installs it): the report is not rendered in a browser")
def test_the_report_renders_in_headless_chromium_on_a_narrow_screen(results, pages, tmp_path):
    from matplotlib.image import imread

    _, path, _ = pages["diagnosis"]
    url = "file://" + os.path.abspath(path)
    shot = tmp_path / "narrow.png"
    run_ = chromium(tmp_path, f"--screenshot={shot}", "--window-size=400,900", "--hide-scrollbars", url)
    assert shot.exists(), run_.stderr[-2000:]
    pixels = imread(str(shot))[..., :3]
    assert pixels.shape[:2] == (900, 400)
    # Not blank: text, the verdict's box and table lines make the pixels vary, and much is not white.
    assert float(np.std(pixels)) > 0.05 and float(np.mean(pixels.min(axis=2) < 0.9)) > 0.02
    # The verdict box (its light blue background, "found") is drawn within the first screen.
    assert np.any(np.all(np.abs(pixels - np.array([0xeb, 0xf3, 0xfc]) / 255) < 0.02, axis=2))
    dom = chromium(tmp_path, "--dump-dom", "--window-size=400,900", url).stdout
    assert results["diagnosis"].verdict["message"] in text_of(dom)
