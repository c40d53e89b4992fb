"""Both emulators together: the whole hand's hardware on two pseudo-terminals.

``EmulatedHand(link_dir=None).start()`` creates the servo bus pty (IDs from ``servo_ids``) and the
board pty; ``dynamixel_port`` / ``board_port`` are the device paths to give the driver. To drive
them from a simulation, pass callbacks to ``connect_physics(servo_physics, board_physics)``:
``servo_physics(list[ServoPhysicsInput]) -> list[ServoPhysicsOutput]`` (motor goal in, motor
position/velocity/current out, SI, motors left, right) and ``board_physics(t, brakes) ->
BoardSample`` (6 brake states in, encoder counts / ToF ranges out; see
``board_emulator.angles_to_counts``). Without them the internal motor model runs and the board
reports the values of ``board.set_state``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from drake_hand.emulation.board_emulator import BoardEmulator, BoardPhysicsCallback
from drake_hand.emulation.servo_emulator import PhysicsCallback, ServoEmulator


class EmulatedHand:
    """Emulated servos + board. Context manager; ``stop()`` closes both ptys."""

    def __init__(self, link_dir: str | Path | None = None, servo_ids: Sequence[int] = (1, 2)):
        link = Path(link_dir) if link_dir is not None else None
        if link is not None:
            link.mkdir(parents=True, exist_ok=True)
        self.servos = ServoEmulator(servo_ids, link_path=link / "dynamixel" if link else None)
        self.board = BoardEmulator(link_path=link / "board" if link else None)

    @property
    def dynamixel_port(self) -> str:
        return self.servos.path

    @property
    def board_port(self) -> str:
        return self.board.path

    def connect_physics(self, servo_physics: PhysicsCallback | None = None,
                        board_physics: BoardPhysicsCallback | None = None) -> None:
        """Install the simulation hooks (None = the internal models)."""
        self.servos.set_physics(servo_physics)
        self.board.set_physics(board_physics)

    def start(self) -> "EmulatedHand":
        self.servos.start()
        self.board.start()
        return self

    def stop(self) -> None:
        self.servos.stop()
        self.board.stop()

    def __enter__(self) -> "EmulatedHand":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
