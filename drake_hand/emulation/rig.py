"""The emulated rig: emulated servos and board on pseudo-terminals, the simulated station as
their physics, and the hardware driver in this process, all on one memq:// DrakeLcm.

`DrakeLcmAdapter` lets the in-process driver share that DrakeLcm with the Diagram's
LcmSubscriberSystem / LcmPublisherSystem (python ``lcm.LCM("memq://")`` and
``DrakeLcm("memq://")`` are separate buses).
"""

from __future__ import annotations

import time

from pydrake.lcm import DrakeLcm

from drake_hand.emulation.emulated_hand import EmulatedHand
from drake_hand.emulation.sim_physics import SimulatedHandPhysics
from drake_hand.hardware.config import HardwareConfig
from drake_hand.hardware.driver import HandDriver
from drake_hand.station.hardware_interface import wait_for_status


class DrakeLcmAdapter:
    """The subset of the python ``lcm.LCM`` API that HandDriver uses, on top of a DrakeLcm.

    ``subscribe(channel, handler(channel, data))``, ``unsubscribe(sub)``,
    ``publish(channel, data)``, ``handle_timeout(ms)``, ``handle()``. Lets an in-process driver
    share one memq:// bus with a Diagram's LcmSubscriberSystem / LcmPublisherSystem.
    DrakeLcm cannot unsubscribe: an unsubscribed handler is just disabled.
    """

    class _Subscription:
        def __init__(self, channel, handler):
            self.channel = channel
            self.handler = handler
            self.active = True

    def __init__(self, drake_lcm):
        self.drake_lcm = drake_lcm
        self.handler_errors = 0

    def subscribe(self, channel: str, handler):
        sub = self._Subscription(channel, handler)

        def on_message(data: bytes, sub=sub):
            if not sub.active:
                return
            try:  # a handler must never throw into DrakeLcm
                sub.handler(sub.channel, bytes(data))
            except Exception:
                self.handler_errors += 1

        self.drake_lcm.Subscribe(channel, on_message)
        return sub

    def unsubscribe(self, sub) -> None:
        sub.active = False

    def publish(self, channel: str, data: bytes) -> None:
        self.drake_lcm.Publish(channel, data)

    def handle_timeout(self, timeout_ms: int) -> int:
        return self.drake_lcm.HandleSubscriptions(int(timeout_ms))

    def handle(self) -> int:
        return self.drake_lcm.HandleSubscriptions(100)


class EmulatedRig:
    """The whole hardware path with no hand: emulated servos and board on pseudo-terminals,
    moved by the simulated station's physics, and the real `HandDriver` on one DrakeLcm.

    `lcm_url="memq://"` keeps everything in this process (tests); `close()` stops it all.
    `physics_nice`: the physics thread's nice increment (`SimulatedHandPhysics`).
    `physics_scenario`: what the emulator's physics simulates (e.g. a drawn world,
    `station.world.station_scenario`; default `scenario`); the driver takes `scenario`'s servo
    section either way.
    """

    def __init__(self, scenario, link_dir, lcm_url: str = "memq://", physics_nice: int = 0,
                 physics_scenario=None, **config_overrides):
        self.hand = EmulatedHand(link_dir)
        settings = dict(servo_timeout_ms=50.0, status_max_age=0.2)
        settings.update(config_overrides)
        self.cfg = HardwareConfig(dynamixel_port=self.hand.dynamixel_port,
                                  board_port=self.hand.board_port, lcm_url=lcm_url, **settings)
        self.physics = SimulatedHandPhysics(physics_scenario or scenario, self.cfg,
                                            nice=physics_nice).attach(self.hand)
        self.hand.start()
        self.physics.start()
        self.lcm = DrakeLcm(lcm_url)
        self.bus = DrakeLcmAdapter(self.lcm)
        self.driver = HandDriver(self.cfg, self.bus, servo=scenario.servo)
        self.driver.start()

    def step(self) -> None:
        """One driver step (in this thread, as LCM handlers need); raises RuntimeError once the
        physics thread has failed."""
        self.driver.step()
        if self.physics.error is not None:
            raise RuntimeError(f"emulated physics failed: {self.physics.error!r}")

    def wait_for_driver(self, tries: int = 50) -> None:
        """Steps the driver until its first status is on the bus (RuntimeError after `tries`
        steps of up to 0.1 s): a hardware run's clock starts after it."""
        for _ in range(tries):
            self.step()
            if wait_for_status(self.lcm, self.cfg.status_channel, timeout=0.1):
                return
        raise RuntimeError("no status from the driver on the emulated hand")

    def run_paced(self, seconds: float, advance, until=None, step_driver: bool = True,
                  rate_hz: float = 30.0) -> bool:
        """For `seconds` of wall time at about `rate_hz`: step the driver (in this thread, as
        LCM handlers need), call `advance()` (e.g. the Diagram to the wall clock), stop early
        and return True once `until()` holds; re-raises a failure of the physics thread."""
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            t = time.monotonic()
            if step_driver:
                self.driver.step()
            advance()
            assert self.physics.error is None, self.physics.error
            if until is not None and until():
                return True
            time.sleep(max(0.0, 1 / rate_hz - (time.monotonic() - t)))
        return False

    def close(self) -> None:
        self.driver.shutdown()
        self.physics.stop()
        self.hand.stop()
