"""The config loader: coercion, ranges, unknown keys, overrides, YAML errors."""

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

import pytest

from dronerace import cfg as cfgmod
from dronerace.errors import ConfigError


@dataclass
class InnerCfg:
    width: int = cfgmod.bounded(64, 1, 4096)
    """pixels"""
    tilt_deg: float = cfgmod.bounded(30.0, -90.0, 90.0)
    """deg"""


@dataclass
class OuterCfg:
    name: str = cfgmod.bounded("cpu", choices=("cpu", "paper"))
    """profile"""
    gains: tuple[float, float, float] = cfgmod.bounded((70.0, 70.0, 125.0), 0.0, None)
    """per axis"""
    enabled: bool = False
    """switch"""
    inner: InnerCfg = field(default_factory=InnerCfg)


def test_update_coerces_and_keeps_other_fields():
    c = cfgmod.update(OuterCfg(), {"inner": {"tilt_deg": 10}, "gains": [1, 2, 3]}, "test.yaml")
    assert c.inner.tilt_deg == 10.0 and isinstance(c.inner.tilt_deg, float)
    assert c.gains == (1.0, 2.0, 3.0)
    assert c.inner.width == 64 and c.name == "cpu"


@pytest.mark.parametrize(
    "data, message",
    [
        ({"inner": {"widht": 3}}, "test.yaml: inner.widht: unknown field; did you mean 'width'?"),
        ({"inner": {"width": 0}}, "test.yaml: inner.width: 0 is out of range [1, 4096]"),
        ({"inner": {"width": 2.5}}, "test.yaml: inner.width: expected an integer"),
        ({"inner": {"tilt_deg": "up"}}, "test.yaml: inner.tilt_deg: expected a number"),
        ({"inner": {"tilt_deg": float("nan")}}, "expected a finite number"),
        ({"name": "gpu"}, "test.yaml: name: 'gpu' is not one of cpu, paper"),
        ({"gains": [1, 2]}, "test.yaml: gains: expected 3 values, got 2"),
        ({"gains": [1, -2, 3]}, "test.yaml: gains[1]: -2.0 is out of range [0, unbounded]"),
        ({"enabled": 1}, "test.yaml: enabled: expected true or false"),
        ({"inner": 5}, "test.yaml: inner: expected a mapping"),
    ],
)
def test_bad_values_name_file_field_and_range(data, message):
    with pytest.raises(ConfigError) as err:
        cfgmod.update(OuterCfg(), data, "test.yaml")
    assert message in str(err.value)


def test_overrides_parse_dotted_keys_and_yaml_values():
    data = cfgmod.parse_overrides(["inner.width=32", "gains=[1, 2, 3]", "enabled=true"])
    assert data == {"inner": {"width": 32}, "gains": [1, 2, 3], "enabled": True}
    c = cfgmod.update(OuterCfg(), data, "command line")
    assert c.inner.width == 32 and c.enabled is True
    assert cfgmod.parse_overrides(["inner.tilt_deg=3e-4"]) == {"inner": {"tilt_deg": 3e-4}}
    assert cfgmod.parse_overrides(["name=paper"]) == {"name": "paper"}
    with pytest.raises(ConfigError, match="must look like key.sub=value"):
        cfgmod.parse_overrides(["inner.width"])


def test_load_yaml_errors(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        cfgmod.load_yaml(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        cfgmod.load_yaml(bad)
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="top level must be a mapping"):
        cfgmod.load_yaml(lst)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert cfgmod.load_yaml(empty) == {}


def test_to_dict_roundtrip():
    c = cfgmod.update(OuterCfg(), {"inner": {"width": 8}}, "x")
    assert cfgmod.update(OuterCfg(), cfgmod.to_dict(c), "roundtrip") == c


def test_a_removed_field_of_an_older_config_is_ignored_with_a_note(capsys):
    from dronerace.sensors.config import CameraCfg

    cfg = cfgmod.update(CameraCfg(), {"bvh_update": "refit", "width": 16}, "old/config.yaml", "camera.")
    assert cfg.width == 16
    assert "old/config.yaml: camera.bvh_update is ignored" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="camera.bvh_updates: unknown field"):
        cfgmod.update(CameraCfg(), {"bvh_updates": "refit"}, "old/config.yaml", "camera.")



