"""Flutter check of the typical section and of the example transport, with V-g plots.

    python examples/flutter_check.py [--out DIR] [--quick]

1. The Hodges & Pierce typical section (tests/fixtures/typical_section.toml, clamped, sea level):
   state-space sweep (4-lag rational function approximation) and p-k on the tabulated
   Theodorsen forces. Checks: the divergence speed equals the closed form
   U_D = b omega_theta sqrt(mu r^2 / (2 (1/2 + a))), the two methods agree on the flutter
   speed within 1 %, and the damping of the flutter branch changes sign at the reported onset.
2. The example transport (aircraft/transport.toml, free-free, open loop, 10,000 m): no flutter
   and no divergence in the level-flight envelope.

Writes ``flutter_typical_section.png`` and ``flutter_transport.png`` (damping and frequency
against airspeed) to DIR.
"""

from __future__ import annotations

import math

import numpy as np

import flexair
from _common import TRANSPORT, TYPICAL_SECTION, check, parse_args, pyplot

args = parse_args(__doc__.splitlines()[0])
plt = pyplot()


def vg_plot(r, title, path, onset=None):
    fig, (ax_g, ax_f) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    onset_track = r.mode_names.index(r.mode) if r.mode in r.mode_names else None
    for j, name in enumerate(r.mode_names):
        if name.startswith(("lag", "actuator", "engine", "kinematic", "height")):
            continue  # the tracks the CLI's --plot leaves out too (docs/flutter.md) ...
        if j != onset_track and not np.any(r.frequency_hz[:, j] > 0.0):
            continue  # ... and those that are real everywhere (spiral, roll subsidence)
        ax_g.plot(r.airspeed_m_s, r.damping_ratio[:, j], label=name)
        ax_f.plot(r.airspeed_m_s, r.frequency_hz[:, j])
    ax_g.axhline(0.0, color="k", lw=0.8)
    if onset is not None:
        for ax in (ax_g, ax_f):
            ax.axvline(onset, color="r", ls="--", lw=0.8)
    ax_g.set_ylabel("damping ratio (-)")
    ax_f.set_ylabel("frequency (Hz)")
    ax_f.set_xlabel("true airspeed (m/s)")
    ax_g.legend(fontsize=7, loc="best")
    for ax in (ax_g, ax_f):
        ax.grid(True)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"wrote {path}")


# 1. Typical section -------------------------------------------------------------------------
ts = flexair.Aircraft.from_file(TYPICAL_SECTION)
speeds = "100:200:5" if args.quick else "30:200:1"
ss = ts.flutter(altitude=0.0, speeds=speeds, clamped=True)
pk = ts.flutter(altitude=0.0, speeds="120:160:5" if args.quick else "75:200:2.5", clamped=True, method="pk")
print(ss.message)
print(f"state space: flutter {ss.flutter_speed:.3f} m/s at {ss.flutter_frequency_hz:.3f} Hz ({ss.mode}), "
      f"divergence {ss.divergence_speed:.3f} m/s")
print(f"p-k:         flutter {pk.flutter_speed:.3f} m/s at {pk.flutter_frequency_hz:.3f} Hz")

# Closed form of the section's divergence (Hodges & Pierce: a = -1/5, mu = 20, r^2 = 6/25,
# b = 1 m, omega_theta = 2 pi 10 rad/s; the parameters of the fixture, docs/flutter.md).
a, mu, r2, b, w_theta = -0.2, 20.0, 6.0 / 25.0, 1.0, 2.0 * math.pi * 10.0
u_div = b * w_theta * math.sqrt(mu * r2 / (2.0 * (0.5 + a)))
check(abs(ss.divergence_speed / u_div - 1.0) < 1e-4, f"divergence speed {ss.divergence_speed:.3f} m/s = closed form {u_div:.3f} m/s")
check(abs(ss.flutter_speed / pk.flutter_speed - 1.0) < 0.01, "state-space and p-k flutter speeds agree within 1 %")
j = ss.mode_names.index(ss.mode)
g = ss.damping_ratio[:, j]
v = ss.airspeed_m_s
check(np.all(g[v < ss.flutter_speed - 1e-9] > 0.0) and np.any(g[v > ss.flutter_speed] < 0.0),
      "the flutter branch is damped below the onset and undamped above it")
vg_plot(ss, "typical section, clamped, sea level (state space)", args.out / "flutter_typical_section.png", ss.flutter_speed)

# 2. Example transport -------------------------------------------------------------------------
tr = flexair.Aircraft.from_file(TRANSPORT)
r = tr.flutter(altitude=10000.0, speeds="170:260:15" if args.quick else "170:265:2.5")
print(r.message)
check(r.flutter_speed is None and r.divergence_speed is None,
      "the open-loop transport has no flutter and no divergence at 10,000 m, 170 to 265 m/s")
elastic = [k for k, name in enumerate(r.mode_names) if name.startswith("elastic")]
if elastic:
    check(float(np.min(r.damping_ratio[:, elastic])) > 0.0, "every elastic mode is damped over the sweep")
vg_plot(r, "transport, free-free, open loop, 10,000 m", args.out / "flutter_transport.png")
