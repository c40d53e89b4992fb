"""`drake-hand driver` and `drake-hand emulate`: the hardware driver and the emulated hardware."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from drake_hand.hardware.config import ConfigError, HardwareConfig, load_hardware_config


def _fail(message: str, code: int = 1) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _load(config: Optional[Path], **overrides) -> HardwareConfig:
    try:
        cfg = load_hardware_config(config)
        return cfg.replace(**{k: v for k, v in overrides.items() if v is not None})
    except ConfigError as e:
        _fail(str(e), 2)


def _sigterm_as_interrupt() -> None:
    """Treat SIGTERM like Ctrl-C so that the driver still turns the torque off."""
    import signal

    def handler(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def _make_lcm(url: str):
    import lcm

    try:
        return lcm.LCM(url) if url else lcm.LCM()
    except Exception as e:
        _fail(f"lcm_url = {url!r}: cannot create LCM: {e}", 2)


def check_devices(cfg: HardwareConfig, echo=typer.echo) -> list[str]:
    """Ping every servo and the board; print what was found; return the problems."""
    from drake_hand.hardware.driver import make_board_link, make_servo_bus
    from drake_hand.hardware.servo_bus import ServoBusError

    problems = []
    bus = make_servo_bus(cfg)
    try:
        bus.open()
        for dxl_id, model in bus.ping().items():
            if model is None:
                problems.append(f"servo {dxl_id} did not answer on {cfg.dynamixel_port}")
                echo(f"servo {dxl_id}: MISSING")
            else:
                echo(f"servo {dxl_id}: model {model}"
                     + ("" if model == 1020 else " (expected 1020, XM430-W350)"))
                if model != 1020:
                    problems.append(f"servo {dxl_id} is model {model}, expected 1020")
        errors = bus.read_hardware_errors()
        for dxl_id, bits in zip(bus.ids, errors):
            if bits:
                problems.append(f"servo {dxl_id} hardware error 0x{bits:02X}")
    except ServoBusError as e:
        problems.append(str(e))
    finally:
        bus.close()
    link = make_board_link(cfg)
    pong = link.ping(timeout=0.5)
    if pong is None:
        problems.append(f"board did not answer PING on {cfg.board_port}"
                        + (f" ({link.last_error_text})" if link.last_error_text else ""))
        echo("board: MISSING")
    else:
        echo(f"board: protocol {pong.protocol_version}, firmware 0x{pong.firmware_id:08X}")
        from drake_hand.hardware.board_protocol import PROTOCOL_VERSION

        if pong.protocol_version != PROTOCOL_VERSION:
            problems.append(f"board protocol {pong.protocol_version} != {PROTOCOL_VERSION}")
        deadline = time.monotonic() + 0.3
        while link.latest is None and time.monotonic() < deadline:
            link.poll()
            time.sleep(0.01)
        if link.latest is None:
            problems.append("board answered PING but sent no STATE_REPORT")
        else:
            echo(f"board: encoders {list(link.latest.encoder_counts)}, "
                 f"ToF {list(link.latest.tof_range_mm)} mm")
    link.close()
    return problems


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @app.command("driver")
    def driver(
        dynamixel_port: Optional[str] = typer.Option(None, help="Dynamixel bus device "
                                                     "(default: from the config)."),
        board_port: Optional[str] = typer.Option(None, help="Board serial device "
                                                 "(default: from the config)."),
        lcm_url: Optional[str] = typer.Option(None, help='LCM URL ("" = LCM default).'),
        config: Optional[Path] = typer.Option(None, help="HardwareConfig YAML "
                                              "(default: diagrams/hardware_config.yaml)."),
        check: bool = typer.Option(False, "--check", help="Ping every device and exit."),
    ) -> None:
        """Run the hand hardware driver: servos + board <-> LCM HAND_STATUS / HAND_COMMAND."""
        from drake_hand.hardware.driver import HandDriver
        from drake_hand.hardware.servo_bus import ServoBusError

        cfg = _load(config, dynamixel_port=dynamixel_port, board_port=board_port,
                    lcm_url=lcm_url)
        if check:
            problems = check_devices(cfg)
            if problems:
                _fail("; ".join(problems))
            typer.echo("all devices found")
            return
        _sigterm_as_interrupt()
        drv = HandDriver(cfg, _make_lcm(cfg.lcm_url))
        try:
            drv.start()
        except ServoBusError as e:
            drv.shutdown()
            _fail(str(e))
        typer.echo(f"driver running: status on {cfg.status_channel} at {cfg.status_rate:g} Hz, "
                   f"commands on {cfg.command_channel}; Ctrl-C to stop")
        drv.run()
        typer.echo("driver stopped, torque off")

    @app.command("emulate")
    def emulate(
        lcm_url: Optional[str] = typer.Option(None, help="If given, also run the driver on the "
                                              'emulated devices, on this LCM URL ("" = default).'),
        link_dir: Optional[Path] = typer.Option(None, help="Create stable symlinks "
                                                "DIR/dynamixel and DIR/board to the ptys."),
        config: Optional[Path] = typer.Option(None, help="HardwareConfig YAML for the driver."),
    ) -> None:
        """Emulate the servos and the board on pseudo-terminals until Ctrl-C."""
        from drake_hand.hardware.driver import HandDriver
        from drake_hand.hardware.emulated_hand import EmulatedHand

        cfg = _load(config) if lcm_url is not None else None
        _sigterm_as_interrupt()
        hand = EmulatedHand(link_dir).start()
        typer.echo(f"dynamixel port: {hand.dynamixel_port}")
        typer.echo(f"board port: {hand.board_port}")
        drv = None
        try:
            if cfg is not None:
                cfg = cfg.replace(dynamixel_port=hand.dynamixel_port, board_port=hand.board_port,
                                  lcm_url=lcm_url)
                drv = HandDriver(cfg, _make_lcm(cfg.lcm_url))
                drv.start()
                typer.echo(f"driver running on LCM {lcm_url or '(default)'}")
                drv.run()
            else:
                while True:
                    time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            hand.stop()
        typer.echo("emulators stopped")
