"""The options ``run --list`` and ``sweep --report`` refuse are read from argparse, not listed by hand: every
argument of ``run``'s :data:`~pig_transit.cli.RUN_GROUP` is refused with ``--list``, every option of ``sweep``'s
:data:`~pig_transit.sweep_cli.RUN_GROUP` with ``--report`` (and named by its help), an option added to either
group too; :func:`~pig_transit.argtypes.options_of` names each as argparse does."""

import argparse

import pytest

from pig_transit import cli, sweep_cli
from pig_transit.argtypes import options_of
from pig_transit.cli import build_parser, main

LIST_REFUSAL = "with --list: --list names the bundled scenarios and runs none, so {name} would be ignored; give " \
               "one or the other\n"
REPORT_REFUSAL = "with --report = '{folder}': --report redraws the report of the runs in {folder} and runs none, so " \
                 "{name} would be ignored; give {name} with a sweep file to run, not with --report\n"
SWEEP_NOT_RUN = {"spec", "report", "no_plots"}
"""The arguments of ``sweep`` outside its run group: a report's own, or (``spec``) refused with ``--report``
by its own message. A new option must be put in the group or added here: a decision, not an oversight."""
NEW_OPTION = "--new-option"


def _subcommand(name: str) -> argparse.ArgumentParser:
    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return subparsers.choices[name]


def _group(name: str, title: str):
    return next(g for g in _subcommand(name)._action_groups if g.title == title)


def _typed(action) -> list[str]:
    """The words that give ``action`` a valid value: a flag alone, ``1`` for any other (a positional bare)."""
    if not action.option_strings:
        return ["1"]
    return action.option_strings[:1] + ([] if action.nargs == 0 else ["1"])


def _refused(argv, capsys) -> str:
    assert main(argv) == 2
    return capsys.readouterr().err


@pytest.fixture
def new_option(monkeypatch):
    """Every parser built meanwhile has :data:`NEW_OPTION` in the run groups of ``run`` and ``sweep``: as a
    newcomer would add an option, to the group only."""
    add_group = argparse.ArgumentParser.add_argument_group

    def adding(self, *args, **kwargs):
        group = add_group(self, *args, **kwargs)
        if group.title in (cli.RUN_GROUP, sweep_cli.RUN_GROUP):
            group.add_argument(NEW_OPTION)
        return group

    monkeypatch.setattr(argparse.ArgumentParser, "add_argument_group", adding)


def test_options_of_names_an_optional_by_its_first_option_string_and_a_positional_by_its_dest():
    parser = argparse.ArgumentParser()
    parser.add_argument("-o", "--out")
    group = parser.add_argument_group("g")
    group.add_argument("name", nargs="?")
    group.add_argument("--dry-run", action="store_true")
    assert options_of(parser) == {"out": "-o", "name": "name", "dry_run": "--dry-run"}  # no --help
    assert options_of(group) == {"name": "name", "dry_run": "--dry-run"}  # the group's own, in order


def test_every_argument_of_run_but_list_is_in_its_run_group():
    """``--list`` runs nothing, so it ignores every other argument: each must be in the group it refuses."""
    assert set(options_of(_subcommand("run"))) - {"list"} == set(options_of(_group("run", cli.RUN_GROUP)))


@pytest.mark.parametrize("action", _group("run", cli.RUN_GROUP)._group_actions, ids=lambda a: a.dest)
def test_every_argument_of_the_run_group_is_refused_with_list(action, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    name = action.option_strings[0] if action.option_strings else action.dest
    err = _refused(["run", "--list", *_typed(action)], capsys)
    assert err.startswith(f"pig-transit run: error: {name}") and err.endswith(LIST_REFUSAL.format(name=name))
    assert list(tmp_path.iterdir()) == []


def test_every_argument_of_sweep_outside_its_run_group_is_one_a_report_takes():
    outside = set(options_of(_subcommand("sweep"))) - set(options_of(_group("sweep", sweep_cli.RUN_GROUP)))
    assert outside == SWEEP_NOT_RUN


@pytest.mark.parametrize("action", _group("sweep", sweep_cli.RUN_GROUP)._group_actions, ids=lambda a: a.dest)
def test_every_option_of_the_sweep_run_group_is_refused_with_report(action, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    folder, name = tmp_path / "sweep", action.option_strings[0]
    err = _refused(["sweep", "--report", str(folder), *_typed(action)], capsys)
    assert err.startswith(f"pig-transit sweep: error: {name}")
    assert err.endswith(REPORT_REFUSAL.format(folder=folder, name=name))
    assert list(tmp_path.iterdir()) == []


def test_the_help_of_report_names_the_options_of_the_sweep_run_group_in_order():
    report = next(a for a in _subcommand("sweep")._actions if a.dest == "report")
    assert report.help.endswith("(no run: not with --out, --workers, --scheduler, --traces, --limit, --chunk, "
                                "--quiet)")


def test_an_option_added_to_the_run_group_is_refused_with_list(new_option, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert _refused(["run", "--list", NEW_OPTION, "x"], capsys) == (
        f"pig-transit run: error: {NEW_OPTION} = 'x' {LIST_REFUSAL.format(name=NEW_OPTION)}")


def test_an_option_added_to_the_sweep_run_group_is_refused_with_report_and_named_by_its_help(
        new_option, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "sweep"
    assert _refused(["sweep", "--report", str(folder), NEW_OPTION, "x"], capsys) == (
        f"pig-transit sweep: error: {NEW_OPTION} = 'x' {REPORT_REFUSAL.format(folder=folder, name=NEW_OPTION)}")
    report = next(a for a in _subcommand("sweep")._actions if a.dest == "report")
    assert report.help.endswith(f"(no run: not with {NEW_OPTION}, --out, --workers, --scheduler, --traces, "
                                "--limit, --chunk, --quiet)")  # the group's first: added as the group is
