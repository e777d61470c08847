"""A hall by its file or a bundled name, read and checked as a whole before any work: what the file says
(:mod:`pepper_mj.hall.hall_files`), then whether people can walk it as JuPedSim will
(:mod:`pepper_mj.hall.walkable`, the hall extra, which every use of a hall needs)."""

from __future__ import annotations

from pathlib import Path

from pepper_mj.checks import SettingError, in_file
from pepper_mj.files import named_file
from pepper_mj.hall.hall_files import Hall, HallFileError, bundled_halls, read_hall


def load_hall(value: str | Path) -> Hall:
    """The hall a file (or a bundled name: shop, corridor, museum) describes, checked as a whole; a mistake
    is one line naming the file, the line and the key."""
    file = named_file(value, bundled_halls(), HallFileError, "hall file")
    hall = read_hall(file)
    try:
        from pepper_mj.hall.walkable import check_walkable
    except ModuleNotFoundError as err:
        raise HallFileError(f"halls need the hall extra ({err.name} is missing): "
                            "pip install -c constraints.txt 'pepper_mj[hall]'") from None
    try:
        check_walkable(hall)
    except SettingError as exc:
        raise in_file(exc, [(file, file.read_text(encoding="utf-8"))], HallFileError) from None
    return hall
