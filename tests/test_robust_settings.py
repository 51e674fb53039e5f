"""RobustSettings (issue 24): one set of defaults for robust planning, checked, the same through every entry point."""

from __future__ import annotations

from fractions import Fraction

import pytest

from concretize.cli import build_parser
from concretize.cli.plan import robust_settings
from concretize.errors import SettingError
from concretize.robust.settings import RobustSettings
from concretize.robust.worlds import DEFAULT_CAUTION, DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES


def test_the_defaults_are_the_worlds_and_the_command_lines():
    s = RobustSettings()
    assert (s.init_completions, s.max_worlds, s.samples, s.seed) == ("learned", DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES, 0)
    assert s.caution == DEFAULT_CAUTION == Fraction(1, 2) and s.time_limit is None and s.planner == "builtin"
    args = build_parser().parse_args(["plan", "--candidates", "c", "--problem", "p.pddl", "--out", "x.plan"])
    assert robust_settings(args) == s  # no option given: every default is the settings' own


def test_an_option_given_as_none_takes_its_default_but_a_planner_of_none_plans_no_default():
    assert RobustSettings.given(max_worlds=None, samples=None, caution=None, seed=None) == RobustSettings()
    assert RobustSettings.given(planner=None).planner is None
    assert RobustSettings.given(caution=0, time_limit=5).caution == 0


@pytest.mark.parametrize(
    ("options", "setting"),
    [
        ({"init_completions": "some"}, "init_completions"),
        ({"max_worlds": 0}, "max_worlds"),
        ({"samples": 0}, "samples"),
        ({"samples": 10**6}, "samples"),
        ({"caution": 2}, "caution"),
        ({"time_limit": 0}, "time_limit"),
        ({"time_limit": float("inf")}, "time_limit"),
    ],
)
def test_settings_out_of_range_are_refused_naming_the_setting(options, setting):
    with pytest.raises(SettingError) as caught:
        RobustSettings(**options).check()
    assert caught.value.setting == setting


def test_robust_plan_takes_settings_or_options_not_both():
    from concretize.api import robust_plan

    with pytest.raises(TypeError, match="either settings or keyword options"):
        robust_plan("c", "p.pddl", RobustSettings(), caution=0)
    with pytest.raises(SettingError):  # checked before anything is read
        robust_plan("no-such-dir", "no-such.pddl", time_limit=float("inf"))
