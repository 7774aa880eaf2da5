"""Where the tests find the project's files and the shared third-party data."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROFILES = ROOT / "profiles"
HEXAPOD = PROFILES / "hexapod" / "robot.toml"
BIOLOID = PROFILES / "bioloid" / "robot.toml"
PAN_TILT = PROFILES / "pan-tilt" / "robot.toml"
SHARED_DATA = ROOT.parent / "shared" / "data"
