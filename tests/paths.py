"""Where the tests find the project's files and the shared third-party data."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROFILES = ROOT / "profiles"
HEXAPOD = PROFILES / "hexapod" / "robot.toml"
BIOLOID = PROFILES / "bioloid" / "robot.toml"
PAN_TILT = PROFILES / "pan-tilt" / "robot.toml"
SHARED_DATA = ROOT.parent / "shared" / "data"


def copy_files(folder: Path, source: Path, *names: str) -> Path:
    """The files ``names`` of the folder ``source`` (a shipped robot's, say) copied byte for
    byte into ``folder``; ``folder``, for a path of one of them."""
    for name in names:
        (folder / name).write_bytes((source / name).read_bytes())
    return folder
