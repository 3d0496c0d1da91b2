"""A status printer: every servo's position, temperature, voltage, current
and errors, once a second. Dry run unless a port is given:

    python examples/python/status.py [--config config/so101.toml] [--port P] [--times 3]
"""

import argparse
import time
from pathlib import Path

import armctl

CONFIG = Path(__file__).resolve().parents[2] / "config" / "so101.toml"


def table(servos: list[armctl.ServoStatus]) -> str:
    rows = [f"{'id':>3}  {'dof':<14} {'model':<12} {'deg':>8} {'°C':>4} {'V':>5} {'mA':>7}  error  torque"]
    for s in servos:
        current = "-" if s.current_ma is None else f"{s.current_ma:.0f}"
        rows.append(
            f"{s.id:>3}  {s.dof:<14} {s.model:<12} {s.position_deg:>8.2f} {s.temperature_c:>4.0f} "
            f"{s.voltage_v:>5.1f} {current:>7}  0x{s.hardware_error:02X}   {'on' if s.torque else 'off'}"
        )
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default=str(CONFIG))
    parser.add_argument("--port", help="a serial port (default: the simulated arm)")
    parser.add_argument("--times", type=int, default=3)
    args = parser.parse_args()
    with armctl.Arm.open(args.config, port=args.port, dry_run=args.port is None) as arm:
        for i in range(args.times):
            if i:
                time.sleep(1.0)
            servos = arm.status()
            print(table(servos))
            faulted = [s for s in servos if s.hardware_error]
            for s in faulted:
                print(f"servo {s.id} ({s.dof}) reports a hardware error: 0x{s.hardware_error:02X}")
            print()


if __name__ == "__main__":
    main()
