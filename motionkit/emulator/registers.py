"""One emulated servo's control table: addresses and sizes from the model, initial values from
the ROBOTIS e-manual, and the access rules a real servo enforces."""

from __future__ import annotations

from dataclasses import dataclass, field

from motionkit.bus.physics import motor_for
from motionkit.servo_models import ServoModel

# X series initial values (e-manual, XL430-W250 control table); per-model gains come from
# motionkit.bus.physics.MOTORS, the model number from the SDK's model files.
X_DEFAULTS = {
    "Baud Rate": 1,
    "Return Delay Time": 250,
    "Drive Mode": 0,
    "Operating Mode": 3,
    "Secondary(Shadow) ID": 255,
    "Protocol Type": 2,
    "Moving Threshold": 10,
    "Temperature Limit": 72,
    "Max Voltage Limit": 140,
    "Min Voltage Limit": 60,
    "PWM Limit": 885,
    "Velocity Limit": 265,
    "Max Position Limit": 4095,
    "Min Position Limit": 0,
    "Shutdown": 52,
    "Status Return Level": 2,
    "Velocity I Gain": 1000,
    "Velocity P Gain": 100,
    "Present Input Voltage": 120,
    "Present Temperature": 30,
}
X_EEPROM_END = 64  # Torque Enable, the first RAM address
X_READ_ONLY = (
    "Model Number",
    "Model Information",
    "Firmware Version",
    "Registered Instruction",
    "Hardware Error Status",
    "Realtime Tick",
    "Moving",
    "Moving Status",
    "Present PWM",
    "Present Load",
    "Present Current",
    "Present Velocity",
    "Present Position",
    "Velocity Trajectory",
    "Position Trajectory",
    "Present Input Voltage",
    "Present Temperature",
    "Backup Ready",
)
# AX series (e-manual AX-12A); EEPROM below Torque Enable at 24
AX_DEFAULTS = {
    "Baud Rate": 1,
    "Return Delay Time": 250,
    "CW Angle Limit": 0,
    "CCW Angle Limit": 1023,
    "Temperature Limit": 70,
    "Min Voltage Limit": 60,
    "Max Voltage Limit": 140,
    "Max Torque": 1023,
    "Status Return Level": 2,
    "Alarm LED": 36,
    "Shutdown": 36,
    "CW Compliance Margin": 1,
    "CCW Compliance Margin": 1,
    "CW Compliance Slope": 32,
    "CCW Compliance Slope": 32,
    "Torque Limit": 1023,
    "Present Voltage": 120,
    "Present Temperature": 30,
    "Punch": 32,
}
AX_EEPROM_END = 24
AX_READ_ONLY = (
    "Model Number",
    "Firmware Version",
    "Present Position",
    "Present Speed",
    "Present Load",
    "Present Voltage",
    "Present Temperature",
    "Registered",
    "Moving",
)
FIRMWARE = 52  # a current X series firmware; `motionkit emulate --firmware` sets another
MEMORY = 1024

ACCESS_ERROR = 7  # Protocol 2.0 error numbers (e-manual, "Status Packet")
DATA_RANGE_ERROR = 4
DATA_LENGTH_ERROR = 5
ALERT = 0x80


@dataclass
class Registers:
    """Memory, field map and access rules of one servo."""

    model: ServoModel
    servo_id: int
    firmware: int = FIRMWARE
    memory: bytearray = field(default_factory=lambda: bytearray(MEMORY))

    def __post_init__(self) -> None:
        table = self.model.control_table
        if not table:
            raise ValueError(f"no control table for {self.model.name}")
        x = self.model.protocol == 2
        self.eeprom_end = X_EEPROM_END if x else AX_EEPROM_END
        read_only = X_READ_ONLY if x else AX_READ_ONLY
        self.read_only = [table[n] for n in read_only if n in table]
        defaults = dict(X_DEFAULTS if x else AX_DEFAULTS)
        defaults.update(
            {"Model Number": self.model.model_number or 0, "Firmware Version": self.firmware, "ID": self.servo_id}
        )
        if x:
            p, i, d = motor_for(self.model.name).gains
            defaults.update({"Position P Gain": p, "Position I Gain": i, "Position D Gain": d})
            defaults["Max Position Limit"], defaults["Min Position Limit"] = self.model.max_tick, self.model.min_tick
        for name, value in defaults.items():
            if name in table:
                self.set(name, value)

    def field(self, name: str) -> tuple[int, int]:
        return self.model.control_table[name]

    def has(self, name: str) -> bool:
        return name in self.model.control_table

    def get(self, name: str, signed: bool = False) -> int:
        address, size = self.field(name)
        return int.from_bytes(self.memory[address : address + size], "little", signed=signed)

    def set(self, name: str, value: int) -> None:
        address, size = self.field(name)
        self.memory[address : address + size] = (value % (1 << (8 * size))).to_bytes(size, "little")

    def read(self, address: int, length: int) -> bytes | None:
        if address < 0 or length < 0 or address + length > MEMORY:
            return None
        return bytes(self.memory[address : address + length])

    def writable(self, address: int, length: int, torque_on: bool) -> int:
        """0 if a write may go ahead, else the error number a real servo answers with."""
        if address < 0 or length <= 0 or address + length > MEMORY:
            return DATA_RANGE_ERROR
        if torque_on and address < self.eeprom_end:
            return ACCESS_ERROR  # EEPROM is locked while torque is on
        for start, size in self.read_only:
            if address < start + size and start < address + length:
                return ACCESS_ERROR
        return 0

    def write(self, address: int, data: bytes) -> None:
        self.memory[address : address + len(data)] = data
