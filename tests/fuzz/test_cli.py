"""Fuzz: mutated measurement tables through the command line (``compare``, ``fit``,
``diagnose``): truncated files, bad and huge numbers, negative std, missing and extra columns,
control characters and binary bytes, empty files, duplicated rows, conditions out of range. The
command either succeeds (exit 0, nothing on stderr but notes) or exits 2 with exactly one error
line; never a traceback, never exit 1 (a bug), never a hang (each command has a time limit).

In-process (``jetcore.cli.main``) for speed; a few fixed cases run the real ``python -m jetcore``.
"""

import contextlib
import io
import signal
import subprocess
import sys
import warnings

import pytest
from hypothesis import HealthCheck, event, given, settings

from fuzz.strategies import examples, gas_rows, mutated_csv
from jetcore import cli
from jetcore.data import load

#: No command on these small tables takes more than a few seconds (diagnose the longest).
TIME_LIMIT_S = 60
NOTE = "jetcore: note: "


@contextlib.contextmanager
def time_limit(seconds: int):
    """Fail (TimeoutError) instead of hanging: SIGALRM after ``seconds``."""
    def expire(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def run(*argv) -> tuple:
    """(exit code, stdout, stderr) of one in-process command."""
    out, err = io.StringIO(), io.StringIO()
    with time_limit(TIME_LIMIT_S), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def error_lines(code: int, err: str) -> list:
    """The stderr lines that are not notes, after checking the exit code and that there is no
    traceback: none on success, exactly one ``...: error: ...`` on exit 2."""
    assert "Traceback" not in err, err
    assert code in (0, 2), f"exit {code}: {err}"
    errors = [line for line in err.splitlines() if not line.startswith(NOTE)]
    if code == 0:
        assert errors == [], err
    else:
        assert len(errors) == 1 and ": error: " in errors[0], err
    return errors


def load_error(path):
    """The message of the table's MeasurementError, or None when it loads."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            load(path)
        except ValueError as err:
            return str(err)
    return None


@settings(max_examples=examples(60), suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation=mutated_csv())
def test_a_mutated_table_is_accepted_or_refused_in_one_line(tmp_path, mutation):
    _, text = mutation
    path = tmp_path / "data.csv"
    path.write_bytes(text)
    refused = load_error(path)
    commands = [("compare", path), ("fit", path, "--max-calls", "2", "--quiet")]
    if refused is not None:  # refused before anything runs, so diagnose costs nothing either
        commands.append(("diagnose", path, "--quiet"))
    for argv in commands:
        code, _, err = run(*argv)
        event(f"{argv[0]}: exit {code}")
        errors = error_lines(code, err)
        if refused is not None:  # every command says what loading says
            assert errors == [f"jetcore: error: {' '.join(refused.split())}"], (argv[0], err)


@settings(max_examples=examples(3), suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation=mutated_csv(gas_rows()))
def test_diagnose_on_a_mutated_table_succeeds_or_is_refused_in_one_line(tmp_path, mutation):
    path = tmp_path / "data.csv"
    path.write_bytes(mutation[1])
    code, _, err = run("diagnose", path, "--quiet", "--candidates", "eddy_current_lag")
    event(f"diagnose: exit {code}")
    error_lines(code, err)


VALID = (b"model,experiment,pressure_bar,injection_time_ms,quantity,time_ms,value,std\n"
         b"gas_injector,e1,9,2,injected_mass,,3.0,0.05\n")


@pytest.mark.parametrize("label, text, code", [
    ("valid", VALID, 0),
    ("carriage return in the header", VALID.replace(b"experiment", b"exp\reriment", 1), 2),
    ("binary junk", VALID + b"\xff\xfe\x00\x81", 2),
    ("pressure out of range", VALID.replace(b",9,", b",1e300,"), 2),
])
def test_the_real_command_exits_cleanly(tmp_path, label, text, code):
    path = tmp_path / "data.csv"
    path.write_bytes(text)
    p = subprocess.run([sys.executable, "-m", "jetcore", "compare", str(path)], capture_output=True, text=True,
                       timeout=TIME_LIMIT_S)
    assert p.returncode == code, (label, p.stderr)
    error_lines(p.returncode, p.stderr)
