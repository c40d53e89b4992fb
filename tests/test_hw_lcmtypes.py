"""The committed lcm-gen output matches a fresh regeneration byte for byte."""


from drake_hand.hardware.lcmtypes import regenerate as regen
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t


def test_committed_files_match_lcm_gen(tmp_path):
    out = regen.regenerate(tmp_path)
    committed = regen.LCM_DIR / regen.PACKAGE
    names = sorted(p.name for p in out.glob("*.py"))
    assert names == ["__init__.py", "hand_command_t.py", "hand_status_t.py"]
    for name in names:
        assert (out / name).read_bytes() == (committed / name).read_bytes(), name
    assert sorted(p.name for p in committed.glob("*.py")) == names


def test_round_trip():
    s = hand_status_t()
    s.utime, s.motor_position, s.servo_fresh = 5, [1.5, -2.0], [True, False]
    s.fault_text = "servo 2 hardware error 0x20 (overload)"
    d = hand_status_t.decode(s.encode())
    assert (d.utime, list(d.motor_position), list(d.servo_fresh), d.fault_text) == \
        (5, [1.5, -2.0], [True, False], s.fault_text)
    c = hand_command_t()
    c.brake = [True] * 6
    assert list(hand_command_t.decode(c.encode()).brake) == [True] * 6
