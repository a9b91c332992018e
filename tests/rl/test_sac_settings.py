"""One owner for the SAC settings (issue 31 item 4): pacman-train's and pacman-eval's flags and the experiment
spec's sac section come from SACConfig's fields, with the fields' defaults, help and checks."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import pytest
import yaml

from pacman_ros.experiments.spec import SpecError, parse_spec
from pacman_ros.experiments.trial import _finetune_starts, _sac_config
from pacman_ros.rl.sac_config import ConfigError, SACConfig, experiment_fields, finetune_learning_starts, run_config
from pacman_ros.tools import evaluate as eval_cli
from pacman_ros.tools import train as train_cli

REPO = Path(__file__).parents[2]
SMOKE = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
BY_NAME = {f.name: f for f in fields(SACConfig)}


@pytest.mark.parametrize("command", [train_cli, eval_cli])
def test_each_flag_is_a_field_with_its_default_and_help(command: object) -> None:
    parser = command.parser()  # type: ignore[attr-defined]
    actions = {a.dest: a for a in parser._actions}
    for name in command.SAC_FLAGS:  # type: ignore[attr-defined]
        action = actions[name]
        assert action.option_strings[0] == "--" + name.replace("_", "-")
        assert BY_NAME[name].metadata["help"] in action.help
        if name != "threads":  # the commands' own default: min(2, cores)
            assert action.default == BY_NAME[name].default


def test_a_refused_setting_exits_2_naming_its_flag(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--family", "halfcheetah_vel", "--k", "1", "--epsilon", "1", "--steps", "10", "--out", "unused"]
    with pytest.raises(SystemExit) as exit_:
        train_cli.main([*args, "--batch-size", "0"])
    assert exit_.value.code == 2 and "--batch-size: expected a value >= 1; got 0" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="^gamma: "):
        SACConfig(gamma=1.5)


def test_the_spec_takes_exactly_the_experiment_fields_with_their_checks() -> None:
    spec = parse_spec(SMOKE)
    assert set(spec.sac) == {f.name for f in experiment_fields()}
    config = _sac_config(spec, 3, "cpu")
    assert (config.hidden, config.batch_size, config.seed, config.threads) == (
        (32, 32), 32, 3, spec.cpus_per_trial)  # fmt: skip
    for bad, field in ((0, "batch_size"), ([], "hidden"), ("fp8", "matmul_dtype"), (1, "gamma")):
        doc = json.loads(json.dumps(SMOKE))
        doc["sac"][field] = bad
        with pytest.raises(SpecError, match=rf"sac\.{field}"):
            parse_spec(doc)


def test_the_fine_tuning_warm_up_is_one_formula() -> None:
    spec = parse_spec(SMOKE)  # few_shot.learning_starts 20
    assert [_finetune_starts(spec, m) for m in (1, 30, 60, 5000)] == [1, 15, 20, 20]
    assert [finetune_learning_starts(m) for m in (1, 60, 5000)] == [1, 30, 1000]  # pacman-eval's default


def test_the_seed_has_one_owner() -> None:
    """SACConfig.seed is the run's seed; a seed beside a config is only accepted when it is the config's."""
    assert run_config(None, 3).seed == 3 and run_config(None).seed == 0
    assert run_config(None, 3, learning_starts=7) == SACConfig(seed=3, learning_starts=7)
    config = SACConfig(seed=3)
    assert run_config(config, 3) is config and run_config(config) is config
    with pytest.raises(ConfigError, match="^seed: "):
        run_config(config, 4)
