"""scan, emulate and bench bus from the command line."""

from __future__ import annotations

import math

import pytest

from motionkit.bench.machine import cpu_jiffies
from motionkit.bench.report import percent
from motionkit.emulator import Emulator
from tests.clirun import invoke
from tests.paths import HEXAPOD


@pytest.mark.realtime
def test_scan_finds_every_servo_of_the_emulated_chain() -> None:
    with Emulator(HEXAPOD) as emu:
        result = invoke(["scan", "--port", emu.port, "--baud", "1000000"])
    assert result.exit_code == 0, result.output
    rows = [line for line in result.stdout.splitlines() if "XL430-W250" in line]
    assert len(rows) == 18 and rows[0].split()[:2] == ["1", "1000000"]
    assert "500 us" in rows[0] and rows[0].endswith("none")
    assert "18 servo(s) at 1000000 baud" in result.stdout and "347 with return delay 0" in result.stdout


@pytest.mark.realtime
def test_scan_at_a_baud_where_nobody_answers_exits_1() -> None:
    silent = [arg for i in range(1, 19) for arg in ("--silence", str(i))]
    with Emulator(HEXAPOD, extra=silent) as emu:
        result = invoke(["scan", "--port", emu.port, "--baud", "1000000"])
    assert result.exit_code == 1 and "no servo answered" in result.stdout


def test_scan_without_a_port_lists_ports() -> None:
    result = invoke(["scan"])
    assert result.exit_code == 0
    assert result.stdout.strip()  # ports, or the advice to use the emulator


@pytest.mark.realtime
def test_emulate_refuses_bad_arguments() -> None:
    result = invoke(["emulate", "--robot", "no/such/robot.toml"])
    assert result.exit_code == 2 and "robot file not found" in result.stderr
    result = invoke(["emulate", "--robot", str(HEXAPOD), "--hardware-error", "five"])
    assert result.exit_code == 2 and "--hardware-error takes ID:BITS@SECONDS" in result.stderr
    result = invoke(["emulate", "--robot", str(HEXAPOD), "--start-deg", "1,2"])
    assert result.exit_code == 2 and "--start-deg needs 18 angles" in result.stderr


@pytest.mark.realtime
def test_bench_bus_reports_every_row_beside_its_ceiling() -> None:
    result = invoke(["bench", "bus", "--seconds", "0.3", "--baud", "1000000"])
    assert result.exit_code == (1 if "MISSED" in result.stdout else 0), result.output  # 1: a target missed
    assert "(target <= 250 us: " in result.stdout
    assert "two buses on the wire model: target >= 1.8 x one bus: " in result.stdout
    lines = [line.split() for line in result.stdout.splitlines() if line.strip().startswith("1000000")]
    assert len(lines) == 2
    assert lines[0][4] == "962" and lines[1][-3] == "278"  # the ceilings, from packet sizes


TRIPOD = HEXAPOD.with_name("tripod.toml")


@pytest.mark.realtime
def test_bench_play_reports_the_floor_the_player_and_the_search() -> None:
    short = ["--seconds", "0.5", "--rate", "100", "--target-seconds", "0.5", "--trial-seconds", "0.5"]
    result = invoke(["bench", "play", "--motion", str(TRIPOD), *short])
    verdicts = [line for line in result.stdout.splitlines() if "(target " in line or "target >= " in line]
    assert len(verdicts) == 3, result.output  # the 200 Hz run's, the search's, two buses against one
    assert result.exit_code == (1 if any("MISSED" in v for v in verdicts) else 0), result.output
    table, _, split = result.stdout.partition("line             layout")
    rows = [line.split() for line in table.splitlines() if line.split()[:1] in (["clock"], ["emulated"], ["SimBus"])]
    layouts = [line.split() for line in split.splitlines() if line.startswith(("wire model", "emulated chains"))]
    assert [(r[0], " ".join(r[2:6])) for r in layouts] == [
        ("wire", "1 bus of 18"),
        ("wire", "2 buses of 9+9"),
        ("emulated", "1 bus of 18"),
        ("emulated", "2 buses of 9+9"),
    ]
    assert all(float(r[-2]) > 0 for r in layouts) and layouts[0][-1] == "1.00" and layouts[2][-1] == "1.00"
    names = [" ".join(r[:2]) for r in rows]
    assert names == ["clock alone", "emulated chain", "SimBus (real", "clock alone", "emulated chain"]
    assert rows[1][2] == "100" and rows[1][3] == "1/1"  # 100 Hz, reading every cycle
    if cpu_jiffies() is not None:  # Linux: each run's stolen share of CPU time, last
        assert all(0.0 <= float(r[-1].rstrip("%")) <= 100.0 for r in rows)
    assert "200 Hz on the emulated chain for 0.5 s:" in result.stdout
    assert "of the bus's ceiling 347 Hz" in result.stdout  # one write and one position read of 18 servos
    flat_out = next(line for line in result.stdout.splitlines() if line.startswith("flat out"))
    cycle_ms = float(flat_out.split("median cycle ")[1].split()[0])
    assert cycle_ms > 2.88 and "the cycle on the wire alone is 2.880 ms" in flat_out  # no cycle beats the wire


