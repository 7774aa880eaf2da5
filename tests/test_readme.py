"""The README's Python examples run, in order, and its set-up commands are the ones CI uses."""

from __future__ import annotations

import re

import pytest

from tests.paths import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")


@pytest.mark.realtime
def test_python_examples_run(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # the examples name files relative to the repository
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.DOTALL)
    assert blocks, "the README has no Python example"
    namespace: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert "True" in out  # the gait is within its limits
    assert "lower bound" in out


def test_the_ci_script_runs_the_readme_test_command() -> None:
    commands = re.findall(r"```sh\n(.*?)```", README, flags=re.DOTALL)
    commands = [c for c in commands if c.startswith("python3 -m venv")]
    assert len(commands) == 2, "set-up must be two commands"
    test_command = commands[1].strip().split("&&")[-1].strip()
    assert test_command.startswith(".venv/bin/python -m pytest -q")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert f'echo "== pytest"; {test_command.removeprefix(".venv/bin/")}\n' in ci  # exactly the README's
    assert 'pip install --quiet --disable-pip-version-check -e ".[test,plot]"' in ci