@dataclass
class RetiringCfg(cfgmod.Validated):
    width: int = cfgmod.bounded(64, 1, 4096)
    """pixels"""
    RETIRED_FIELDS: ClassVar[dict[str, cfgmod.Retired]] = {
        "augment": cfgmod.Retired(False, "experiments/README.md, row `sym`"),
        "dims": cfgmod.Retired((), "row `dims`"),
        "coef": cfgmod.Retired(0.0, "row `coef`"),
        "section": cfgmod.Retired({"teacher": "", "share": 0.5}, "row `section`"),
    }


def test_a_retired_field_at_its_default_is_dropped_at_any_other_value_refused(capsys):
    saved = {"width": 8, "augment": False, "dims": [], "coef": 0, "section": {"teacher": "", "share": 0.5}}
    assert cfgmod.update(RetiringCfg(), saved, "old/config.yaml") == RetiringCfg(width=8)
    assert cfgmod.update(RetiringCfg(), {"section": {"share": 0.5}}, "old/config.yaml") == RetiringCfg()
    assert capsys.readouterr().err == ""  # dropped silently: every config saved before holds them
    for key, value, shown in (("augment", True, "True"), ("augment", 0, "0"), ("dims", [256], r"\[256\]"),
                              ("coef", 1.0, "1.0"), ("coef", "0", "'0'"), ("section", {"teacher": "t.pt"}, ".*"),
                              ("section", {"share": 0.5, "extra": 1}, ".*"), ("section", 3, "3")):
        with pytest.raises(ConfigError, match=rf"^old/config.yaml: {key}: {shown}: this option was retired with the "
                                              rf"lost experiment that used it \(.*row `{key if key != 'augment' else 'sym'}`"
                                              rf"\); only its default .* is accepted. Its code is at commit "
                                              rf"{cfgmod.RETIRED_AT_COMMIT}$"):
            cfgmod.update(RetiringCfg(), {key: value}, "old/config.yaml")

@dataclass
class PairCfg(cfgmod.Validated):
    lo: float = cfgmod.bounded(0.0, -10.0, 10.0)
    """m"""
    hi: float = cfgmod.bounded(1.0, -10.0, 10.0)
    """m"""

    def check(self, source: str, prefix: str) -> None:
        if self.lo > self.hi:
            raise ConfigError(f"{source}: {prefix}lo: {self.lo:g} exceeds hi ({self.hi:g})")


@dataclass(frozen=True)
class FrozenCfg(cfgmod.Validated):
    size: tuple[float, float] = cfgmod.bounded((1.0, 2.0), 0.0, 5.0)
    """m"""


@dataclass
class TreeOfCfg(cfgmod.Validated):
    pair: PairCfg = field(default_factory=PairCfg)


def test_validated_configs_check_ranges_and_rules_when_built_in_code():
    with pytest.raises(ConfigError, match=r"^PairCfg: lo: 11.0 is out of range \[-10, 10\]$"):
        PairCfg(lo=11)
    with pytest.raises(ConfigError, match=r"^PairCfg: lo: 2 exceeds hi \(1\)$"):
        PairCfg(lo=2.0)
    with pytest.raises(ConfigError, match=r"^PairCfg: lo: 3 exceeds hi"):
        dataclasses.replace(PairCfg(), lo=3.0)
    with pytest.raises(ConfigError, match=r"^PairCfg: lo: expected a number, got 'x'$"):
        PairCfg(lo="x")
    assert FrozenCfg(size=[1, 3]).size == (1.0, 3.0)  # coerced like a YAML value, frozen or not
    with pytest.raises(ConfigError, match=r"^FrozenCfg: size\[1\]: 6.0 is out of range"):
        FrozenCfg(size=(1.0, 6.0))


