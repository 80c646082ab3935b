"""``dronerace train``'s command layer (dronerace.app.train)."""

import pytest

from dronerace.app.train import DEFAULT_CONFIG
from dronerace.cli import main


def test_train_help_names_the_default_config(capsys) -> None:
    """The parser's help states the default preset in words (the CLI imports no torch to print it)."""
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    assert f"(default {DEFAULT_CONFIG};" in " ".join(capsys.readouterr().out.split())
