"""The driver's ServoBus against the emulated XM430 servos through the real dynamixel-sdk."""

import time

import numpy as np
import pytest
from dynamixel_sdk import COMM_SUCCESS, PacketHandler, PortHandler

from drake_hand.emulation import servo_emulator as se
from drake_hand.hardware.servo_bus import ServoBus, ServoBusError


def test_crc_and_ping_packet():
    assert se.make_packet(1, b"\x01", stuffing=False) == bytes.fromhex("FFFFFD0001030001194E")
    assert se.stuff(b"\x55\x00\xff\xff\xfd\x00") == b"\x55\x00\xff\xff\xfd\xfd\x00"


@pytest.fixture
def emu():
    with se.ServoEmulator(ids=(1, 2)) as e:
        yield e


@pytest.fixture
def bus(emu):
    b = ServoBus(emu.path, ids=(1, 2), timeout_ms=50.0)
    b.open()
    yield b
    b.close()


def test_ping_and_model_check(emu, bus):
    assert bus.check() == {1: 1020, 2: 1020}
    bad = ServoBus(emu.path, ids=(1, 3), timeout_ms=50.0)
    bad.open()
    with pytest.raises(ServoBusError, match="servo 3 did not answer"):
        bad.check()
    bad.close()


def test_configure_and_eeprom_protection(emu, bus):
    bus.configure(current_limit=600, position_p_gain=900)
    for i in (1, 2):
        s = emu.servos[i]
        assert s.get("operating_mode") == 5 and s.get("current_limit") == 600
        assert s.get("position_p_gain") == 900
    bus.set_torque(True)
    assert emu.servos[1].get("torque_enable") == 1
    # EEPROM is writable only with torque off: the servo answers Access Error (7)
    with pytest.raises(ServoBusError, match="refused"):
        bus._write(0, 11, 1, 3, "operating mode")
    assert emu.servos[1].get("operating_mode") == 5


def test_goal_positions_reach_table_and_present_positions_return(emu, bus):
    bus.configure(current_limit=600)
    bus.set_torque(True)
    goal = np.array([1.0, -2.5])  # rad; mode 5 is multi-turn, negative allowed
    assert bus.write_goal_positions(goal)
    time.sleep(0.05)
    assert emu.servos[1].get("goal_position") == round(1.0 / se.RAD_PER_COUNT)
    assert emu.servos[2].get("goal_position") == round(-2.5 / se.RAD_PER_COUNT)
    deadline = time.time() + 2.0
    while time.time() < deadline:
        st = bus.read_state()
        if st.ok.all() and np.allclose(st.position, goal, atol=2e-3):
            break
    assert st.ok.all()
    np.testing.assert_allclose(st.position, goal, atol=2e-3)
    assert np.all(np.abs(st.current) <= 600 * 2.69e-3 + 1e-9)


def test_directions_and_offsets_round_trip():
    b = ServoBus("/dev/null", directions=(1, -1), zero_offsets=(0.5, -1.0))
    q = np.array([3.0, 7.0])
    np.testing.assert_allclose(b.counts_to_rad(b.rad_to_counts(q)), q, atol=1e-3)


def test_hardware_error_reported_with_id_and_bits(emu, bus):
    bus.configure(current_limit=600)
    bus.set_torque(True)
    emu.set_hardware_error(2, 0x20)  # overload
    st = bus.read_state()
    assert list(st.hardware_error) == [0, 0x20]
    assert "servo 2" in bus.last_error_text[1] and "0x20" in bus.last_error_text[1]
    assert "overload" in bus.last_error_text[1]
    assert emu.servos[2].get("torque_enable") == 0  # the servo shut down
    # status packets carry the alert bit; torque cannot be re-enabled until reboot
    ph, port = PacketHandler(2.0), bus.port
    _, comm, err = ph.read1ByteTxRx(port, 2, 70)
    assert comm == COMM_SUCCESS and err & 0x80
    assert bus.set_torque(True, raise_on_error=False) == [True, False]
    assert bus.reboot(2)
    assert bus.read_hardware_errors() == [0, 0]


def test_silent_servo_and_corrupt_replies(emu, bus):
    emu.set_silent(2)
    st = bus.read_state()
    assert list(st.ok) == [True, False] and bus.comm_errors[1] >= 1
    emu.set_silent(2, False)
    emu.corrupt_replies(1)
    for _ in range(3):
        st = bus.read_state()
    assert st.ok.all()
    time.sleep(bus.reprobe_period)


def test_byte_stuffed_reply_is_destuffed_by_sdk(emu):
    ph = PacketHandler(2.0)
    port = PortHandler(emu.path)
    assert port.openPort()
    emu.servos[1].table[132:136] = bytes((0xFF, 0xFF, 0xFD, 0x00))
    value, comm, err = ph.read4ByteTxRx(port, 1, 132)
    assert (value, comm, err) == (0x00FDFFFF, COMM_SUCCESS, 0)
    port.closePort()


def test_physics_hook_drives_present_state(emu, bus):
    seen = []

    def physics(inputs):
        seen.append(inputs)
        return [se.ServoPhysicsOutput(0.25 * s.dxl_id, 0.0, 0.1) for s in inputs]

    emu.set_physics(physics)
    time.sleep(0.05)
    st = bus.read_state()
    np.testing.assert_allclose(st.position, [0.25, 0.5], atol=2e-3)
    np.testing.assert_allclose(st.current, [0.1, 0.1], atol=3e-3)
    assert [s.dxl_id for s in seen[-1]] == [1, 2]