def test_update_checks_rules_once_on_the_result_and_names_the_file():
    # lo = 2, then hi = 3 in one mapping: the intermediate state (lo > hi) is never checked
    assert cfgmod.update(TreeOfCfg(), {"pair": {"lo": 2, "hi": 3}}, "a.yaml").pair == PairCfg(2.0, 3.0)
    with pytest.raises(ConfigError, match=r"^a\.yaml: pair\.lo: 2 exceeds hi \(1\)$"):
        cfgmod.update(TreeOfCfg(), {"pair": {"lo": 2}}, "a.yaml")
    # a later layer repairs what an earlier one leaves inconsistent
    layers = [({"pair": {"lo": 5}}, "a.yaml"), ({"pair": {"hi": 6}}, "command line")]
    assert cfgmod.update_layers(TreeOfCfg(), layers).pair == PairCfg(5.0, 6.0)
    with pytest.raises(ConfigError, match=r"^a\.yaml \+ command line: pair\.lo: 5 exceeds hi \(4\)$"):
        cfgmod.update_layers(TreeOfCfg(), [({"pair": {"lo": 5}}, "a.yaml"), ({"pair": {"hi": 4}}, "command line")])
    with pytest.raises(ConfigError, match=r"^a\.yaml: pair\.hi: 11\.0 is out of range"):
        cfgmod.update_layers(TreeOfCfg(), [({"pair": {"hi": 11}}, "a.yaml"), ({}, "command line")])
    with pytest.raises(ConfigError, match=r"^command line: pair\.lo: 7 exceeds hi \(1\)$"):
        cfgmod.update_layers(TreeOfCfg(), [({"pair": {"lo": 7}}, "command line"), ({"pair": {}}, "command line")])


def test_cross_field_rules_hold_for_configs_built_alone():
    """Each rule lives on the config that owns both fields, so a sub-config built in code is checked."""
    from dronerace.learn.config import PPOCfg
    from dronerace.learn.curriculum import CurriculumCfg
    from dronerace.sim.config import ControllerCfg, RandomizationCfg

    cases = [(lambda: RandomizationCfg(mass_scale=(2.0, 1.0)), r"RandomizationCfg: mass_scale: lower bound 2 exceeds"),
             (lambda: ControllerCfg(max_rate_dps=(50.0, 670.0, 670.0)),
              r"ControllerCfg: max_rate_dps\[0\]: 50 is below center_rate_dps\[0\] = 100"),
             (lambda: PPOCfg(lr_min=0.1, lr_max=0.01), r"PPOCfg: lr_min: 0\.1 is above lr_max 0\.01"),
             (lambda: CurriculumCfg(down=0.9, up=0.5), r"CurriculumCfg: down: 0\.9 is above up 0\.5")]
    for build, message in cases:
        with pytest.raises(ConfigError, match=message):
            build()


def test_overrides_last_wins_and_a_value_used_as_a_section_is_an_error():
    from dronerace.cfg import parse_overrides

    assert parse_overrides(["a.b=1", "a.c=[1, 2]"]) == {"a": {"b": 1, "c": [1, 2]}}
    assert parse_overrides(["a.b=1", "a.b=2"]) == {"a": {"b": 2}}  # on a command line the last one wins
    with pytest.raises(ConfigError, match=r"x: a is given both as a value and as a section"):
        parse_overrides(["a=1", "a.b=2"], "x")


# Hostile inputs and faults, second round: every YAML the project reads goes through one strict loader.

BOMB = "".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 9) if p else ', '.join(['lol'] * 9)}]\n"
               for p, c in zip(["", *"abcdefgh"], "abcdefghi"))
"""A 'billion laughs' alias tree of ~390 bytes (9^9 leaves): it ran 47 s and took 6.5 GB."""


