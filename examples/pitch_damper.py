"""Control-law design loop with python-control: a pitch damper around the flexible transport.

    python examples/pitch_damper.py [--out DIR] [--quick]

1. Trim the example transport (aircraft/transport.toml, 10,000 m, 240 m/s), linearize it with
   all its elastic modes and take the model to python-control (``LinearModel.to_control()``).
2. Design: close the cockpit pitch-rate gyro onto the elevator command,
   elevator = pilot + K q, with ``control.feedback`` for a range of gains, follow the short
   period and the elastic roots along the gain (a root locus) and pick the gain that gives the
   short period a damping ratio of at least 0.6 while every elastic mode keeps a damping ratio
   of at least 0.01. The flexible aircraft limits the gain: the symmetric fuselage bending mode,
   which the cockpit gyro sees, goes unstable near K = 1 (docs/flutter.md, section 6).
3. Check on the linear model: the short period is better damped closed loop than open loop.
4. Put the law into the aircraft file (a ``[[control_laws]]`` entry, docs/aircraft-format.md),
   linearize that aircraft: its eigenvalues equal those of the python-control loop.
5. Nonlinear simulation of an elevator doublet with and without the damper: the pitch rate
   decays faster with it.

Writes ``pitch_damper_root_locus.png`` and ``pitch_damper_doublet.png`` to DIR.
"""

from __future__ import annotations

import control
import numpy as np

import flexair
from _common import TRANSPORT, check, parse_args, pyplot

args = parse_args(__doc__.splitlines()[0])
V, H = 240.0, 10000.0
ZETA_SP_MIN, ZETA_ELASTIC_MIN = 0.6, 0.01

# 1. The flexible aircraft's linear model -----------------------------------------------------
ac = flexair.Aircraft.from_file(TRANSPORT)
op = ac.trim(airspeed=V, altitude=H)
lin = ac.linearize(op)
sys = lin.to_control()
ie, iq = sys.input_labels.index("elevator"), sys.output_labels.index("cockpit_gyro_q")
print(f"linear model: {sys.nstates} states, {sys.ninputs} inputs, {sys.noutputs} outputs")

sp_open = [m for m in lin.modes if m["mode"] == "short period" and m["im"] > 0.0]
check(len(sp_open) == 1, "the open-loop model has one short-period pair")
sp_open = complex(sp_open[0]["re"], sp_open[0]["im"])
elastic_open = [complex(m["re"], m["im"]) for m in lin.modes if m["mode"].startswith("elastic") and m["im"] > 0.0]


def zeta(s: complex) -> float:
    return -s.real / abs(s)


def closed_loop(k: float) -> control.StateSpace:
    """The linear model with elevator = pilot + k q (positive feedback in python-control's
    convention: u = r + K y)."""
    K = np.zeros((sys.ninputs, sys.noutputs))
    K[ie, iq] = k
    return control.feedback(sys, K, sign=+1)


def follow(prev: list[complex], poles: np.ndarray) -> list[complex]:
    """The poles nearest to the previous ones (upper half plane), one each."""
    free = [p for p in poles if p.imag > 0.0]
    out = []
    for p0 in prev:
        j = int(np.argmin([abs(p - p0) for p in free]))
        out.append(free.pop(j))
    return out


# 2. Design: root locus over the gain (small steps so that the tracking is unambiguous) ---------
gains = np.arange(0.0, 1.2 + 1e-9, 0.05 if args.quick else 0.01)
tracks = [[sp_open] + elastic_open]
for k in gains[1:]:
    tracks.append(follow(tracks[-1], closed_loop(k).poles()))
tracks = np.array(tracks)  # (gains, 1 + elastic modes)
zeta_sp = np.array([zeta(s) for s in tracks[:, 0]])
zeta_el = np.array([[zeta(s) for s in row[1:]] for row in tracks]).min(axis=1)
ok = (zeta_sp >= ZETA_SP_MIN) & (zeta_el >= ZETA_ELASTIC_MIN)
check(bool(ok.any()), f"some gain gives zeta_sp >= {ZETA_SP_MIN} with every elastic zeta >= {ZETA_ELASTIC_MIN}")
i_k = int(np.argmax(ok))  # the smallest such gain
K_q = float(gains[i_k])
unstable = gains[zeta_el < 0.0]
print(f"design: K = {K_q:.2f} rad/(rad/s): short period zeta {zeta_sp[0]:.3f} -> {zeta_sp[i_k]:.3f}, "
      f"least elastic zeta {zeta_el[0]:.4f} -> {zeta_el[i_k]:.4f}"
      + (f"; an elastic mode is unstable from K = {unstable[0]:.2f}" if len(unstable) else ""))

# 3. Linear check -------------------------------------------------------------------------------
cl = closed_loop(K_q)
sp_cl = follow([sp_open], cl.poles())[0]
check(zeta(sp_cl) > zeta(sp_open) + 0.1, f"closed-loop short-period damping {zeta(sp_cl):.3f} > open loop {zeta(sp_open):.3f}")
check(bool(np.all(cl.poles().real < 1e-9)), "the closed loop is stable (all poles in the left half plane, the kinematic zeros aside)")

