"""Trim the example transport in cruise, fly an elevator doublet and plot the response.

    python examples/trimmed_doublet.py [--out DIR] [--quick]

Trims aircraft/transport.toml wings level at 10,000 m and 240 m/s, then simulates (RK4) a
1-degree elevator doublet (trailing edge down first, i.e. nose down) and writes
``trimmed_doublet.png`` to DIR: elevator, pitch rate, angle of attack, load factor, the first
wing-bending coordinate and the wing-root bending moment. The checks: the trim holds the
aircraft steady before the doublet, the first half of the doublet pitches the nose down (q < 0)
and the short period is damped (the pitch rate after the input is much smaller than its peak).
"""

from __future__ import annotations

import numpy as np

import flexair
from _common import TRANSPORT, check, parse_args, pyplot

args = parse_args(__doc__.splitlines()[0])
duration, dt = (6.0, 0.004) if args.quick else (30.0, 0.001)

ac = flexair.Aircraft.from_file(TRANSPORT)
op = ac.trim(airspeed=240.0, altitude=10000.0)
print(
    f"trim: elevator {np.degrees(op.inputs['elevator']):.3f} deg, throttle {op.inputs['throttle']:.3f}, "
    f"alpha {np.degrees(op.outputs['alpha']):.3f} deg, {op.iterations} iterations, |residual| {op.residual_norm:.1e}"
)

t0, half = 1.0, 1.0
doublet = {"input": "elevator", "kind": "doublet", "start_s": t0, "duration_s": 2 * half, "amplitude_deg": 1.0}
res = ac.simulate(start=op, duration=duration, dt=dt, inputs=[doublet])
t = res.t


def out(name):
    return res.outputs[:, res.output_names.index(name)]


q = out("cockpit_gyro.q")
alpha = out("alpha")
nz = out("nz")
elev_cmd = res.inputs[:, res.input_names.index("elevator")]
eta = res.states[:, res.state_names.index(f"eta.{ac.mode_names[0]}")]
root_mx = out("load.wing_root_r.mx")

before = t < t0
check(np.max(np.abs(q[before])) < 1e-6, "the trimmed aircraft flies steady before the doublet (|q| < 1e-6 rad/s)")
first = (t > t0) & (t < t0 + half)
q_body = out("q")  # the rigid-body pitch rate (the cockpit gyro also sees the fuselage bending)
check(q_body[first].max() < 1e-9 and q_body[first].min() < -1e-3, "trailing edge down pitches the nose down (body q < 0)")
peak = np.max(np.abs(q))
late = t > t0 + 2 * half + (2.0 if args.quick else 10.0)
check(np.max(np.abs(q[late])) < 0.3 * peak, "the short period is damped: |q| after the doublet < 0.3 x peak")
print(f"summary: nz {res.summary['nz_min']:.3f} .. {res.summary['nz_max']:.3f}, {res.summary['steps']} steps")

plt = pyplot()
fig, axs = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
panels = [
    (np.degrees(elev_cmd), "elevator command (deg)"),
    (np.degrees(q), "pitch rate, cockpit gyro (deg/s)"),
    (np.degrees(alpha), "angle of attack (deg)"),
    (nz, "load factor nz (-)"),
    (eta, f"eta.{ac.mode_names[0]} (-)"),
    (root_mx / 1e6, "wing root bending moment mx (MN m)"),
]
for ax, (y, label) in zip(axs.flat, panels):
    ax.plot(t, y)
    ax.set_ylabel(label)
    ax.grid(True)
for ax in axs[-1]:
    ax.set_xlabel("time (s)")
fig.suptitle(f"{ac.name}: 1 deg elevator doublet at 10,000 m, 240 m/s")
fig.tight_layout()
path = args.out / "trimmed_doublet.png"
fig.savefig(path, dpi=100)
print(f"wrote {path}")