def test_yaml_anchors_and_aliases_are_refused_at_once(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(BOMB)
    assert len(BOMB) < 500
    with pytest.raises(ConfigError, match=r"bomb.yaml: line 1: YAML anchors and aliases are not accepted "
                                          r"\(found &a\)"):
        cfgmod.load_yaml(path)
    path.write_text("a: 1\nb: *x\n")  # an alias alone (no anchor) is refused too, not a composer error
    with pytest.raises(ConfigError, match=r"line 2: YAML anchors and aliases are not accepted \(found \*x\)"):
        cfgmod.load_yaml(path)
    path.write_text("a: {x: 1}\nb:\n  <<: {x: 2}\n  y: 3\n")
    with pytest.raises(ConfigError, match=r"line 3: YAML merge keys \(<<\) are not accepted"):
        cfgmod.load_yaml(path)
    with pytest.raises(ConfigError, match=r"command line: override gains: YAML anchors and aliases are not accepted"):
        cfgmod.parse_overrides(["gains=[&a 1, *a, *a]"])


def test_duplicate_yaml_keys_are_refused_with_key_and_line(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("inner:\n  width: 8\n  tilt_deg: 1.0\n  width: 16\n")
    with pytest.raises(ConfigError, match=r"dup.yaml: line 4: duplicate key 'width' \(first given on line 2\)"):
        cfgmod.load_yaml(path)
    path.write_text("name: cpu\nname: paper\n")
    with pytest.raises(ConfigError, match=r"line 2: duplicate key 'name'"):
        cfgmod.load_yaml(path)
    with pytest.raises(ConfigError, match=r"command line: override inner: duplicate key 'width'"):
        cfgmod.parse_overrides(["inner={width: 8, width: 16}"])
    path.write_text("a: {x: 1}\nb: {x: 1}\n")  # the same key in two mappings is fine
    assert cfgmod.load_yaml(path) == {"a": {"x": 1}, "b": {"x": 1}}


def test_an_integer_of_more_than_4300_digits_is_a_clear_error(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("inner:\n  width: " + "7" * 5000 + "\n")
    with pytest.raises(ConfigError, match=r"big.yaml: line 2: an integer of 5000 digits is too long \(at most 4300\)"):
        cfgmod.load_yaml(path)
    path.write_text("inner:\n  width: 0x" + "f" * 4000 + "\n")  # few digits, a value of 4800 digits
    with pytest.raises(ConfigError, match=r"line 2: an integer of more than 4300 decimal digits is too long"):
        cfgmod.load_yaml(path)
    with pytest.raises(ConfigError, match=r"command line: override inner.width: an integer of 5000 digits"):
        cfgmod.parse_overrides(["inner.width=" + "7" * 5000])
    path.write_text("inner:\n  tilt_deg: " + "7" * 4000 + "\n")  # readable, but beyond any float
    with pytest.raises(ConfigError, match=r"inner.tilt_deg: 7{197}\.\.\. is out of range \[-90, 90\]$"):
        cfgmod.update(OuterCfg(), cfgmod.load_yaml(path), str(path))


@pytest.mark.parametrize("text, number", [("3e-4", 3e-4), ("1.5e0", 1.5), ("1e5", 1e5), (".5e3", 500.0),
                                          ("-2E+3", -2000.0), ("1.E2", 100.0), ("1.5e-3", 1.5e-3)])
def test_one_number_grammar_for_files_and_overrides(tmp_path, text, number):
    """YAML 1.1 reads 3e-4 and 1.5e0 as strings; config files refused them while overrides took them."""
    path = tmp_path / "n.yaml"
    path.write_text(f"inner:\n  tilt_deg: {text}\n")
    assert cfgmod.load_yaml(path) == {"inner": {"tilt_deg": number}}
    assert cfgmod.parse_overrides([f"inner.tilt_deg={text}"]) == {"inner": {"tilt_deg": number}}
    path.write_text(f"name: '{text}'\n")  # quoted, it stays a string
    assert cfgmod.load_yaml(path) == {"name": text}


def test_values_in_error_messages_are_bounded():
    with pytest.raises(ConfigError) as err:
        cfgmod.update(OuterCfg(), {"name": "x" * 100_000}, "long.yaml")
    assert len(str(err.value)) < 400 and "long.yaml: name: 'xxx" in str(err.value)
    with pytest.raises(ConfigError) as err:
        cfgmod.update(OuterCfg(), {"k" * 100_000: 1}, "long.yaml")
    assert len(str(err.value)) < 600
    with pytest.raises(ConfigError) as err:
        cfgmod.parse_overrides(["y" * 100_000])
    assert len(str(err.value)) < 400
    assert cfgmod.show(10**5000) == "<an integer of about 5000 digits>"


@pytest.mark.parametrize("text", ["1e5", "3e-4", ".5e3", "+1.5E+2", "1.0", "yes", "null", "0x1f", "1_000", "~", "",
                                  "12", "-.inf", "2001-12-14", "a: b", "- x", "#c", " lead", "1e5 "])
def test_dump_yaml_quotes_every_string_the_loader_would_read_otherwise(tmp_path, text):
    """A run's config.yaml was written with yaml.safe_dump, which leaves 1e5 unquoted: a string field
    holding it read back as a float on --resume (issue)."""
    data = {"name": text, "list": [text, 1e5, 3], "nested": {"value": text, "number": 1e-4, "flag": True}}
    dumped = cfgmod.dump_yaml(data)
    path = tmp_path / "c.yaml"
    path.write_text(dumped)
    assert cfgmod.load_yaml(path) == data
    assert type(cfgmod.load_yaml(path)["name"]) is str


def test_dump_yaml_writes_numbers_and_plain_strings_plainly():
    assert cfgmod.dump_yaml({"a": "1e5", "b": 1e5, "c": "kebab", "d": 2}) == "a: '1e5'\nb: 100000.0\nc: kebab\nd: 2\n"