# 4. The law in the aircraft file ---------------------------------------------------------------
law = f'\n[[control_laws]]\nname = "q_damper"\noutput = "cockpit_gyro.q"\ncommand = "elevator"\ngain = {K_q!r}\n'
ac_cl = flexair.Aircraft.from_str(TRANSPORT.read_text() + law, name="transport_q_damper.toml")
op_cl = ac_cl.trim(airspeed=V, altitude=H)
lin_cl = ac_cl.linearize(op_cl)
check(bool(np.allclose(op_cl.u, op.u, atol=1e-9)), "the damper does not move the trim (q = 0 in level flight)")
flexair_poles = np.sort_complex(lin_cl.eigenvalues)
control_poles = np.sort_complex(cl.poles())
err = max(min(abs(p - c) for c in control_poles) / max(abs(p), 1.0) for p in flexair_poles)
check(err < 1e-5, f"the file's [[control_laws]] linearization has the python-control loop's poles (max rel. diff {err:.1e})")

# 5. Nonlinear simulation -----------------------------------------------------------------------
duration, dt = (5.0, 0.004) if args.quick else (20.0, 0.001)
t0, width = 1.0, 2.0
doublet = [{"input": "elevator", "kind": "doublet", "start_s": t0, "duration_s": width, "amplitude_deg": 1.0}]
runs = {}
for label, aircraft, start in (("open loop", ac, op), (f"pitch damper K = {K_q:.2f}", ac_cl, op_cl)):
    res = aircraft.simulate(start=start, duration=duration, dt=dt, inputs=doublet)
    runs[label] = res
q_open, q_cl = (r.outputs[:, r.output_names.index("cockpit_gyro.q")] for r in runs.values())
t = runs["open loop"].t
after = t > t0 + width + 1.0


def rms(x):
    return float(np.sqrt(np.mean(x**2)))


check(rms(q_cl[after]) < 0.75 * rms(q_open[after]),
      f"the pitch rate after the doublet decays faster with the damper (RMS {rms(q_cl[after]):.2e} vs {rms(q_open[after]):.2e} rad/s)")
lin_resp = control.forced_response(cl, T=t, U=np.outer(np.eye(sys.ninputs)[ie], runs[next(reversed(runs))].inputs[:, ie] - op.u[ie]))
q_lin = lin_resp.outputs[iq]
check(np.max(np.abs(q_lin - q_cl)) < 0.05 * np.max(np.abs(q_cl)),
      "the nonlinear closed-loop pitch rate follows the linear closed loop within 5 % of its peak")

# Figures -----------------------------------------------------------------------------------------
plt = pyplot()
fig, (ax_rl, ax_z) = plt.subplots(1, 2, figsize=(12, 5))
names = ["short period"] + [m["mode"] for m in lin.modes if m["mode"].startswith("elastic") and m["im"] > 0.0]
for j, name in enumerate(names):
    ax_rl.plot(tracks[:, j].real, tracks[:, j].imag, ".-", ms=2, label=name)
    ax_rl.plot(tracks[i_k, j].real, tracks[i_k, j].imag, "ko", ms=4)
ax_rl.axvline(0.0, color="k", lw=0.8)
ax_rl.set_xlabel("Re (1/s)")
ax_rl.set_ylabel("Im (rad/s)")
ax_rl.set_title("root locus over K (black: design)")
ax_rl.legend(fontsize=6)
ax_z.plot(gains, zeta_sp, label="short period")
ax_z.plot(gains, zeta_el, label="least damped elastic mode")
ax_z.axvline(K_q, color="k", ls="--", lw=0.8)
ax_z.set_xlabel("K (rad/(rad/s))")
ax_z.set_ylabel("damping ratio (-)")
ax_z.legend()
for ax in (ax_rl, ax_z):
    ax.grid(True)
fig.tight_layout()
fig.savefig(args.out / "pitch_damper_root_locus.png", dpi=100)

fig, ax = plt.subplots(figsize=(9, 4.5))
for label, r in runs.items():
    ax.plot(r.t, np.degrees(r.outputs[:, r.output_names.index("cockpit_gyro.q")]), label=f"{label} (nonlinear)")
ax.plot(t, np.degrees(q_lin), "k:", label="closed loop (linear, python-control)")
ax.set_xlabel("time (s)")
ax.set_ylabel("pitch rate, cockpit gyro (deg/s)")
ax.set_title(f"1 deg elevator doublet at {H:.0f} m, {V:.0f} m/s")
ax.legend()
ax.grid(True)
fig.tight_layout()
fig.savefig(args.out / "pitch_damper_doublet.png", dpi=100)
print(f"wrote {args.out / 'pitch_damper_root_locus.png'} and {args.out / 'pitch_damper_doublet.png'}")
