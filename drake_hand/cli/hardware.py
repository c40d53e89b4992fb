"""`drake-hand driver` and `drake-hand emulate`: the hardware driver and the emulated hardware."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from drake_hand.hardware.config import ConfigError, HardwareConfig
from drake_hand.scenario import load_hardware_config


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


def check_log(path: Path) -> str:
    """Refuse (exit 2, one line) a file that is not an LCM log; '' if it is whole, else one
    line saying its last event is cut short (the complete ones are still replayed)."""
    from drake_hand.experiments.replay import log_extent

    if not Path(path).is_file():
        _fail(f"log {path} not found")
    try:
        events, end, size = log_extent(path)
    except Exception as e:
        _fail(f"log {path}: not readable as an LCM log ({e})", 2)
    if events == 0:
        _fail(f"log {path}: no complete LCM event in {size} bytes (not an LCM log?)", 2)
    if end < size:
        return (f"log {path}: the last {size - end} bytes are a truncated event (ignored); "
                f"{events} complete events")
    return ""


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
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML whose servo section "
                                                "(current limit, motor position limits) the "
                                                "driver applies (default: diagrams/default.yaml)."),
        check: bool = typer.Option(False, "--check", help="Ping every device and exit."),
    ) -> None:
        """Run the hand hardware driver: servos + board <-> LCM HAND_STATUS / HAND_COMMAND."""
        from drake_hand.cli.common import load_scenario_or_exit
        from drake_hand.hardware.driver import HandDriver
        from drake_hand.hardware.servo_bus import ServoBusError

        cfg = _load(config, dynamixel_port=dynamixel_port, board_port=board_port,
                    lcm_url=lcm_url)
        servo = load_scenario_or_exit(scenario).servo
        if check:
            problems = check_devices(cfg)
            if problems:
                _fail("; ".join(problems))
            typer.echo("all devices found")
            return
        _sigterm_as_interrupt()
        drv = HandDriver(cfg, _make_lcm(cfg.lcm_url), servo=servo)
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
        config: Optional[Path] = typer.Option(None, help="HardwareConfig YAML (driver, encoder "
                                              "offsets / directions for the sim physics)."),
        physics: str = typer.Option("sim", help="sim: the simulated station moves the emulated "
                                    "hand; internal: servos track goals, board reports fixed "
                                    "values."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML: the simulated world "
                                                "(--physics sim) and the driver's servo section "
                                                "(default: diagrams/default.yaml)."),
        realtime_rate: float = typer.Option(1.0, help="Simulated s per wall s (--physics sim)."),
        seed: int = typer.Option(0, help="--physics sim: simulate the world that trial SEED "
                                 "draws from the scenario's world: section (sensors, friction, "
                                 "mass, ...), with that trial's ToF noise stream."),
        html: Optional[Path] = typer.Option(None, help="On exit, write a Meshcat replay of the "
                                            "emulated (simulated) world here (--physics sim)."),
        duration: Optional[float] = typer.Option(None, help="Stop after this many wall s "
                                                 "(default: until Ctrl-C)."),
        fault: Optional[list[str]] = typer.Option(
            None, "--fault", help="Inject a fault (repeatable): TARGET:KIND[=VALUE][@START]. "
            "servoN: late=DUR, short, badcrc, bitflip, foreign, silent, hwerror=BITS; board: "
            "corrupt[=FRACTION], silent[=DUR], portloss[=DUR]. E.g. servo2:late=60ms, "
            "servo1:hwerror=0x20@3s, board:portloss=2s@5s."),
    ) -> None:
        """Emulate the servos and the board on pseudo-terminals until Ctrl-C (or --duration)."""
        from drake_hand.cli.common import check_number, check_writable
        from drake_hand.emulation.emulated_hand import EmulatedHand
        from drake_hand.hardware.driver import HandDriver

        check_number("--duration", duration, positive=True)
        check_number("--realtime-rate", realtime_rate, positive=True)
        check_number("--seed", seed, minimum=0)
        check_writable("--html", html)
        from drake_hand.emulation.faults import FaultError, FaultSchedule, parse_fault

        try:
            faults = [parse_fault(f) for f in (fault or [])]
        except FaultError as e:
            _fail(str(e), 2)
        if physics not in ("sim", "internal"):
            _fail(f"--physics {physics!r}: expected 'sim' or 'internal'", 2)
        if html is not None and physics != "sim":
            _fail("--html needs --physics sim", 2)
        from drake_hand.cli.common import load_scenario_or_exit

        cfg = _load(config)
        for f in faults:
            if f.target != "board" and f.target not in cfg.servo_ids:
                _fail(f"--fault servo{f.target}: no servo {f.target} (servo_ids "
                      f"{cfg.servo_ids})", 2)
        scn = load_scenario_or_exit(scenario)
        sim_physics = meshcat = None
        from drake_hand.station.world import sample_world

        drawn = sample_world(scn.world, seed)
        if physics == "sim":
            from drake_hand.emulation.sim_physics import SimulatedHandPhysics

            if html is not None:
                from pydrake.geometry import Meshcat

                meshcat = Meshcat()
                meshcat.StartRecording(frames_per_second=30.0)
            from drake_hand.experiments.seeds import seed_streams
            from drake_hand.station.world import station_scenario

            world = station_scenario(scn, drawn)
            world.tof.seed = seed_streams(seed)["tof"]
            sim_physics = SimulatedHandPhysics(world, cfg, meshcat=meshcat,
                                               realtime_rate=realtime_rate)
        _sigterm_as_interrupt()
        hand = EmulatedHand(link_dir, servo_ids=cfg.servo_ids)
        if sim_physics is not None:
            sim_physics.attach(hand)
        hand.start()
        schedule = FaultSchedule(hand, faults, echo=typer.echo).start() if faults else None
        typer.echo(f"dynamixel port: {hand.dynamixel_port}")
        typer.echo(f"board port: {hand.board_port}")
        typer.echo(f"physics: {physics}" + (f" (simulated station, realtime rate "
                                            f"{realtime_rate:g})" if sim_physics else ""))
        if sim_physics is not None and drawn:
            typer.echo(f"world of trial seed {seed}: " + ", ".join(
                f"{k} {np.round(v, 3).tolist() if isinstance(v, list) else round(v, 3)}"
                for k, v in drawn.items()))
        drv = drv_thread = None
        try:
            if lcm_url is not None:
                import threading

                cfg = cfg.replace(dynamixel_port=hand.dynamixel_port, board_port=hand.board_port,
                                  lcm_url=lcm_url)
                drv = HandDriver(cfg, _make_lcm(cfg.lcm_url), servo=scn.servo)
                drv.start()
                typer.echo(f"driver running on LCM {lcm_url or '(default)'}")
                drv_thread = threading.Thread(target=drv.run, args=(duration,), daemon=True)
                drv_thread.start()
            # the main thread runs the physics (Drake's Meshcat is bound to this thread)
            t_end = None if duration is None else time.monotonic() + duration
            if sim_physics is not None:
                sim_physics.run(duration)
                if sim_physics.error is not None:
                    raise sim_physics.error
            else:
                while t_end is None or time.monotonic() < t_end:
                    time.sleep(0.05)
        except KeyboardInterrupt:
            pass
        finally:
            if schedule is not None:
                schedule.stop()
            if drv is not None:
                drv.stop()
                drv_thread.join(timeout=5.0)
                typer.echo("driver stopped, torque off")
            hand.stop()
            if sim_physics is not None:
                typer.echo(f"simulated {sim_physics.time:.2f} s; final joints (deg) "
                           + " ".join(f"{v:.1f}" for v in np.rad2deg(sim_physics.joint_angles())))
        if meshcat is not None:
            from drake_hand.cli.common import write_replay

            write_replay(meshcat, html)
        typer.echo("emulators stopped")

    @app.command("calibrate")
    def calibrate(
        hardware: bool = typer.Option(False, "--hardware", help="Sweep the real hand through "
                                      "the LCM interface (a driver must be running; take the "
                                      "object out of the hand first)."),
        emulated: bool = typer.Option(False, "--emulated", help="With --hardware: no hand; the "
                                      "emulated servos and board (moved by the simulated "
                                      "station with --seed's sensors) and the driver in this "
                                      "process on LCM memq://."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML: the filter's model "
                                                "the fit uses, and in simulation the world "
                                                "whose sensors are swept (default: "
                                                "diagrams/default.yaml)."),
        seed: int = typer.Option(0, help="Simulated and emulated sweeps: the trial seed whose "
                                 "world (scenario world:) the sensors are drawn from."),
        steps: int = typer.Option(7, help="Configurations per finger (the sweep is steps x "
                                  "steps, about 1.8 s each)."),
        out: Optional[Path] = typer.Option(None, help="Write the calibration here as YAML, for "
                                           "`trial --calibration` or to paste into a scenario."),
        json_out: Optional[Path] = typer.Option(None, "--json", help="Write the fit, what it "
                                                "rests on and (simulated) its errors here."),
        config: Optional[Path] = typer.Option(None, help="HardwareConfig YAML (--hardware)."),
        lcm_url: Optional[str] = typer.Option(None, help="LCM URL for --hardware (default: "
                                              "the config's)."),
        fault: Optional[list[str]] = typer.Option(None, "--fault", help="--emulated: inject a "
                                                  "fault, as `drake-hand emulate --fault`."),
    ) -> None:
        """Calibrate the ToF sensors against the hand: each sensor's range offset and the cone.

        The fingers sweep a steps x steps grid with no object in the hand; the beams then end
        on the palm plate, the other finger or the table, whose distances the filter's model
        predicts (docs/realistic_world.md, "A calibration against the hand")."""
        from drake_hand.cli.common import (check_number, check_writable, load_scenario_or_exit,
                                           write_json)

        check_number("--seed", seed, minimum=0)
        check_number("--steps", steps, minimum=2)
        check_writable("--out", out)
        check_writable("--json", json_out)
        if emulated and not hardware:
            _fail("--emulated needs --hardware", 2)
        if fault and not emulated:
            _fail("--fault needs --hardware --emulated", 2)
        from drake_hand.emulation.faults import FaultError, parse_fault

        try:
            faults = [parse_fault(f) for f in (fault or [])]
        except FaultError as e:
            _fail(str(e), 2)
        s = load_scenario_or_exit(scenario)
        if s.estimator.calibration != "none":
            _fail(f"estimator.calibration = {s.estimator.calibration!r}: the fit is against "
                  "the filter's uncalibrated model; use a scenario with 'none'", 2)
        from drake_hand.experiments import calibration_sweep as cs

        where = ("the emulated hardware" if emulated else "the hand" if hardware
                 else "the simulated station")
        typer.echo(f"calibration sweep on {where}: {steps} x {steps} configurations, "
                   f"{cs.sweep_plan(s, steps).duration:.0f} s")
        if hardware and emulated:
            import tempfile

            with tempfile.TemporaryDirectory() as d:
                run = cs.calibrate_emulated(s, Path(d), seed=seed, steps=steps, faults=faults,
                                            echo=typer.echo)
        elif hardware:
            from drake_hand.station.hardware_interface import make_drake_lcm

            cfg = _load(config, lcm_url=lcm_url)
            try:
                run = cs.calibrate_hardware(s, make_drake_lcm(cfg), cfg, steps=steps)
            except RuntimeError as e:
                _fail(str(e))
        else:
            run = cs.calibrate_simulated(s, seed=seed, steps=steps)
        summary = run.summary()
        cal = run.calibration
        typer.echo("offsets (mm): " + " ".join(f"{v:+.2f}" for v in cal.offset_mm))
        typer.echo(f"cone half-angle: {cal.cone_half_angle_deg:.2f} deg; "
                   f"{summary['samples']} samples, readings used per sensor {cal.used}"
                   + (f", {summary['stale_samples_dropped']} stale samples dropped"
                      if summary["stale_samples_dropped"] else "")
                   + (f", {summary['repeated_samples_dropped']} samples dropped that repeated "
                      "the board report before them" if summary["repeated_samples_dropped"]
                      else ""))
        for j in cal.thin_sensors():
            typer.echo(f"warning: sensor {j + 1}'s offset rests on {cal.used[j]} usable readings "
                       f"(a dead sensor, or its beam saw nothing in range during the sweep; "
                       f"{'kept at 0' if cal.used[j] == 0 else 'unreliable'})", err=True)
        if misfit := cal.misfit_warning():
            typer.echo(f"warning: {misfit} (on the hand: the hardware config's "
                       "encoder_zero_offsets)", err=True)
        if run.truth is not None:
            typer.echo(f"against the simulated sensors: offsets {summary['offset_error_mm_rms']:.2f}"
                       f" mm RMS ({summary['offset_error_mm_max']:.2f} at most), cone "
                       f"{summary['cone_error_deg']:+.2f} deg")
        if out is not None:
            origin = (f"seed {seed} of {scenario or 'diagrams/default.yaml'}"
                      if run.truth is not None else "the hand")
            out.write_text(cs.calibration_yaml(cal, f"ToF calibration by `drake-hand calibrate` "
                                               f"on {where} ({origin}), {steps} x {steps} "
                                               f"configurations, {time.strftime('%Y-%m-%d')}"))
            typer.echo(f"wrote {out} (use: drake-hand trial --calibration {out})")
        write_json(json_out, summary)

    @app.command("teleop")
    def teleop(
        hardware: bool = typer.Option(False, "--hardware", help="Drive the real hand through "
                                      "the LCM interface (a driver must be running)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: "
                                                "diagrams/default.yaml)."),
        duration: Optional[float] = typer.Option(None, help="Stop after this many s "
                                                 "(default: Stop button or Ctrl-C)."),
        config: Optional[Path] = typer.Option(None, help="HardwareConfig YAML (--hardware)."),
        lcm_url: Optional[str] = typer.Option(None, help="LCM URL for --hardware (default: "
                                              "the config's)."),
        html: Optional[Path] = typer.Option(None, help="Write a Meshcat replay here on exit."),
    ) -> None:
        """Meshcat sliders for the two motors and the six brakes (sim or --hardware).

        Draws the beams, joint angles and object live; ends on the Stop button, Ctrl-C or
        --duration."""
        from pydrake.geometry import Meshcat

        from drake_hand.cli.common import (
            check_number,
            check_writable,
            load_scenario_or_exit,
            write_replay,
        )
        from drake_hand.experiments.teleop import run_teleop

        check_number("--duration", duration, positive=True)
        check_writable("--html", html)
        s = load_scenario_or_exit(scenario)
        cfg = _load(config, lcm_url=lcm_url) if hardware else None
        meshcat = Meshcat()
        if html is not None:
            meshcat.StartRecording(frames_per_second=30.0)
        t0 = time.perf_counter()
        r = run_teleop(s, meshcat, hardware=hardware, duration=duration, hardware_config=cfg,
                       echo=typer.echo)
        typer.echo(f"teleop ended at t = {r['time']:.2f} s ({time.perf_counter() - t0:.2f} s "
                   "wall)")
        if html is not None:
            write_replay(meshcat, html)

    @app.command("replay")
    def replay(
        log: Path = typer.Argument(..., help="LCM log with hand_status_t (lcm-logger)."),
        html: Optional[Path] = typer.Option(None, help="Write a Meshcat replay here."),
        sensing: Optional[str] = typer.Option(None, help="proximity | tactile (default: the "
                                              "scenario's)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: "
                                                "diagrams/default.yaml)."),
        channel: Optional[str] = typer.Option(None, help="Status channel (default: the "
                                              "hardware config's)."),
        config: Optional[Path] = typer.Option(None, help="HardwareConfig YAML."),
        meshcat: bool = typer.Option(False, "--meshcat", help="Serve the live viewer."),
    ) -> None:
        """Feed a logged hand_status_t stream to the particle filter offline; show / write it."""
        from drake_hand.cli.common import check_writable, load_scenario_or_exit, write_replay
        from drake_hand.experiments.replay import replay_log

        check_writable("--html", html)
        warning = check_log(log)
        s = load_scenario_or_exit(scenario)
        cfg = _load(config)
        if sensing is not None and sensing not in ("proximity", "tactile"):
            _fail(f"--sensing {sensing!r}: expected proximity or tactile", 2)
        mc = None
        if html is not None or meshcat:
            from pydrake.geometry import Meshcat

            mc = Meshcat()
            typer.echo(f"meshcat: {mc.web_url()}")
            mc.StartRecording(frames_per_second=30.0)
        try:
            r = replay_log(s, log, meshcat=mc, sensing=sensing,
                           channel=channel or cfg.status_channel, echo=typer.echo)
        except (FileNotFoundError, ValueError) as e:
            _fail(str(e))
        if warning:
            typer.echo(f"warning: {warning}", err=True)
        e = r["estimates"][-1]
        typer.echo(f"replayed {len(r['times'])} messages ({r['times'][-1]:.2f} s); final "
                   f"estimate ({e[0] * 1e3:.1f}, {e[1] * 1e3:.1f}) mm")
        if html is not None:
            write_replay(mc, html)
