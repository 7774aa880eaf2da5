"""Register addresses for the tests, from the control tables motionkit reads (the SDK's model
files; the e-manual's tables for Protocol 1.0), so a test names a register, not a number.

tests/test_conformance.py and tests/test_wire.py keep the e-manual's numbers written out on
purpose: they check those tables and the packets against the manual itself.
"""

from motionkit.servo_models import lookup


def addresses(model: str) -> dict[str, int]:
    """Every register of ``model`` by name: its address."""
    return {name: address for name, (address, _) in lookup(model).control_table.items()}


X = addresses("XL430-W250")  # the X series in Protocol 2.0 (the hexapod's, the pan-tilt's)
AX = addresses("AX-12A")  # Protocol 1.0 (the Bioloid's)
