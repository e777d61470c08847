"""What a command says back: nothing a user or a peer wrote reaches the terminal raw (control
characters escaped), a bound means what it says (0 is not "never"), and each small mistake is named
for what it is. In process through the CLI's entry point, as a user types it."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from pepper_mj.cli import main

RED = "\x1b[31m"


def _error(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    """The one line a refused command prints (exit 2, argparse's usage lines aside)."""
    try:
        code = main(list(argv))
    except SystemExit as ended:  # argparse: usage, then one error line
        code = ended.code
    assert code == 2
    err = capsys.readouterr().err
    return err.strip().splitlines()[-1]


def test_shown_escapes_control_characters_and_keeps_the_rest() -> None:
    from pepper_mj.checks import shown

    assert shown(f"a{RED}b\nc") == "a\\x1b[31mb\\nc"
    assert shown("é ü 日本 plain") == "é ü 日本 plain"


@pytest.mark.parametrize("argv", [
    ["hall", "--hall", f"no{RED}such.toml", "--policy", "builtin:scripted"],
    ["evaluate", "--policy", "builtin:scripted", "--scenes", f"no{RED}such.toml"],
    ["train", "--config", f"no{RED}such.toml"],
    ["evaluate", "--policy", f"no{RED}such.pt"],
])
def test_a_path_with_control_characters_is_printed_escaped(argv: list[str], capsys, monkeypatch, tmp_path: Path
                                                           ) -> None:
    monkeypatch.chdir(tmp_path)
    line = _error(capsys, *argv)
    assert "\x1b" not in line and "\\x1b[31m" in line, line


def test_a_run_name_that_leaves_runs_or_paints_the_terminal_is_refused(capsys, monkeypatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    for name, why in (("../../escape", "no '/'"), ("a\\u001b[31mb", "printable"), (".hidden", "leading '.'")):
        config = tmp_path / "run.toml"
        config.write_text(f'name = "{name}"\n')  # TOML's escape: the file holds the escape character
        line = _error(capsys, "train", "--config", str(config), "--episodes", "1", "--no-progress")
        assert "run.toml:1: name:" in line and why in line and "\x1b" not in line, line
    assert list(tmp_path.iterdir()) == [tmp_path / "run.toml"], "no run folder anywhere"


@pytest.mark.parametrize("argv, said", [
    (["robot", "run", "--url", "tcp://127.0.0.1:9", "--max-seconds", "0"], "leave the flag out for no end"),
    (["robot", "serve", "--episodes", "0"], "a positive integer"),
    (["hall", "--hall", "shop", "--policy", "builtin:scripted", "--hours", "1e-10"], "hours within 0.001..1000"),
])
def test_a_bound_of_zero_is_refused_not_read_as_never(argv: list[str], said: str, capsys) -> None:
    assert said in _error(capsys, *argv)


def test_a_hall_summary_with_nobody_greeted_counts_no_wrong_person() -> None:
    from pepper_mj.hall.figures import combined, summary

    assert summary([], [], 0.0)["wrong_person"] is None
    assert combined([])["wrong_person"] is None and combined([])["pool_overflow"] is None


def test_what_is_not_a_file_is_named_for_what_it_is(capsys, tmp_path: Path) -> None:
    folder, fifo = tmp_path / "folder", tmp_path / "fifo"
    folder.mkdir()
    os.mkfifo(fifo)
    for path, what in ((folder, "a folder"), (fifo, "a FIFO"), (Path("/dev/zero"), "a device")):
        for argv, kind in ((["hall", "--hall", str(path), "--policy", "builtin:scripted"], "hall file"),
                           (["evaluate", "--policy", "builtin:scripted", "--scenes", str(path)], "scene file"),
                           (["train", "--config", str(path)], "config file"),
                           (["evaluate", "--policy", str(path)], "checkpoint file")):
            assert _error(capsys, *argv) == f"pepper-mj: error: {path} is {what}, not a {kind}"


def test_a_hand_written_policy_to_start_training_from_is_named_as_such(capsys) -> None:
    line = _error(capsys, "train", "--init", "builtin:scripted", "--hall", "shop", "--episodes", "1")
    assert "builtin:scripted is written by hand and has no checkpoint" in line
    assert "one of builtin:default" in line and "builtin:random" not in line, line


def test_resume_refuses_the_flags_it_would_ignore(capsys, tmp_path: Path) -> None:
    line = _error(capsys, "train", "--resume", str(tmp_path), "--init", "builtin:default", "--hall", "shop")
    assert line.endswith("drop --init and --hall"), line


def test_a_robot_url_with_a_control_character_or_a_bracket_is_named_without_its_credentials(capsys) -> None:
    from pepper_mj.naoqi.reach import check_url
    from pepper_mj.service.robot import RobotError

    with pytest.raises(RobotError, match="control character") as err:
        check_url(f"tcp://10.0.0.1{RED}:9559")
    assert "\\x1b" in str(err.value) and "\x1b" not in str(err.value)
    with pytest.raises(RobotError, match="cannot be read") as err:
        check_url("tcp://nao:secret@[10.0.0.1:9559")
    assert "secret" not in str(err.value) and "***@[10.0.0.1:9559" in str(err.value)


def test_an_injected_failure_may_say_something_with_a_comma() -> None:
    from pepper_mj.naoqi.virtual import VirtualPepper
    from pepper_mj.naoqi.virtual.faults import parse_faults

    faults = parse_faults("wakeUp=fail:motors, too hot,getListData=hang@10s+5s", VirtualPepper())
    assert [(f.call, f.kind, f.message) for f in faults] == [
        ("ALMotion.wakeUp", "fail", "motors, too hot"), ("ALMemory.getListData", "hang", "injected failure")]


@pytest.mark.parametrize("line, said", [
    ("share = 2", "site.share: must be within [0, 1]"), ("share = nan", "site.share: must be finite"),
    ("share = -1", "site.share: must be within [0, 1]"), ("seconds = 1e12", "site.seconds: must be at most 86400"),
])
def test_a_site_table_is_checked_with_its_file_and_line(line: str, said: str, capsys, tmp_path: Path) -> None:
    config = tmp_path / "site.toml"
    config.write_text(f'name = "site"\n[site]\nhall = "shop"\n{line}\n')
    assert f"site.toml:4: {said}" in _error(capsys, "train", "--config", str(config), "--episodes", "1")


def test_a_room_for_the_panorama_or_nested_without_end_is_one_line(capsys) -> None:
    room = "size_m = [12, 10, 3], rt60_s = 0.6"
    line = _error(capsys, "evaluate", "--policy", "builtin:scripted", "--world", "panorama", "--hearing", "acoustic",
                  "--room", room)
    assert "--room" in line and "MuJoCo world" in line, line
    deep = "size_m = " + "[" * 600 + "1" + "]" * 600
    for argv in (["evaluate", "--policy", "builtin:scripted"], ["validate", "--policy", "builtin:scripted"],
                 ["robot", "serve"]):
        assert "--room" in _error(capsys, *argv, "--hearing", "acoustic", "--room", deep)


@pytest.mark.parametrize("old, new, said", [
    ("rt60_s = 0.6", "rt60_s = 4.0", "rt60_s: must be within [0, 3]"),
    ('name = "shop entrance"', 'name = "' + "n" * 100_000 + '"', "name: must be printable"),
])
def test_a_halls_acoustics_and_name_are_checked_with_its_file_and_line(old: str, new: str, said: str, capsys,
                                                                       tmp_path: Path) -> None:
    from pepper_mj.hall.hall_files import bundled_halls

    text = bundled_halls()["shop"].read_text()
    at = text[:text.index(old)].count("\n") + 1
    hall = tmp_path / "hall.toml"
    hall.write_text(text.replace(old, new, 1))
    line = _error(capsys, "hall", "--hall", str(hall), "--policy", "builtin:scripted", "--out", str(tmp_path / "o"))
    assert line.startswith(f"pepper-mj: error: {hall}:{at}: {said}"), line[:200]
    assert not (tmp_path / "o").exists()


def test_a_greeting_that_says_nothing_is_refused(capsys) -> None:
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    line = _error(capsys, "robot", "run", "--url", "tcp://127.0.0.1:9", "--greeting", " ")
    assert line == "pepper-mj: error: --greeting: must say something: a greeting in silence greets nobody"
    after = {sig: signal.getsignal(sig) for sig in before}
    assert after == before, "a robot command refused in process leaves the signal handlers as they were"


@pytest.mark.parametrize("compare", [["builtin:scripted"], ["builtin:random", "builtin:random"]])
def test_a_policy_named_twice_in_a_hall_is_refused_before_any_work(compare: list[str], capsys, tmp_path: Path) -> None:
    line = _error(capsys, "hall", "--hall", "shop", "--policy", "builtin:scripted", "--compare", *compare,
                  "--out", str(tmp_path / "o"))
    assert f"{compare[-1]} is named twice" in line and not (tmp_path / "o").exists()