@pytest.mark.realtime
def test_bench_play_refuses_a_motion_that_is_not_a_loop() -> None:
    result = invoke(["bench", "play", "--motion", str(TRIPOD.with_name("stand-up.toml"))])
    assert result.exit_code == 2 and "bench play needs a looping motion" in result.stderr


def test_stolen_time_is_read_from_the_cpu_line_of_proc_stat() -> None:
    # a first line of /proc/stat as this machine printed it: user nice system idle iowait irq
    # softirq steal guest guest_nice (guest time is counted in user already)
    line = "cpu  1172474 0 44773 2099832 8752 0 57855 53660 0 0\n"
    assert cpu_jiffies(line) == (53660, 1172474 + 44773 + 2099832 + 8752 + 57855 + 53660)
    assert cpu_jiffies("intr 12 0 3") is None and cpu_jiffies("cpu 1 2 3") is None
    assert percent(0.0123) == "1.2%" and percent(math.nan) == "-"


@pytest.mark.realtime
def test_bench_emulator_reports_each_workload_and_a_moving_reading() -> None:
    result = invoke(["bench", "emulator", "--reads", "200", "--quiet-s", "0.05"])
    assert result.exit_code == 0, result.output
    rows = [line for line in result.output.splitlines() if line.startswith("| ") and "µs" in line]
    assert [r.split(" | ")[0].strip("| ") for r in rows] == [
        "read, back to back",
        "read after 0.05 s quiet",
        "fast sync read x18, back to back",
    ]
    changed = rows[0].split(" | ")[-1].strip(" |")
    seen, _, total = changed.partition(" of ")
    assert int(total) >= 190 and int(seen) > 20  # the servo moved while it was polled


def test_the_benchmarks_one_table_printer_aligns_names_left_and_figures_right() -> None:
    from motionkit.bench.report import table, verdict

    text = table(("name", "value"), [("a", 1.5), ("longer", 12)], notes=["a note"])
    assert text.splitlines() == ["name    value", "a         1.5", "longer     12", "a note"]
    assert table(("x", "y"), [("1", "2")], align="rl").splitlines() == ["x  y", "1  2"]
    assert [verdict(v) for v in (True, False, None)] == ["met", "MISSED", "n/a"]
    with pytest.raises(ValueError):  # a row of the wrong width is the renderer's bug, not a short table
        table(("x", "y"), [("1",)])


def test_bench_import_times_motionkit_beside_numpy_in_fresh_interpreters() -> None:
    result = invoke(["bench", "import", "--runs", "1"])
    assert result.exit_code in (0, 1), result.output  # 1: the target missed on this machine now
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["statement", "median", "ms", "range", "ms", "x", "numpy"]
    assert [line.split()[1] for line in lines[1:4]] == ["numpy", "motionkit", "motionkit.cli"]
    assert lines[1].split()[-1] == "1.00" and ("met" in lines[-1] or "MISSED" in lines[-1])
